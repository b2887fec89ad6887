// The stepper's real-time calls allocate nothing after configure(), with 1 and 2 threads and either
// law (counted on every thread by rt's allocation counter).
#include <gtest/gtest.h>

#include <vector>

#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"

namespace tt::fem {
namespace {

using tt::rt::testing::AllocationCounter;

TEST(StepperAllocations, RealTimeCallsAllocateNothing) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  Model m = build_model("box", box_mesh({0.03, 0.03, 0.03}, 6, 6, 6), Material{"k", 1000.0, 1500.0, 0.45}, {});
  std::vector<std::int32_t> bottom;
  std::vector<NodeTarget> top;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    const auto& x = m.mesh.nodes_m[i];
    if (x.z() < 1e-9) bottom.push_back(static_cast<std::int32_t>(i));
    if (x.z() > 0.03 - 1e-9) top.push_back({static_cast<std::int32_t>(i), (x - Eigen::Vector3d(0, 0, 0.002)).cast<float>(), kAxisZ});
  }
  // Runs 0-3 Saint-Venant-Kirchhoff, 4-7 neo-Hooke (its own element loop).
  for (int run = 0; run < 8; ++run) {
    m.material.law = run < 4 ? Law::kSvk : Law::kNeoHookean;
    const int threads = 1 + run % 2;
    StepperConfig cfg;
    cfg.threads = threads;
    if (run % 4 >= 2) {  // quasi-static relaxation: the same calls, plus its convergence bound
      cfg.relaxation = Relaxation::kQuasiStatic;
      cfg.quasi_static.held_nodes = bottom;
    }
    cfg.ramp_steps = 20;
    cfg.sets = {{"support", bottom.size()}, {"tool", top.size()}};
    Stepper s;
    s.configure(m, cfg);
    SavedState saved = s.make_saved_state();
    std::uint64_t allocations = 0;
    double checksum = 0.0;
    {
      AllocationCounter guard(AllocationCounter::Scope::kAllThreads);
      ASSERT_EQ(s.fix_at_rest(0, bottom, kAllAxes), TargetStatus::kOk);
      ASSERT_EQ(s.set_targets(1, top), TargetStatus::kOk);
      for (int i = 0; i < 20; ++i) {
        EXPECT_TRUE(s.step_n(10));
        checksum += s.stats().strain_energy_j + s.reaction_n(1).z();
        checksum += s.positions_m()[0].z() + s.displacements_m()[1].z() + s.von_mises_pa()[0];
        checksum += s.stats().settled(1e-5, 1e-3, 1e-9) ? 1.0 : 0.0;
      }
      ASSERT_EQ(s.set_targets(1, std::span<const NodeTarget>(top).first(top.size() / 2)), TargetStatus::kOk);
      EXPECT_TRUE(s.step());
      s.save_state(saved);
      EXPECT_TRUE(s.restore_state(saved));
      EXPECT_TRUE(s.step());
      s.add_velocity(0, Eigen::Vector3f(0.001f, 0, 0));
      s.reset();
      EXPECT_TRUE(s.step_n(5));
      guard.stop();
      allocations = guard.allocations();
    }
    EXPECT_EQ(allocations, 0u) << threads << " thread(s), " << to_string(cfg.relaxation) << ", "
                               << to_string(m.material.law);
    EXPECT_NE(checksum, 0.0);
  }
}

}  // namespace
}  // namespace tt::fem
