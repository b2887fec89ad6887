#pragma once
// A cube [0, L]^3 on three symmetry planes (the faces at x, y, z = 0 held in their normal), its face
// at `axis` = L moved to `face_m` along that axis, the other faces free: a homogeneous uniaxial state
// with an analytic solution, for the kernel and validation tests.
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "tissuetrack/fem/stepper.hpp"

namespace tt::fem::test {

// Configures `s` on `m` (set 0: the symmetry planes, set 1: the moved face, whose reaction is the
// load), ramps the face in over 300 steps and steps until the residual is below 1e-6.
inline void relax_uniaxial_cube(Stepper& s, const Model& m, double L, int axis, double face_m) {
  std::vector<NodeTarget> symmetry, face;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    const auto& x = m.mesh.nodes_m[i];
    std::uint8_t axes = 0;
    for (int a = 0; a < 3; ++a) {
      if (x[a] < 1e-12) axes |= static_cast<std::uint8_t>(1u << a);
    }
    if (x[axis] > L - 1e-12) {
      Eigen::Vector3f p = Eigen::Vector3f::Zero();
      p[axis] = static_cast<float>(face_m);
      face.push_back({static_cast<std::int32_t>(i), p, static_cast<std::uint8_t>(1u << axis)});
    }
    if (axes) symmetry.push_back({static_cast<std::int32_t>(i), x.cast<float>(), axes});
  }
  StepperConfig cfg;
  cfg.ramp_steps = 300;
  cfg.sets = {{"symmetry", symmetry.size()}, {"face", face.size()}};
  s.configure(m, cfg);
  ASSERT_EQ(s.set_targets(0, symmetry), TargetStatus::kOk);
  ASSERT_EQ(s.set_targets(1, face), TargetStatus::kOk);
  while (s.stats().step < 2'000'000 && (s.stats().step <= cfg.ramp_steps || s.stats().residual > 1e-6)) {
    ASSERT_TRUE(s.step_n(50)) << s.describe_invalid();
  }
}

}  // namespace tt::fem::test
