#pragma once
// Device discovery: which video nodes exist, what they are and which formats, sizes and rates they
// offer (VIDIOC_QUERYCAP, VIDIOC_ENUM_FMT, VIDIOC_ENUM_FRAMESIZES, VIDIOC_ENUM_FRAMEINTERVALS).
// Not real-time safe; used by `tissuetrack record --list-devices` and when a source is built from
// a bare device path.
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "tissuetrack/v4l2/device.hpp"

namespace tt::v4l2 {

struct FrameSizeInfo {
  int width_px = 0;
  int height_px = 0;
  // Stepwise/continuous sizes: the range (width_px/height_px hold the minimum).
  bool stepwise = false;
  int max_width_px = 0;
  int max_height_px = 0;
  std::vector<double> fps;  // discrete rates; for stepwise intervals the min and max rate
  bool fps_range = false;
};

struct FormatInfo {
  std::uint32_t fourcc = 0;
  std::string description;
  bool compressed = false;
  bool supported = false;  // one of the formats the driver converts
  std::vector<FrameSizeInfo> sizes;
};

struct DeviceInfo {
  std::string path;
  std::string driver;
  std::string card;
  std::string bus;
  std::uint32_t version = 0;
  bool capture = false;    // a video capture node (not metadata/output)
  bool streaming = false;  // mmap streaming supported
  std::vector<FormatInfo> formats;
  std::string error;  // why the node could not be queried, empty if it could
};

// Queries one node through `device` (closed on entry and on return).
[[nodiscard]] DeviceInfo probe_device(const std::string& path, V4l2Device& device);
// All /dev/video* nodes in numeric order, through the kernel.
[[nodiscard]] std::vector<DeviceInfo> list_devices();
// The nodes among `paths`, through devices from `factory` (tests, or a given list).
[[nodiscard]] std::vector<DeviceInfo> list_devices(const std::vector<std::string>& paths, const DeviceFactory& factory);
// Human-readable listing; says so plainly when there is no device.
void print_devices(std::ostream& out, const std::vector<DeviceInfo>& devices);

}  // namespace tt::v4l2
