#include "tissuetrack/v4l2/registration.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "tissuetrack/v4l2/latest.hpp"

namespace tt::v4l2 {
namespace {

frame::CameraIntrinsics pinhole(int w, int h, double f) {
  frame::CameraIntrinsics k;
  k.width_px = w;
  k.height_px = h;
  k.fx_px = f;
  k.fy_px = f;
  k.cx_px = w / 2.0;
  k.cy_px = h / 2.0;
  return k;
}

TEST(Registration, PlaneShiftsByBaselineTimesFocalOverDepth) {
  const auto k = pinhole(80, 60, 50.0);
  frame::DepthToColour x;
  x.translation_m = {0.05, 0.0, 0.0};
  x.identity = false;
  const DepthRegistration reg(k, k, x);
  std::vector<float> depth(80 * 60, 1.25F);
  std::vector<float> out(80 * 60, 0.0F);
  reg.apply(depth.data(), out.data());
  const int shift = 2;  // 50 px * 0.05 m / 1.25 m
  for (int v = 0; v < 60; ++v) {
    for (int u = 0; u < 80; ++u) {
      const float got = out[static_cast<std::size_t>(v * 80 + u)];
      if (u < shift) {
        EXPECT_TRUE(std::isnan(got)) << u << "," << v;  // nothing lands left of the shifted image
      } else {
        EXPECT_EQ(got, 1.25F) << u << "," << v;
      }
    }
  }
}

TEST(Registration, NearestSurfaceWinsWhereTwoLand) {
  // Depth camera 0.1 m to the left of colour: a near column at 0.5 m shifts 10 px, the far
  // background at 2 m shifts 2.5 -> 3 px; where the near column lands the near depth must remain.
  const auto k = pinhole(64, 8, 50.0);
  frame::DepthToColour x;
  x.translation_m = {0.1, 0.0, 0.0};
  x.identity = false;
  const DepthRegistration reg(k, k, x);
  std::vector<float> depth(64 * 8, 2.0F);
  for (int v = 0; v < 8; ++v) {
    for (int u = 20; u < 24; ++u) depth[static_cast<std::size_t>(v * 64 + u)] = 0.5F;
  }
  std::vector<float> out(64 * 8, 0.0F);
  reg.apply(depth.data(), out.data());
  for (int v = 0; v < 8; ++v) {
    for (int u = 30; u < 34; ++u) EXPECT_EQ(out[static_cast<std::size_t>(v * 64 + u)], 0.5F) << u;
    EXPECT_EQ(out[static_cast<std::size_t>(v * 64 + 40)], 2.0F);
    // Behind the near column the background is disoccluded: holes, not stale values.
    EXPECT_TRUE(std::isnan(out[static_cast<std::size_t>(v * 64 + 25)]));
  }
}

TEST(Registration, DifferentResolutionsAndMissingDepth) {
  // Depth at half the colour resolution, same optical centre: each depth pixel lands on the
  // colour pixel at twice its coordinates; missing depth stays missing.
  frame::CameraIntrinsics d = pinhole(40, 30, 25.0);
  d.cx_px = 20.0;
  d.cy_px = 15.0;
  frame::CameraIntrinsics c = pinhole(80, 60, 50.0);
  c.cx_px = 40.0;
  c.cy_px = 30.0;
  const frame::DepthToColour identity;
  EXPECT_TRUE(needs_registration(d, c, identity));
  EXPECT_FALSE(needs_registration(c, c, identity));
  const DepthRegistration reg(d, c, identity);
  std::vector<float> depth(40 * 30, 1.0F);
  depth[static_cast<std::size_t>(10 * 40 + 10)] = frame::RgbdFrame::kNoDepth;
  std::vector<float> out(80 * 60, 0.0F);
  reg.apply(depth.data(), out.data());
  EXPECT_EQ(out[static_cast<std::size_t>(2 * 80 + 2)], 1.0F);
  EXPECT_TRUE(std::isnan(out[static_cast<std::size_t>(2 * 80 + 3)]));
  EXPECT_TRUE(std::isnan(out[static_cast<std::size_t>(20 * 80 + 20)]));
  EXPECT_EQ(out[static_cast<std::size_t>(20 * 80 + 22)], 1.0F);
}

TEST(Pairing, DecisionRule) {
  EXPECT_EQ(decide_pair(true, 100, true, 103, 5), PairDecision::kPair);
  EXPECT_EQ(decide_pair(true, 100, true, 95, 5), PairDecision::kPair);
  EXPECT_EQ(decide_pair(true, 100, true, 94, 5), PairDecision::kDropDepth);
  EXPECT_EQ(decide_pair(true, 100, true, 106, 5), PairDecision::kDropColour);
  EXPECT_EQ(decide_pair(false, 100, true, 100, 5), PairDecision::kWait);
  EXPECT_EQ(decide_pair(true, 100, false, 100, 5), PairDecision::kWait);
}

}  // namespace
}  // namespace tt::v4l2
