#pragma once
// The instrument's silhouette in both rectified views, from its kinematic pose: a cylinder of the
// head's diameter from the tip up the shaft, projected, filled as a convex hull and dilated by a
// margin for the kinematic error. The warps leave these pixels out of their data term (so the
// tool's edge does not drag the field), and no depth is delivered from them.
//
//   ToolSilhouette tool;
//   tool.configure(rectifier.rig(), rectifier.size(), radius_m, length_m, dilation_px);  // allocates
//   per pair: tool.draw(T_rectified_left_from_tool, mask_left, mask_right);
//
// draw() writes into preallocated buffers and masks of the configured size; OpenCV's dilation
// takes a few small blocks per call, like rectification, so it belongs on the vision stage.
#include <opencv2/core.hpp>

#include <Eigen/Geometry>
#include <vector>

#include "tissuetrack/stereo/triangulation.hpp"

namespace tt::stereo {

class ToolSilhouette {
 public:
  // Throws std::invalid_argument naming the field for a radius or length <= 0 or a negative dilation.
  void configure(const RectifiedStereo& rig, cv::Size size, double radius_m, double length_m, int dilation_px);
  // Fills both masks (CV_8UC1 of the configured size, created if needed; nonzero = the tool).
  // T_rl_tool maps tool points (tip at the origin, axis +z up the shaft) into the rectified left
  // camera. Returns false, with both masks cleared, when no part of the tool is in front of the camera.
  bool draw(const Eigen::Isometry3d& T_rl_tool, cv::Mat& left, cv::Mat& right);

 private:
  bool draw_one(const Eigen::Isometry3d& T_cam_tool, double cx_px, cv::Mat& mask);
  RectifiedStereo rig_{};
  cv::Size size_{};
  double radius_m_ = 0.0, length_m_ = 0.0;
  cv::Mat dilation_;
  std::vector<cv::Point> points_, hull_;
};

}  // namespace tt::stereo
