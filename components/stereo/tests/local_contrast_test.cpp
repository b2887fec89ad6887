#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>

#include "synthetic.hpp"
#include "tissuetrack/stereo/deformation_recovery.hpp"
#include "tissuetrack/stereo/local_contrast.hpp"

using namespace tt::stereo;
namespace ts = tt::stereo::testing;

namespace {

const cv::Size kSize(256, 192);

// A light cone centred at (cx, cy): 0.65 far from it, 1.25 at its centre, smooth on ~60 px.
cv::Mat lit(const cv::Mat& grey32, double cx, double cy, double offset_grey) {
  cv::Mat out(grey32.size(), CV_8UC1);
  for (int y = 0; y < grey32.rows; ++y)
    for (int x = 0; x < grey32.cols; ++x) {
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
      const double light = 0.65 + 0.6 * std::exp(-r2 / (2.0 * 60.0 * 60.0));
      out.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(light * grey32.at<float>(y, x) + offset_grey);
    }
  return out;
}

cv::Mat to8(const cv::Mat& grey32) {
  cv::Mat out;
  grey32.convertTo(out, CV_8U);
  return out;
}

// What the global option does: the moving image given the reference's mean and spread over the ROI.
cv::Mat global_fit(const cv::Mat& moving, const cv::Mat& reference, const cv::Rect& roi) {
  cv::Scalar m0, s0, m1, s1;
  cv::meanStdDev(reference(roi), m0, s0);
  cv::meanStdDev(moving(roi), m1, s1);
  const double gain = s0[0] / s1[0];
  cv::Mat out;
  moving.convertTo(out, CV_8U, gain, m0[0] - gain * m1[0]);
  return out;
}

}  // namespace

TEST(StereoLocalContrast, GainAndOffsetCancel) {
  const ts::ProceduralTexture tex(31, kSize);
  const ts::Pair p = ts::temporal_pair(tex, kSize, [](double, double) { return 0.0; }, [](double, double) { return 0.0; });
  const cv::Mat a = to8(p.reference);
  cv::Mat b;
  p.reference.convertTo(b, CV_8U, 0.7, 30.0);
  LocalContrast lc;
  lc.configure(kSize, 9.0, 4.0);
  cv::Mat na, nb;
  lc.apply(a, na);
  lc.apply(b, nb);
  const cv::Rect inner(16, 16, kSize.width - 32, kSize.height - 32);
  EXPECT_GT(cv::mean(cv::abs(a(inner) - b(inner)))[0], 10.0);  // what the warp would see without it
  cv::Mat diff;
  cv::absdiff(na(inner), nb(inner), diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);
  // Centred on mid-grey with about kScaleGrey of spread.
  cv::Scalar mean, sd;
  cv::meanStdDev(na(inner), mean, sd);
  EXPECT_NEAR(mean[0], LocalContrast::kMidGrey, 8.0);
  EXPECT_GT(sd[0], 0.5 * LocalContrast::kScaleGrey);
  EXPECT_LT(sd[0], 1.5 * LocalContrast::kScaleGrey);
}

// The temporal warp between two views lit differently (a light cone in one, none in the other):
// one gain and offset for the whole region leave a bias the warp follows; the local normalisation
// recovers the displacement.
TEST(StereoLocalContrast, TemporalWarpRecoversTheDisplacementUnderALightCone) {
  RecoveryConfig cfg = ts::make_config(kSize, Roi{32, 24, 192, 144}, 24.0, 3, 2);
  cfg.kind = WarpKind::kTemporal;
  const ts::ProceduralTexture tex(24, kSize);
  const ts::Field u = ts::disparity_bump(0.5, 2.5, 120, 90, 40), v = ts::disparity_bump(-0.5, 1.5, 140, 100, 45);
  const ts::Pair p = ts::temporal_pair(tex, kSize, u, v);
  const cv::Mat reference = to8(p.reference);
  const cv::Mat moving = lit(p.moving, 170.0, 80.0, 10.0);

  LocalContrast lc;
  lc.configure(kSize, 9.0, 4.0);
  cv::Mat ref_n, mov_n;
  lc.apply(reference, ref_n);
  lc.apply(moving, mov_n);
  DeformationRecovery local;
  local.configure(cfg);
  (void)local.solve(ref_n, mov_n);
  const double local_rms = std::hypot(ts::interior_rms(local, u, 0), ts::interior_rms(local, v, 1));

  DeformationRecovery global;
  global.configure(cfg);
  const cv::Rect roi(cfg.roi.x_px, cfg.roi.y_px, cfg.roi.width_px, cfg.roi.height_px);
  (void)global.solve(reference, global_fit(moving, reference, roi));
  const double global_rms = std::hypot(ts::interior_rms(global, u, 0), ts::interior_rms(global, v, 1));

  // Measured: 0.13 px locally normalised, 3.1 px with the global fit.
  EXPECT_LT(local_rms, 0.2) << "global " << global_rms;
  EXPECT_GT(global_rms, 5.0 * local_rms);
}

TEST(StereoLocalContrast, BadParametersAndImagesAreRefused) {
  LocalContrast lc;
  EXPECT_THROW(lc.configure(cv::Size(0, 10), 9.0, 4.0), std::invalid_argument);
  try {
    lc.configure(kSize, 0.5, 4.0);
    FAIL() << "sigma 0.5 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sigma_px"), std::string::npos) << e.what();
  }
  try {
    lc.configure(kSize, 9.0, 0.0);
    FAIL() << "floor 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("floor_grey"), std::string::npos) << e.what();
  }
  lc.configure(kSize, 9.0, 4.0);
  cv::Mat out;
  EXPECT_THROW(lc.apply(cv::Mat(cv::Size(10, 10), CV_8UC1, cv::Scalar(0)), out), std::invalid_argument);
  EXPECT_THROW(lc.apply(cv::Mat(kSize, CV_32FC1, cv::Scalar(0)), out), std::invalid_argument);
}
