#pragma once
// stereo.yaml: the two cameras of a stereo recording and how they sit (OpenCV's stereo-calibration
// convention, x_right = R x_left + T).
//
//   left:                 # the left camera, keys as camera.yaml (width, height, fx, fy, cx, cy, distortion)
//     width: 640
//     ...
//   right:                # the right camera, the same size as the left
//     ...
//   rotation: [r00, r01, r02, r10, r11, r12, r20, r21, r22]   # R, row-major, orthonormal, det +1
//   translation: [tx, ty, tz]                                  # T, m; the baseline |T| must be > 0
//
// Unknown keys are errors. Not real-time safe.
#include <filesystem>
#include <string>

#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/recording/error.hpp"

namespace tt::recording {

// Throws RecordingError "<file>:<line>: key '<key>': <what>".
frame::StereoCalibration parse_stereo_file(const std::string& text, const std::string& name);
frame::StereoCalibration read_stereo_file(const std::filesystem::path& file);
// The text written for `calibration` (round-trips exactly through parse_stereo_file).
std::string format_stereo_file(const frame::StereoCalibration& calibration);

}  // namespace tt::recording
