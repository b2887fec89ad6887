#include "tissuetrack/libcamera/mapping.hpp"

#include <libcamera/formats.h>

#include "tissuetrack/frame/frame_source.hpp"

namespace tt::libcamera {
namespace {

const std::vector<::libcamera::PixelFormat>& formats() {
  static const std::vector<::libcamera::PixelFormat> f{
      ::libcamera::formats::RGB888,   ::libcamera::formats::BGR888, ::libcamera::formats::XRGB8888,
      ::libcamera::formats::XBGR8888, ::libcamera::formats::YUYV,   ::libcamera::formats::NV12};
  return f;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

::libcamera::StreamRole role_from_name(const std::string& name) {
  if (name == "viewfinder") return ::libcamera::StreamRole::Viewfinder;
  if (name == "video_recording") return ::libcamera::StreamRole::VideoRecording;
  if (name == "still_capture") return ::libcamera::StreamRole::StillCapture;
  throw frame::SourceError("libcamera: stream role '" + name +
                           "' is not one of viewfinder, video_recording, still_capture");
}

std::vector<std::string> supported_pixel_formats() {
  std::vector<std::string> names;
  for (const auto& f : formats()) names.push_back(f.toString());
  return names;
}

bool is_supported(const ::libcamera::PixelFormat& format) {
  for (const auto& f : formats()) {
    if (f == format) return true;
  }
  return false;
}

::libcamera::PixelFormat pixel_format_from_name(const std::string& name) {
  const auto f = ::libcamera::PixelFormat::fromString(name);
  if (!f.isValid() || !is_supported(f)) {
    throw frame::SourceError("libcamera: pixel format '" + name + "' is not supported; use one of " +
                             join(supported_pixel_formats()));
  }
  return f;
}

void apply(const v4l2::LibcameraConfig& config, ::libcamera::StreamConfiguration& stream) {
  stream.pixelFormat = pixel_format_from_name(config.pixel_format);
  stream.size = ::libcamera::Size(static_cast<unsigned>(config.width_px), static_cast<unsigned>(config.height_px));
  stream.bufferCount = static_cast<unsigned>(config.buffer_count);
}

std::string check_validated(const v4l2::LibcameraConfig& config, const ::libcamera::StreamConfiguration& stream,
                            ::libcamera::CameraConfiguration::Status status) {
  const std::string asked = config.pixel_format + " " + std::to_string(config.width_px) + "x" +
                            std::to_string(config.height_px);
  if (status == ::libcamera::CameraConfiguration::Invalid) {
    return "the camera cannot stream " + asked + " (validate() says invalid)";
  }
  if (stream.size.width != static_cast<unsigned>(config.width_px) ||
      stream.size.height != static_cast<unsigned>(config.height_px)) {
    return "asked for " + asked + ", the camera adjusted it to " + stream.pixelFormat.toString() + " " +
           stream.size.toString() + "; set camera.libcamera.width/height to a size the sensor offers";
  }
  if (!is_supported(stream.pixelFormat)) {
    return "asked for " + asked + ", the camera adjusted it to " + stream.pixelFormat.toString() +
           ", which is not supported (use one of " + join(supported_pixel_formats()) + ")";
  }
  if (stream.bufferCount < 2) {
    return "the camera grants " + std::to_string(stream.bufferCount) + " buffers, need at least 2";
  }
  if (stream.pixelFormat == ::libcamera::formats::NV12 || stream.pixelFormat == ::libcamera::formats::YUYV) {
    if (stream.size.width % 2 != 0) return "YUV formats need an even width, got " + stream.size.toString();
  }
  return {};
}

}  // namespace tt::libcamera
