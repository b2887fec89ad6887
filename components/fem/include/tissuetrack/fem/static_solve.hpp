#pragma once
// Static solutions with the explicit stepper: ramp the prescribed displacements in, then relax
// (quasi-static by default, decision 0204) until the estimated distance to equilibrium is below a
// tolerance in metres and the settle residual below its own. Used by `tissuetrack fem solve`, the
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
  Relaxation relaxation = Relaxation::kQuasiStatic;
  double tolerance = 1e-5;          // settle residual (see StepStats::residual)
  double tolerance_m = 1e-6;        // and the error bound (StepStats::error_bound_m), m
  std::int64_t max_steps = 4'000'000;
  int threads = 2;
  int ramp_steps = 0;               // 0: default_ramp_steps (quasi-static) or one period of the slowest mode
  int check_every = 10;             // steps between convergence checks
  // Dynamic relaxation only: mass-proportional damping, 1/s. 0: critical damping of the slowest
  // mode of the deck's structure with every constrained node held (lowest_mode, decision 0201).
  // Quasi-static relaxation always estimates that mode with its fictitious masses.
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
  double error_bound_m = 0.0;       // estimated distance to equilibrium at the end
  double convergence_rate = 0.0;    // rate per step the bound used
  Relaxation relaxation = Relaxation::kQuasiStatic;
  double min_det_f = 1.0;
  double time_step_s = 0.0;
  double damping_per_s = 0.0;
  double slowest_mode_rad_s = 0.0;  // estimate the damping was chosen from (0 if given); fictitious masses when quasi-static
  int ramp_steps = 0;
  std::vector<SetReaction> reactions;
  std::vector<Eigen::Vector3d> displacements_m;  // per model node
  std::vector<float> von_mises_pa;               // per element
};

// Solves the deck's static problem on `model` (built from the deck). Throws DeckError when there is
// nothing to solve: no *STEP, no prescribed motion, or nothing held.
StaticSolveResult solve_deck(const Deck& deck, const Model& model, const StaticSolveOptions& options);

// Ramp length that solve_deck picks for dynamic relaxation: one period of the estimated slowest
// mode, at least 50 steps.
int default_ramp_steps(double damping_per_s, double time_step_s);
// For quasi-static relaxation: about 1 / (1 - rate) steps, the decay time of the slowest mode (a
// jump would put the whole displacement on the elements next to the prescribed nodes at once).
int default_quasi_static_ramp_steps(double rate);

}  // namespace tt::fem
