// StereoDepthSource on synthetic pairs of a known disparity: the depth it delivers, the rectified
// camera it describes, what it passes through, and the pairs it refuses.
#include "tissuetrack/sources/stereo_depth_source.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "synthetic.hpp"  // components/stereo/tests
#include "tissuetrack/sources/sources.hpp"

namespace tt::sources {
namespace {

constexpr int kW = 320, kH = 240;
constexpr double kFocalPx = 300.0, kBaselineM = 0.005;

// Pairs from a list, on an ideal side-by-side rig (no distortion, the right camera at +x).
class ListStereoSource final : public frame::StereoSource {
 public:
  explicit ListStereoSource(std::vector<frame::StereoFrame> pairs) : pairs_(std::move(pairs)) {}
  void open() override {}
  [[nodiscard]] frame::StereoCalibration calibration() const override {
    frame::StereoCalibration c;
    for (auto* k : {&c.left, &c.right}) {
      k->width_px = kW;
      k->height_px = kH;
      k->fx_px = k->fy_px = kFocalPx;
      k->cx_px = (kW - 1) / 2.0;
      k->cy_px = (kH - 1) / 2.0;
    }
    c.translation_m = {-kBaselineM, 0.0, 0.0};
    return c;
  }
  void start() override {}
  [[nodiscard]] frame::ReadStatus read(frame::StereoFrame& f) noexcept override {
    if (next_ >= pairs_.size()) return frame::ReadStatus::kEndOfStream;
    f = pairs_[next_++];
    return frame::ReadStatus::kFrame;
  }
  void stop() noexcept override {}
  [[nodiscard]] frame::SourceHealth health() const noexcept override { return {}; }
  [[nodiscard]] std::string describe() const override { return "list of pairs"; }

 private:
  std::vector<frame::StereoFrame> pairs_;
  std::size_t next_ = 0;
};

std::vector<std::uint8_t> to_bgr(const cv::Mat& grey32) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kW) * kH * 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const auto g = static_cast<std::uint8_t>(std::clamp(std::lround(grey32.at<float>(y, x)), 0L, 255L));
      for (int c = 0; c < 3; ++c) out[(static_cast<std::size_t>(y) * kW + x) * 3 + c] = g;
    }
  return out;
}

// A textured surface at disparity d(x, y): left(x) = T(x - d), right = T.
frame::StereoFrame pair_of(const stereo::testing::Field& disparity, double stamp_s) {
  const stereo::testing::ProceduralTexture tex(7, cv::Size(kW, kH));
  const stereo::testing::Pair p = stereo::testing::stereo_pair(tex, cv::Size(kW, kH), disparity);
  frame::StereoFrame f;
  f.allocate(kW, kH);
  f.left_bgr = to_bgr(p.reference);
  f.right_bgr = to_bgr(p.moving);
  f.stamp_s = f.right_stamp_s = stamp_s;
  f.tool_pose_valid = true;
  f.tool_pose = {0.01, 0.02, 0.03, 0, 0, 0, 1};
  return f;
}

StereoDepthOptions options() {
  StereoDepthOptions o;
  o.working_distance_m = 0.08;
  o.spacing_px = 32.0;
  o.margin_px = 24;
  return o;
}

TEST(StereoDepth, DeliversTheDepthOfTheDisparityForTheRectifiedLeftCamera) {
  // A tilted surface 70-90 mm away (disparity f B / z: 21.4 down to 16.7 px), then a dent in it.
  const auto tilted = [](double x, double) { return kFocalPx * kBaselineM / (0.07 + 0.02 * x / kW); };
  const auto dented = [&](double x, double y) {
    const double r2 = (x - 160) * (x - 160) + (y - 120) * (y - 120);
    return tilted(x, y) - 1.5 * std::exp(-r2 / (2 * 30.0 * 30.0));
  };
  StereoDepthSource src(std::make_unique<ListStereoSource>(std::vector{pair_of(tilted, 1.0), pair_of(dented, 1.1)}), options());
  src.open();
  const frame::CameraIntrinsics k = src.intrinsics();
  EXPECT_EQ(k.width_px, kW);
  EXPECT_EQ(k.height_px, kH);
  EXPECT_EQ(k.fx_px, k.fy_px);
  for (const double d : k.distortion) EXPECT_EQ(d, 0.0);
  // An ideal rig: the rectified camera is the left camera.
  EXPECT_TRUE(src.left_from_rectified().isApprox(Eigen::Isometry3d::Identity(), 1e-9));
  src.start();
  frame::RgbdFrame f;
  f.allocate(k.width_px, k.height_px);
  for (const auto& truth : {stereo::testing::Field(tilted), stereo::testing::Field(dented)}) {
    ASSERT_EQ(src.read(f), frame::ReadStatus::kFrame);
    EXPECT_GT(src.last_solve().det_j_min, 0.0);
    std::vector<double> rel;
    int outside_with_depth = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const float z = f.depth_m[static_cast<std::size_t>(y) * kW + x];
        const bool inside = x >= 24 && x < kW - 24 && y >= 24 && y < kH - 24;
        if (!inside) {
          outside_with_depth += std::isnan(z) ? 0 : 1;
          continue;
        }
        ASSERT_FALSE(std::isnan(z)) << x << "," << y;
        const double want = k.fx_px * kBaselineM / truth(x, y);
        rel.push_back(std::abs(z - want) / want);
      }
    EXPECT_EQ(outside_with_depth, 0) << "depth only over the lattice's region";
    std::sort(rel.begin(), rel.end());
    EXPECT_LT(rel[rel.size() / 2], 0.002) << "median depth error relative to the depth";
    EXPECT_LT(rel[rel.size() * 95 / 100], 0.01);
    EXPECT_EQ(f.bgr[0], f.bgr[1]);  // the rectified grey view as BGR
  }
  EXPECT_TRUE(f.tool_pose_valid);
  EXPECT_DOUBLE_EQ(f.tool_pose[1], 0.02);
  EXPECT_DOUBLE_EQ(f.stamp_s, 1.1);
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(src.read(f), frame::ReadStatus::kEndOfStream);
  EXPECT_EQ(src.health().delivered, 2u);
}

TEST(StereoDepth, RefusesPairsAndFramesOfAnotherSize) {
  // A pair of another size than the calibration's, and a frame allocated for another size.
  frame::StereoFrame small;
  small.allocate(kW / 2, kH / 2);
  const auto flat = [](double, double) { return 18.0; };
  StereoDepthSource src(std::make_unique<ListStereoSource>(std::vector{small, pair_of(flat, 2.0)}), options());
  src.open();
  src.start();
  frame::RgbdFrame f;
  f.allocate(kW, kH);
  EXPECT_EQ(src.read(f), frame::ReadStatus::kDropped);
  EXPECT_NE(std::string(src.health().last_error).find("another size"), std::string::npos) << src.health().last_error;
  frame::RgbdFrame wrong;
  wrong.allocate(kW + 1, kH);
  EXPECT_EQ(src.read(wrong), frame::ReadStatus::kDropped);
  EXPECT_NE(std::string(src.health().last_error).find("intrinsics()"), std::string::npos) << src.health().last_error;
  EXPECT_EQ(src.health().dropped, 2u);
  EXPECT_EQ(src.health().delivered, 0u);
}

TEST(StereoDepth, OptionsAndStartOrderAreChecked) {
  StereoDepthOptions bad = options();
  bad.max_depth_m = bad.min_depth_m;
  StereoDepthSource a(std::make_unique<ListStereoSource>(std::vector<frame::StereoFrame>{}), bad);
  EXPECT_THROW(a.open(), frame::SourceError);
  StereoDepthSource b(std::make_unique<ListStereoSource>(std::vector<frame::StereoFrame>{}), options());
  EXPECT_THROW(b.start(), frame::SourceError);  // before open()
}

TEST(StereoDepth, TheFactoryTurnsStereoSpecsIntoDepthSources) {
  const auto s = make_source("stereo-replay:/data/stereo1", {});
  EXPECT_NE(dynamic_cast<StereoDepthSource*>(s.get()), nullptr);
  EXPECT_NE(s->describe().find("/data/stereo1"), std::string::npos) << s->describe();
  try {
    (void)open_source("stereo-replay:/nonexistent/stereo", {});
    FAIL() << "opened a missing recording";
  } catch (const frame::SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/stereo"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tt::sources
