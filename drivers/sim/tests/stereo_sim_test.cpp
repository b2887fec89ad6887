// The simulated stereo endoscope end to end on the kidney scene: the rig, the disparity of known
// tissue points after rectification against f B / Z, the truth, the light per seed.
#include "tissuetrack/sim/stereo_sim_source.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/core.hpp>

#include "tissuetrack/rt/testing/allocation_counter.hpp"
#include "tissuetrack/stereo/rectifier.hpp"

namespace tt::sim {
namespace {

StereoSimOptions options(std::uint64_t seed) {
  StereoSimOptions o;
  o.sim.scene = "kidney";
  o.sim.config_dir = TT_TEST_CONFIG_DIR;
  o.sim.seed = seed;
  return o;
}

// Disparity of the rectified pair at (u, v) by normalised cross-correlation of a 15 x 15 window,
// searched within +-6 px of `guess`, refined by a parabola; NaN when the peak is at the border.
double match(const cv::Mat& l, const cv::Mat& r, int u, int v, double guess) {
  constexpr int h = 7;
  const auto zncc = [&](int d) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    for (int y = -h; y <= h; ++y) {
      for (int x = -h; x <= h; ++x) {
        const double a = l.at<std::uint8_t>(v + y, u + x);
        const double b = r.at<std::uint8_t>(v + y, u + x - d);
        sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b;
      }
    }
    const double n = (2 * h + 1) * (2 * h + 1);
    const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    return va > 1 && vb > 1 ? (sab - sa * sb / n) / std::sqrt(va * vb) : -1.0;
  };
  const int d0 = static_cast<int>(std::lround(guess));
  std::vector<double> c;
  for (int d = d0 - 6; d <= d0 + 6; ++d) c.push_back(zncc(d));
  const auto best = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
  if (best == 0 || best + 1 == static_cast<int>(c.size())) return std::nan("");
  const double a = c[static_cast<std::size_t>(best - 1)], b = c[static_cast<std::size_t>(best)], e = c[static_cast<std::size_t>(best + 1)];
  const double den = a - 2 * b + e;
  return d0 - 6 + best + (den < 0 ? 0.5 * (a - e) / den : 0.0);
}

struct DisparityCheck {
  std::size_t points = 0;
  double median_error_px = 0.0;
  double within_1px = 0.0;
  double median_depth_m = 0.0;
};

DisparityCheck check_disparity(const StereoSimSource& src, const frame::StereoFrame& pair) {
  stereo::Rectifier rect;
  rect.configure(src.calibration());
  EXPECT_TRUE(rect.rectify(pair));
  const auto& rig = rect.rig();
  const auto& k = src.calibration().left;
  const Eigen::Isometry3d T_left_board = src.left_camera_in_board().inverse();
  cv::Matx33d R1 = rect.left_rotation();
  std::vector<double> errors;
  std::vector<double> depths;
  const auto& truth = src.last_truth();
  for (std::size_t i = 0; i < truth.surface_m.size(); i += 3) {
    const auto& b = truth.surface_m[i];
    const Eigen::Vector3d x = T_left_board * Eigen::Vector3d(b[0], b[1], b[2]);
    const int pu = static_cast<int>(std::lround(k.fx_px * x.x() / x.z() + k.cx_px));
    const int pv = static_cast<int>(std::lround(k.fy_px * x.y() / x.z() + k.cy_px));
    if (pu < 60 || pv < 20 || pu >= k.width_px - 20 || pv >= k.height_px - 20) continue;
    const float seen = src.left_depth_m()[static_cast<std::size_t>(pv * k.width_px + pu)];
    if (!(std::abs(seen - x.z()) < 0.0005)) continue;  // hidden (by the tool or the tissue itself)
    const cv::Vec3d xr = R1 * cv::Vec3d(x.x(), x.y(), x.z());
    const double u = rig.focal_px * xr[0] / xr[2] + rig.cx_px;
    const double v = rig.focal_px * xr[1] / xr[2] + rig.cy_px;
    const double expected = rig.focal_px * rig.baseline_m / xr[2] + (rig.cx_px - rig.cx_right_px);
    // The window is centred on the nearest pixel; the disparity there is the point's, give or take
    // its change over half a pixel.
    const double d = match(rect.left(), rect.right(), static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)), expected);
    if (std::isnan(d)) continue;
    errors.push_back(std::abs(d - expected));
    depths.push_back(xr[2]);
  }
  DisparityCheck c;
  c.points = errors.size();
  if (errors.empty()) return c;
  std::sort(errors.begin(), errors.end());
  std::sort(depths.begin(), depths.end());
  c.median_error_px = errors[errors.size() / 2];
  c.within_1px = static_cast<double>(std::count_if(errors.begin(), errors.end(), [](double e) { return e < 1.0; })) /
                 static_cast<double>(errors.size());
  c.median_depth_m = depths[depths.size() / 2];
  return c;
}

TEST(StereoSim, KidneyRigDisparityMatchesDepthTruthAndLight) {
  StereoSimSource src(options(3));
  src.open();
  const frame::StereoCalibration cal = src.calibration();
  EXPECT_EQ(cal.left.width_px, 640);
  EXPECT_EQ(cal.left.height_px, 480);
  EXPECT_DOUBLE_EQ(cal.translation_m[0], -0.005);
  EXPECT_DOUBLE_EQ(cal.translation_m[1], 0.0);
  frame::StereoFrame f;
  f.allocate(cal.left.width_px, cal.left.height_px);
  src.start();
  const int deformed_frame = 36;  // 1.2 s: deep in the first press
  double render_s = 0.0;
  ASSERT_TRUE(rt::testing::interposer_active());
  std::uint64_t allocations = 0;
  for (int i = 0; i <= deformed_frame; ++i) {
    {
      // After the first frame, read() (simulation, both views, truth) allocates nothing.
      rt::testing::AllocationCounter counter;
      ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame) << src.health().last_error;
      counter.stop();
      if (i > 0) allocations += counter.allocations();
    }
    render_s += src.last_render_s();
    // The truth is the simulation's, with the left camera's pose.
    ASSERT_TRUE(src.last_truth().camera_pose.has_value());
    EXPECT_EQ(f.stamp_s, src.last_truth().stamp_s);
    EXPECT_EQ(f.stamp_s, f.right_stamp_s);
    const Lighting expect = lighting_at(3, i / src.scene().fps, 0.005);
    EXPECT_EQ(src.last_lighting().gain, expect.gain);
    if (i == 0 || i == deformed_frame) {
      const DisparityCheck c = check_disparity(src, f);
      std::printf("frame %d: %zu points, median |d - fB/Z| %.3f px, %.1f %% within 1 px, median depth %.1f mm\n", i,
                  c.points, c.median_error_px, 100.0 * c.within_1px, 1000.0 * c.median_depth_m);
      EXPECT_GT(c.points, 100u);
      EXPECT_LT(c.median_error_px, 0.3);
      EXPECT_GT(c.within_1px, 0.85);
      EXPECT_GT(c.median_depth_m, 0.06);
      EXPECT_LT(c.median_depth_m, 0.10);
    }
  }
  std::printf("render: %.1f ms per pair (both views, texture, light, noise)\n", 1000.0 * render_s / (deformed_frame + 1));
  RecordProperty("render_ms_per_pair", std::to_string(1000.0 * render_s / (deformed_frame + 1)));
  EXPECT_EQ(allocations, 0u);
  // The tool is in the view and the kinematics come along.
  EXPECT_TRUE(f.tool_pose_valid);
}

}  // namespace
}  // namespace tt::sim
