#pragma once
// Rectification of a stereo pair with OpenCV, computed once at configure time as lookups:
// cv::stereoRectify (zero disparity at infinity, the valid area of both views kept) and
// cv::initUndistortRectifyMap for each camera. Per pair the two colour images are turned grey and
// remapped into preallocated images, so rows correspond and disparity is horizontal; the rectified
// rig (focal length, baseline, principal points) feeds the triangulation.
//
// configure() allocates and throws std::invalid_argument naming the field. rectify() writes into
// images of their final size and type, but OpenCV's conversion and remap take a few small blocks
// per call for their parallel loops (8 per pair measured, the same every pair), as the pose
// detector does: it belongs on the vision stage, not on an allocation-free task.
#include <opencv2/core.hpp>

#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/stereo/triangulation.hpp"

namespace tt::stereo {

class Rectifier {
 public:
  void configure(const frame::StereoCalibration& calibration);
  // Both images of `pair` (BGR8 of the calibrated size) to rectified grey CV_8UC1. False, with the
  // outputs untouched, for a pair of another size.
  bool rectify(const frame::StereoFrame& pair) noexcept;

  [[nodiscard]] const cv::Mat& left() const noexcept { return left_rect_; }
  [[nodiscard]] const cv::Mat& right() const noexcept { return right_rect_; }
  [[nodiscard]] const RectifiedStereo& rig() const noexcept { return rig_; }
  // Rotation from the left camera's frame to the rectified left frame (R1 of stereoRectify): a
  // point triangulated in the rectified frame is R1^T times it in the left camera's frame.
  [[nodiscard]] const cv::Matx33d& left_rotation() const noexcept { return r1_; }
  [[nodiscard]] cv::Size size() const noexcept { return size_; }

 private:
  cv::Size size_;
  cv::Mat map_left_x_, map_left_y_, map_right_x_, map_right_y_;
  cv::Mat left_grey_, right_grey_, left_rect_, right_rect_;
  cv::Matx33d r1_ = cv::Matx33d::eye();
  RectifiedStereo rig_;
};

}  // namespace tt::stereo
