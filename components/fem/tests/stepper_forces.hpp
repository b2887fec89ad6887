#pragma once
// The node forces the fast stepper computes at a given displacement, for the kernel tests.
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tissuetrack/fem/stepper.hpp"

namespace tt::fem::test {

// Drives every node of `m` to displacement `u` (one set per node) and returns the node forces the
// fast stepper computes there (minus the per-node reactions); `energy`, when given, gets the strain
// energy of that step.
inline std::vector<Eigen::Vector3d> stepper_forces(const Model& m, const std::vector<Eigen::Vector3d>& u,
                                                   int threads, double* energy = nullptr) {
  StepperConfig cfg;
  cfg.threads = threads;
  cfg.ramp_steps = 0;
  for (std::size_t i = 0; i < u.size(); ++i) cfg.sets.push_back({"n" + std::to_string(i), 1});
  Stepper s;
  s.configure(m, cfg);
  for (std::size_t i = 0; i < u.size(); ++i) {
    const NodeTarget t{static_cast<std::int32_t>(i), (m.mesh.nodes_m[i] + u[i]).cast<float>(), kAllAxes};
    EXPECT_EQ(s.set_targets(static_cast<int>(i), std::span(&t, 1)), TargetStatus::kOk);
  }
  EXPECT_TRUE(s.step_n(2)) << s.describe_invalid();  // first step moves the nodes, second computes forces there
  if (energy != nullptr) *energy = s.stats().strain_energy_j;
  std::vector<Eigen::Vector3d> f(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) f[i] = -s.reaction_n(static_cast<int>(i));
  return f;
}

}  // namespace tt::fem::test
