// Zero allocations on the online path: FEM quantities -> label(), counted by rt's allocation
// counter after warm-up.
#include <gtest/gtest.h>

#include <vector>

#include "fem_test_scene.hpp"
#include "test_models.hpp"
#include "tissuetrack/labelling/fem_features.hpp"
#include "tissuetrack/labelling/labeller.hpp"
#include "tissuetrack/rt/testing/allocation_counter.hpp"

namespace {
using tt::rt::testing::AllocationCounter;
void* volatile g_sink = nullptr;  // keeps the deliberate allocation observable
}  // namespace

namespace tl = tt::labelling;

TEST(OnlineAllocations, TheGuardCatchesADeliberateAllocation) {
  ASSERT_TRUE(tt::rt::testing::interposer_active());
  AllocationCounter guard;
  auto* v = new std::vector<int>(3);
  g_sink = v;
  delete v;
  guard.stop();
  EXPECT_GE(guard.allocations(), 2U);
}

TEST(OnlineAllocations, LabelAllocatesNothing) {
  tl::Labeller lab;
  lab.configure(tl::testing::two_feature_model(), {3, true});
  (void)lab.label(tl::testing::valid_input(0.2, 0.004, 0));  // warm-up
  int levels_seen = 0;
  std::uint64_t n = 0;
  {
    AllocationCounter guard;
    for (int i = 0; i < 2000; ++i) {
      auto in = tl::testing::valid_input(0.02 + 0.0002 * (i % 1700), 0.0012 + 0.000003 * (i % 1700), i * 33'333'333LL);
      if (i % 97 == 0) in.pose_valid = false;
      if (i % 89 == 0) in.fem.force_n = 50.0;  // outside training data
      const auto out = lab.label(in);
      levels_seen |= 1 << static_cast<int>(out.level);
    }
    lab.reset();
    guard.stop();
    n = guard.allocations();
  }
  EXPECT_EQ(n, 0U);
  EXPECT_EQ(levels_seen, 0b11111) << "every level and UNKNOWN went through the counted path";
}

TEST(OnlineAllocations, FemQuantitiesAllocateNothing) {
  tl::testing::PressScene scene;
  ASSERT_TRUE(scene.press(0.002));
  std::uint64_t n = 0;
  tl::FemQuantities q;
  {
    AllocationCounter guard;
    for (int i = 0; i < 100; ++i) q = tl::fem_quantities(scene.stepper, scene.driven_set, scene.driven);
    guard.stop();
    n = guard.allocations();
  }
  EXPECT_EQ(n, 0U);
  EXPECT_GT(q.force_n, 0.0);
}
