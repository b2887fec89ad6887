#include <gtest/gtest.h>

#include "fem_test_scene.hpp"
#include "test_models.hpp"
#include "tissuetrack/labelling/fem_features.hpp"

namespace tl = tt::labelling;

TEST(FemQuantities, ReadTheSettledPress) {
  tl::testing::PressScene scene;
  ASSERT_GE(scene.driven.size(), 4U);
  double last_force = 0.0;
  double last_energy = 0.0;
  for (double depth : {0.001, 0.002, 0.003}) {
    ASSERT_TRUE(scene.press(depth)) << scene.stepper.describe_invalid();
    const auto q = tl::fem_quantities(scene.stepper, scene.driven_set, scene.driven);
    // Only z is prescribed, so the driven nodes also slide sideways a little: the displacement
    // magnitude is at least the press depth and not much more.
    EXPECT_GE(q.depth_m, 0.999 * depth);
    EXPECT_LT(q.depth_m, 1.1 * depth);
    EXPECT_NEAR(q.force_n, scene.stepper.reaction_n(scene.driven_set).norm(), 1e-12);
    EXPECT_GT(q.force_n, last_force) << "deeper press, larger force";
    EXPECT_GT(q.strain_energy_j, last_energy);
    EXPECT_GT(q.von_mises_pa, 0.0);
    last_force = q.force_n;
    last_energy = q.strain_energy_j;
  }
  // Order of magnitude against a flat punch on a half-space, F = 2 a E d / (1 - nu^2), with the
  // driven patch (12 mm square, a ~ 6.8 mm) on a thin block: the block is stiffer, not softer.
  const double punch = 2.0 * 0.0068 * 1500.0 * 0.003 / (1.0 - 0.45 * 0.45);
  EXPECT_GT(last_force, 0.5 * punch);
  EXPECT_LT(last_force, 5.0 * punch);
}

TEST(FemQuantities, ZeroForAnUnconfiguredStepper) {
  tt::fem::Stepper s;
  const std::int32_t nodes[] = {0, 1};
  const auto q = tl::fem_quantities(s, 0, nodes);
  EXPECT_EQ(q.force_n, 0.0);
  EXPECT_EQ(q.depth_m, 0.0);
  EXPECT_EQ(q.von_mises_pa, 0.0);
}
