#pragma once
// Test-time rendering of a marker board seen by a pinhole camera from a known pose.
#include <cstdint>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/pose/board_cv.hpp"

namespace tt::pose::testing {

struct RenderOptions {
  int supersample = 3;          // render at this multiple, then area-average down (anti-aliasing)
  double noise_sigma = 2.0;     // grey levels of Gaussian noise
  int background = 90;          // grey level around the sheet
  std::uint64_t seed = 1;
};

// Grey image of the board texture seen from T_camera_board (pinhole, no distortion).
cv::Mat render_view(const BoardTexture& texture, const frame::CameraIntrinsics& intr,
                    const Eigen::Isometry3d& T_camera_board, const RenderOptions& options);

// A frame (BGR copy of `grey`, depth NaN) with the given intrinsics.
frame::RgbdFrame to_frame(const cv::Mat& grey, const frame::CameraIntrinsics& intr, double stamp_s);

// Camera at `distance_m` from `target` (board frame), its optical axis tilted by `tilt_deg` from the
// board normal towards azimuth `azimuth_deg`, rolled by `roll_deg` about the optical axis.
Eigen::Isometry3d look_at_board(const Eigen::Vector3d& target, double distance_m, double tilt_deg,
                                double azimuth_deg, double roll_deg);

// Translation (m) and rotation (deg) difference between two poses.
double translation_error_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace tt::pose::testing
