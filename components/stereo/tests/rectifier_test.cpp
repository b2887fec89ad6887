// Rectification: identical cameras side by side change nothing; a turned, distorted rig puts a
// point on the same row in both views at the disparity its depth gives; bad rigs are refused.
#include "tissuetrack/stereo/rectifier.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace tt::stereo {
namespace {

frame::CameraIntrinsics camera(double fx, std::array<double, 5> distortion = {}) {
  frame::CameraIntrinsics k;
  k.width_px = 320;
  k.height_px = 240;
  k.fx_px = k.fy_px = fx;
  k.cx_px = 160.0;
  k.cy_px = 120.0;
  k.distortion = distortion;
  return k;
}

// An endoscope-like rig: 5 mm baseline, the right camera at +x, turned 1 degree about y, with
// some lens distortion on both.
frame::StereoCalibration turned_rig() {
  frame::StereoCalibration c;
  c.left = camera(300.0, {-0.08, 0.02, 0.0005, -0.0003, 0.0});
  c.right = camera(305.0, {-0.06, 0.01, -0.0004, 0.0002, 0.0});
  c.right.cx_px = 158.0;
  const cv::Vec3d rvec(0.0, 1.0 * CV_PI / 180.0, 0.0);
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  for (int i = 0; i < 9; ++i) c.rotation[static_cast<std::size_t>(i)] = r.val[i];
  c.translation_m = {-0.005, 0.0002, 0.0};
  return c;
}

// A Gaussian dot (sigma 1.5 px) at a subpixel position of a BGR image.
void draw_dot(std::vector<std::uint8_t>& bgr, int w, int h, cv::Point2d at) {
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double r2 = (x - at.x) * (x - at.x) + (y - at.y) * (y - at.y);
      const auto v = static_cast<std::uint8_t>(std::lround(250.0 * std::exp(-r2 / (2 * 1.5 * 1.5))));
      for (int c = 0; c < 3; ++c) bgr[static_cast<std::size_t>(3 * (y * w + x) + c)] = v;
    }
  }
}

cv::Point2d centroid(const cv::Mat& grey) {
  const cv::Moments m = cv::moments(grey, false);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

TEST(StereoRectifier, IdenticalCamerasSideBySideChangeNothing) {
  frame::StereoCalibration c;
  c.left = c.right = camera(300.0);
  c.translation_m = {-0.005, 0.0, 0.0};
  Rectifier r;
  r.configure(c);
  EXPECT_NEAR(r.rig().baseline_m, 0.005, 1e-9);
  EXPECT_NEAR(r.rig().focal_px, 300.0, 1e-3);  // stereoRectify works partly in float
  frame::StereoFrame pair;
  pair.allocate(320, 240);
  for (std::size_t i = 0; i < pair.left_bgr.size(); ++i) pair.left_bgr[i] = pair.right_bgr[i] = static_cast<std::uint8_t>((i * 7) % 251);
  ASSERT_TRUE(r.rectify(pair));
  cv::Mat grey;
  cv::cvtColor(cv::Mat(240, 320, CV_8UC3, pair.left_bgr.data()), grey, cv::COLOR_BGR2GRAY);
  cv::Mat diff;
  cv::absdiff(grey(cv::Rect(4, 4, 312, 232)), r.left()(cv::Rect(4, 4, 312, 232)), diff);
  double worst = 0.0;
  cv::minMaxLoc(diff, nullptr, &worst);
  EXPECT_LE(worst, 1.0);
}

TEST(StereoRectifier, APointLandsOnOneRowAtTheDisparityOfItsDepth) {
  const frame::StereoCalibration c = turned_rig();
  Rectifier r;
  r.configure(c);
  EXPECT_NEAR(r.rig().baseline_m, std::sqrt(0.005 * 0.005 + 0.0002 * 0.0002), 1e-6);
  const cv::Matx33d k1(c.left.fx_px, 0, c.left.cx_px, 0, c.left.fy_px, c.left.cy_px, 0, 0, 1);
  const cv::Matx33d k2(c.right.fx_px, 0, c.right.cx_px, 0, c.right.fy_px, c.right.cy_px, 0, 0, 1);
  const cv::Matx33d rot(c.rotation.data());
  cv::Vec3d rvec;
  cv::Rodrigues(rot, rvec);
  const cv::Vec3d tvec(c.translation_m[0], c.translation_m[1], c.translation_m[2]);
  // Points 60-100 mm in front of the left camera, spread over the view (the endoscope's range).
  for (const cv::Point3d p : {cv::Point3d(0.0, 0.0, 0.08), cv::Point3d(-0.012, 0.008, 0.06), cv::Point3d(0.015, -0.01, 0.1),
                              cv::Point3d(0.01, 0.012, 0.07)}) {
    std::vector<cv::Point2d> pl, pr;
    cv::projectPoints(std::vector<cv::Point3d>{p}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k1, c.left.distortion, pl);
    cv::projectPoints(std::vector<cv::Point3d>{p}, rvec, tvec, k2, c.right.distortion, pr);
    frame::StereoFrame pair;
    pair.allocate(320, 240);
    draw_dot(pair.left_bgr, 320, 240, pl[0]);
    draw_dot(pair.right_bgr, 320, 240, pr[0]);
    ASSERT_TRUE(r.rectify(pair));
    const cv::Point2d a = centroid(r.left()), b = centroid(r.right());
    EXPECT_NEAR(a.y, b.y, 0.3) << "rows differ for the point at " << p;
    // Depth in the rectified left frame, and the disparity it must give.
    const cv::Vec3d q = r.left_rotation() * cv::Vec3d(p.x, p.y, p.z);
    const double expected = r.rig().focal_px * r.rig().baseline_m / q[2] + (r.rig().cx_px - r.rig().cx_right_px);
    EXPECT_NEAR(a.x - b.x, expected, 0.3) << "disparity of the point at " << p;
  }
}

TEST(StereoRectifier, RefusesRigsItCannotRectifyAndPairsOfAnotherSize) {
  frame::StereoCalibration c = turned_rig();
  c.right.width_px = 640;
  EXPECT_THROW(Rectifier().configure(c), std::invalid_argument);
  c = turned_rig();
  c.translation_m = {0.0, -0.005, 0.0};  // one camera above the other
  try {
    Rectifier().configure(c);
    ADD_FAILURE() << "a vertical rig was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("translation"), std::string::npos) << e.what();
  }
  c.translation_m = {0.005, 0.0, 0.0};  // left and right swapped
  EXPECT_THROW(Rectifier().configure(c), std::invalid_argument);
  c.translation_m = {-0.002, 0.0, 0.005};  // mostly along the optical axis
  EXPECT_THROW(Rectifier().configure(c), std::invalid_argument);
  c.translation_m = {0.0, 0.0, 0.0};
  EXPECT_THROW(Rectifier().configure(c), std::invalid_argument);
  Rectifier r;
  r.configure(turned_rig());
  frame::StereoFrame small;
  small.allocate(160, 120);
  EXPECT_FALSE(r.rectify(small));
}

}  // namespace
}  // namespace tt::stereo
