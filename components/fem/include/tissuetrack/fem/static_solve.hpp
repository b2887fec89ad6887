#pragma once
// Static solutions with the explicit stepper: ramp the prescribed displacements in, then step with
// damping until the settle residual falls below a tolerance. Used by `tissuetrack fem solve`, the
// validation tests and the benchmark. Not real-time safe (allocates the result).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tissuetrack/fem/inp.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/stepper.hpp"

namespace tt::fem {

struct StaticSolveOptions {
  double tolerance = 1e-5;          // settle residual (see StepStats::residual)
  std::int64_t max_steps = 4'000'000;
  int threads = 2;
  int ramp_steps = 0;               // 0: about one period of the slowest mode
  int check_every = 50;             // steps between residual checks
  // Mass-proportional damping, 1/s. 0: critical damping of the slowest mode of the deck's
  // structure with every constrained node held (lowest_mode in modes.hpp, decision 0201).
  double damping_per_s = 0.0;
};

struct SetReaction {
  std::string name;
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  bool prescribes_motion = false;
};

struct StaticSolveResult {
  bool converged = false;
  std::string failure;              // why not converged ("" when converged)
  std::int64_t steps = 0;
  double wall_time_s = 0.0;
  double residual = 0.0;
  double min_det_f = 1.0;
  double time_step_s = 0.0;
  double damping_per_s = 0.0;
  double slowest_mode_rad_s = 0.0;  // estimate the damping was chosen from (0 if given)
  int ramp_steps = 0;
  std::vector<SetReaction> reactions;
  std::vector<Eigen::Vector3d> displacements_m;  // per model node
  std::vector<float> von_mises_pa;               // per element
};

// Solves the deck's static problem on `model` (built from the deck).
StaticSolveResult solve_deck(const Deck& deck, const Model& model, const StaticSolveOptions& options);

// Ramp length that solve_deck picks: one period of the estimated slowest mode, at least 50 steps.
int default_ramp_steps(double damping_per_s, double time_step_s);

}  // namespace tt::fem
