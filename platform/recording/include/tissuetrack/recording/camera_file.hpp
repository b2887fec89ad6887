#pragma once
// camera.yaml: the camera model of a recording (and the shipped default config/camera.yaml).
//
//   width: 640            # px, required
//   height: 480           # px, required
//   fx: 525.0             # px, required; also fy, cx, cy
//   distortion: [k1, k2, p1, p2, k3]   # OpenCV order, default zeros
//   depth_scale: 5000.0   # 16-bit depth PNG units per metre, default 5000 (TUM)
//   depth_to_colour:      # optional; only when depth and colour come from separate sensors
//     rotation: [r00, r01, r02, r10, r11, r12, r20, r21, r22]   # row-major, orthonormal, det +1
//     translation: [tx, ty, tz]                                  # m
//
// Unknown keys are errors. Not real-time safe.
#include <filesystem>
#include <string>

#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/recording/error.hpp"

namespace tt::recording {

struct CameraFile {
  frame::CameraIntrinsics intrinsics;
  frame::DepthToColour depth_to_colour;  // identity unless the file has depth_to_colour
};

// Throws RecordingError "<file>:<line>: key '<key>': <what>" (configuration errors are wrapped).
CameraFile parse_camera_file(const std::string& text, const std::string& name);
CameraFile read_camera_file(const std::filesystem::path& file);
// The text written for `camera` (round-trips exactly through parse_camera_file).
std::string format_camera_file(const CameraFile& camera);

}  // namespace tt::recording
