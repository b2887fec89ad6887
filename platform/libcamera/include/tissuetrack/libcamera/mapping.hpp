#pragma once
// Our camera configuration in libcamera's terms: stream role and pixel format by name, the
// StreamConfiguration fields we set, and the check of what validate() made of them. Configure time.
#include <string>
#include <vector>

#include <libcamera/camera.h>
#include <libcamera/pixel_format.h>
#include <libcamera/stream.h>

#include "tissuetrack/v4l2/camera_config.hpp"

namespace tt::libcamera {

// "viewfinder", "video_recording", "still_capture". Throws frame::SourceError for anything else.
[[nodiscard]] ::libcamera::StreamRole role_from_name(const std::string& name);
// The colour formats the source converts to BGR8, by libcamera name: RGB888, BGR888, XRGB8888,
// XBGR8888, YUYV, NV12. Throws frame::SourceError naming the supported ones.
[[nodiscard]] ::libcamera::PixelFormat pixel_format_from_name(const std::string& name);
[[nodiscard]] std::vector<std::string> supported_pixel_formats();
[[nodiscard]] bool is_supported(const ::libcamera::PixelFormat& format);

// Sets pixelFormat, size and bufferCount of `stream` from `config`.
void apply(const v4l2::LibcameraConfig& config, ::libcamera::StreamConfiguration& stream);
// After validate(): empty if the stream is usable as asked, else why not (an adjusted size, an
// unsupported format, too few buffers). `status` is validate()'s result.
[[nodiscard]] std::string check_validated(const v4l2::LibcameraConfig& config,
                                          const ::libcamera::StreamConfiguration& stream,
                                          ::libcamera::CameraConfiguration::Status status);

}  // namespace tt::libcamera
