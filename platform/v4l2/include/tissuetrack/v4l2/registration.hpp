#pragma once
// Depth-to-colour registration: every depth pixel is back-projected along its ray (depth camera
// intrinsics and distortion, precomputed at configure time), moved by the depth-to-colour
// extrinsics and projected into the colour camera (with its distortion); where several depth pixels
// land on one colour pixel the nearest wins (z-buffer). Colour pixels nobody lands on are NaN.
#include <vector>

#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::v4l2 {

class DepthRegistration {
 public:
  // Allocates the ray table. Configure time only.
  DepthRegistration(const frame::CameraIntrinsics& depth, const frame::CameraIntrinsics& colour,
                    const frame::DepthToColour& depth_to_colour);
  // Real-time safe. `depth_m`: depth image (depth geometry, NaN = none); `out`: colour geometry.
  void apply(const float* depth_m, float* out) const noexcept;
  [[nodiscard]] const frame::CameraIntrinsics& colour() const { return colour_; }
  [[nodiscard]] const frame::CameraIntrinsics& depth() const { return depth_; }

 private:
  frame::CameraIntrinsics depth_;
  frame::CameraIntrinsics colour_;
  std::vector<float> rays_;  // x/z, y/z per depth pixel (undistorted)
  float r_[9]{};
  float t_[3]{};
};

// True if depth needs registering: different intrinsics or sizes, or a non-identity transform.
[[nodiscard]] bool needs_registration(const frame::CameraIntrinsics& depth,
                                      const frame::CameraIntrinsics& colour,
                                      const frame::DepthToColour& depth_to_colour);

}  // namespace tt::v4l2
