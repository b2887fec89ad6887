#include "tissuetrack/stereo/rectifier.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace tt::stereo {
namespace {

cv::Matx33d camera_matrix(const frame::CameraIntrinsics& k) {
  return {k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0};
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("stereo rectification: " + what);
}

}  // namespace

void Rectifier::configure(const frame::StereoCalibration& c) {
  require(c.left.width_px > 0 && c.left.height_px > 0, "left.width and left.height must be positive");
  require(c.right.width_px == c.left.width_px && c.right.height_px == c.left.height_px,
          "the right camera must have the left camera's size");
  for (const auto* k : {&c.left, &c.right}) {
    require(std::isfinite(k->fx_px) && k->fx_px > 0 && std::isfinite(k->fy_px) && k->fy_px > 0, "fx and fy must be positive");
  }
  size_ = {c.left.width_px, c.left.height_px};
  const cv::Matx33d k1 = camera_matrix(c.left), k2 = camera_matrix(c.right);
  const cv::Mat d1(1, 5, CV_64F, const_cast<double*>(c.left.distortion.data()));
  const cv::Mat d2(1, 5, CV_64F, const_cast<double*>(c.right.distortion.data()));
  const cv::Matx33d r(c.rotation.data());
  const cv::Vec3d t(c.translation_m[0], c.translation_m[1], c.translation_m[2]);
  require(cv::norm(t) > 1e-6, "translation: the baseline must be more than 1 um");
  // Side by side, the right camera at +x of the left (T_x < 0 in x_right = R x_left + T), within
  // 30 degrees: a swapped pair would give negative disparities, a rig along the optical axis none.
  require(t[0] < 0.0 && -t[0] >= std::cos(CV_PI / 6.0) * cv::norm(t),
          "translation: expected the right camera beside the left at +x (T_x < 0 and the largest component); "
          "left and right swapped, or not a side-by-side rig?");
  cv::Mat r1, r2, p1, p2, q;
  cv::stereoRectify(k1, d1, k2, d2, size_, r, t, r1, r2, p1, p2, q, cv::CALIB_ZERO_DISPARITY, 0.0, size_);
  cv::initUndistortRectifyMap(k1, d1, r1, p1, size_, CV_16SC2, map_left_x_, map_left_y_);
  cv::initUndistortRectifyMap(k2, d2, r2, p2, size_, CV_16SC2, map_right_x_, map_right_y_);
  r1_ = cv::Matx33d(reinterpret_cast<const double*>(r1.data));
  rig_.focal_px = p1.at<double>(0, 0);
  rig_.cx_px = p1.at<double>(0, 2);
  rig_.cy_px = p1.at<double>(1, 2);
  rig_.cx_right_px = p2.at<double>(0, 2);
  // P2's (0, 3) is -f * baseline for the right camera at +baseline along the rectified x axis.
  rig_.baseline_m = -p2.at<double>(0, 3) / rig_.focal_px;
  require(rig_.baseline_m > 0.0, "translation: the rectified right camera is not at +x");
  left_grey_.create(size_, CV_8UC1);
  right_grey_.create(size_, CV_8UC1);
  left_rect_.create(size_, CV_8UC1);
  right_rect_.create(size_, CV_8UC1);
}

bool Rectifier::rectify(const frame::StereoFrame& pair) noexcept {
  if (pair.width_px != size_.width || pair.height_px != size_.height || size_.area() == 0) return false;
  const std::size_t bytes = static_cast<std::size_t>(size_.area()) * 3;
  if (pair.left_bgr.size() != bytes || pair.right_bgr.size() != bytes) return false;
  const cv::Mat left(size_, CV_8UC3, const_cast<std::uint8_t*>(pair.left_bgr.data()));
  const cv::Mat right(size_, CV_8UC3, const_cast<std::uint8_t*>(pair.right_bgr.data()));
  try {
    cv::cvtColor(left, left_grey_, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, right_grey_, cv::COLOR_BGR2GRAY);
    cv::remap(left_grey_, left_rect_, map_left_x_, map_left_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(right_grey_, right_rect_, map_right_x_, map_right_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  } catch (const cv::Exception&) {
    return false;
  }
  return true;
}

}  // namespace tt::stereo
