#pragma once
// Building a V4L2 source from the text after "v4l2:" in a source spec. Not real-time safe.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tissuetrack/v4l2/camera_config.hpp"
#include "tissuetrack/v4l2/device.hpp"
#include "tissuetrack/v4l2/v4l2_source.hpp"

namespace tt::v4l2 {

// `argument` is either a YAML file with a `camera` section (docs/cameras.md), or one or two device
// paths joined by '+' ("/dev/video4+/dev/video2"), each probed: a node offering Z16 becomes the depth
// node, any other the colour node (YUYV preferred, then MJPG, BGR24, RGB24, GREY), 640x480 at 30 fps
// when offered. `calibration_file` (may be empty) replaces the config's calibration. Throws
// frame::SourceError (bad config files included). Builds, does not open.
[[nodiscard]] std::unique_ptr<V4l2Source> make_source(const std::string& argument,
                                                      const std::filesystem::path& calibration_file = {});

// The configuration make_source() derives for bare device paths, probing through `factory`.
[[nodiscard]] CameraConfig config_for_devices(const std::vector<std::string>& paths, const DeviceFactory& factory);

}  // namespace tt::v4l2
