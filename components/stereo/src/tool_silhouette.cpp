#include "tissuetrack/stereo/tool_silhouette.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

namespace tt::stereo {

namespace {
constexpr int kRing = 24;   // points round the cylinder
constexpr int kSteps = 16;  // rings along it
constexpr double kNearestM = 0.005;  // points closer to the lens than this are left out
}  // namespace

void ToolSilhouette::configure(const RectifiedStereo& rig, cv::Size size, double radius_m, double length_m,
                               int dilation_px) {
  auto fail = [](const char* field, double v, const char* expected) {
    throw std::invalid_argument(std::string("tool silhouette: ") + field + " = " + std::to_string(v) + "; expected " +
                                expected);
  };
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) fail("radius_m", radius_m, "a finite value > 0");
  if (!(length_m > 0.0) || !std::isfinite(length_m)) fail("length_m", length_m, "a finite value > 0");
  if (dilation_px < 0) fail("dilation_px", dilation_px, "an integer >= 0");
  rig_ = rig;
  size_ = size;
  radius_m_ = radius_m;
  length_m_ = length_m;
  dilation_ = dilation_px > 0
                  ? cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * dilation_px + 1, 2 * dilation_px + 1))
                  : cv::Mat();
  points_.reserve(static_cast<std::size_t>(kRing * (kSteps + 1)));
  hull_.reserve(static_cast<std::size_t>(kRing * (kSteps + 1)));
}

bool ToolSilhouette::draw_one(const Eigen::Isometry3d& T_cam_tool, double cx_px, cv::Mat& mask) {
  mask.create(size_, CV_8UC1);
  mask.setTo(0);
  points_.clear();
  for (int s = 0; s <= kSteps; ++s) {
    const double z = length_m_ * s / kSteps;
    for (int k = 0; k < kRing; ++k) {
      const double a = 2.0 * M_PI * k / kRing;
      const Eigen::Vector3d p = T_cam_tool * Eigen::Vector3d(radius_m_ * std::cos(a), radius_m_ * std::sin(a), z);
      if (!(p.z() >= kNearestM)) continue;  // behind or at the lens: the rest of the shaft still shows
      points_.emplace_back(static_cast<int>(std::lround(rig_.focal_px * p.x() / p.z() + cx_px)),
                           static_cast<int>(std::lround(rig_.focal_px * p.y() / p.z() + rig_.cy_px)));
    }
  }
  if (points_.size() < 3) return false;
  cv::convexHull(points_, hull_);
  cv::fillConvexPoly(mask, hull_, cv::Scalar(255));
  if (!dilation_.empty()) cv::dilate(mask, mask, dilation_);
  return true;
}

bool ToolSilhouette::draw(const Eigen::Isometry3d& T_rl_tool, cv::Mat& left, cv::Mat& right) {
  // The rectified right camera sits at x = baseline in the rectified left frame, same orientation.
  Eigen::Isometry3d T_rr_rl = Eigen::Isometry3d::Identity();
  T_rr_rl.translation() = Eigen::Vector3d(-rig_.baseline_m, 0, 0);
  const bool seen_left = draw_one(T_rl_tool, rig_.cx_px, left);
  const bool seen_right = draw_one(T_rr_rl * T_rl_tool, rig_.cx_right_px, right);
  return seen_left || seen_right;
}

}  // namespace tt::stereo
