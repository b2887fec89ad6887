#pragma once
// The `camera` section of the configuration and the calibration file (camera.yaml) it points to.
// Read strictly through tt::config::Section: unknown keys and bad values are errors naming file, line
// and key. Configure time only. Every key is documented in docs/cameras.md.
#include <cstdint>
#include <filesystem>
#include <string>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/v4l2/convert.hpp"

namespace tt::v4l2 {

// One V4L2 video node.
struct NodeConfig {
  std::string device;  // e.g. /dev/video4; empty = node not used
  PixelFormat format = PixelFormat::kYuyv;
  int width_px = 640;
  int height_px = 480;
  double fps = 30.0;
  [[nodiscard]] bool used() const { return !device.empty(); }
};

// Intrinsics of the colour camera (the output geometry), of the depth camera, and the rigid transform
// between them. From camera.yaml: the recording-format keys width, height, fx, fy, cx, cy,
// distortion, depth_scale, depth_to_colour {rotation, translation} (docs/recording-format.md), plus
// an optional `depth_camera` mapping (width, height, fx, fy, cx, cy, distortion) for a depth sensor
// with its own intrinsics.
struct Calibration {
  bool present = false;  // false: nominal intrinsics derived from the node size
  frame::CameraIntrinsics colour;
  bool has_depth_camera = false;  // false: depth shares the colour intrinsics
  frame::CameraIntrinsics depth;
  frame::DepthToColour depth_to_colour;
};

// libcamera stream settings (used by platform/libcamera).
struct LibcameraConfig {
  std::string camera_id;                  // empty: the first camera the manager lists
  std::string role = "viewfinder";        // viewfinder | video_recording | still_capture
  std::string pixel_format = "RGB888";    // libcamera format name
  int width_px = 640;
  int height_px = 480;
  int buffer_count = 4;
};

enum class Registration { kAuto, kNone };

struct CameraConfig {
  std::string source_file;  // for messages
  NodeConfig colour;
  NodeConfig depth;
  int buffer_count = 4;
  bool strict_format = false;  // true: a colour format other than the requested one is refused
  std::int64_t read_timeout_ns = 50'000'000;
  std::int64_t poll_timeout_ns = 100'000'000;
  std::int64_t stall_timeout_ns = 1'000'000'000;
  std::int64_t retry_initial_ns = 250'000'000;
  std::int64_t retry_max_ns = 4'000'000'000;
  std::int64_t pairing_tolerance_ns = 10'000'000;
  double depth_units_per_m = 1000.0;  // Z16 units per metre
  Registration registration = Registration::kAuto;
  std::string calibration_file;  // resolved path, empty if none
  Calibration calibration;
  LibcameraConfig libcamera;
};

// Reads a `camera` mapping. Relative paths (calibration) resolve against `base_dir`.
[[nodiscard]] CameraConfig read_camera_config(config::Section& camera,
                                              const std::filesystem::path& base_dir);
// Loads a YAML file whose root holds a `camera` mapping (and nothing else).
[[nodiscard]] CameraConfig load_camera_config(const std::filesystem::path& file);
// Parses a calibration file (camera.yaml). Throws config::ConfigError.
[[nodiscard]] Calibration load_calibration(const std::filesystem::path& file);
// Intrinsics for a node without calibration: fx = fy = width (about 53 degrees horizontal field of
// view), principal point at the centre. Good enough to stream; tracking needs a calibration.
[[nodiscard]] frame::CameraIntrinsics nominal_intrinsics(int width_px, int height_px);

}  // namespace tt::v4l2
