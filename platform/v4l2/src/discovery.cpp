#include "tissuetrack/v4l2/discovery.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <iomanip>

#include "tissuetrack/v4l2/convert.hpp"

namespace tt::v4l2 {
namespace {

std::string text_of(const __u8* s, std::size_t size) {
  return {reinterpret_cast<const char*>(s), strnlen(reinterpret_cast<const char*>(s), size)};
}

double rate_of(const v4l2_fract& interval) {
  return interval.numerator == 0 ? 0.0
                                 : static_cast<double>(interval.denominator) / static_cast<double>(interval.numerator);
}

void rates(V4l2Device& dev, std::uint32_t code, FrameSizeInfo& size) {
  for (std::uint32_t i = 0; i < 64; ++i) {
    v4l2_frmivalenum iv{};
    iv.index = i;
    iv.pixel_format = code;
    iv.width = static_cast<std::uint32_t>(size.width_px);
    iv.height = static_cast<std::uint32_t>(size.height_px);
    if (dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &iv) < 0) break;
    if (iv.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      size.fps.push_back(rate_of(iv.discrete));
    } else {
      size.fps_range = true;
      size.fps = {rate_of(iv.stepwise.max), rate_of(iv.stepwise.min)};
      break;
    }
  }
}

}  // namespace

DeviceInfo probe_device(const std::string& path, V4l2Device& dev) {
  DeviceInfo info;
  info.path = path;
  if (int r = dev.open(path); r < 0) {
    info.error = std::string("cannot open: ") + std::strerror(-r);
    return info;
  }
  v4l2_capability cap{};
  if (int r = dev.ioctl(VIDIOC_QUERYCAP, &cap); r < 0) {
    info.error = std::string("VIDIOC_QUERYCAP failed: ") + std::strerror(-r);
    dev.close();
    return info;
  }
  info.driver = text_of(cap.driver, sizeof(cap.driver));
  info.card = text_of(cap.card, sizeof(cap.card));
  info.bus = text_of(cap.bus_info, sizeof(cap.bus_info));
  info.version = cap.version;
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  info.capture = (caps & V4L2_CAP_VIDEO_CAPTURE) != 0;
  info.streaming = (caps & V4L2_CAP_STREAMING) != 0;
  for (std::uint32_t i = 0; info.capture && i < 64; ++i) {
    v4l2_fmtdesc fd{};
    fd.index = i;
    fd.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (dev.ioctl(VIDIOC_ENUM_FMT, &fd) < 0) break;
    FormatInfo f;
    f.fourcc = fd.pixelformat;
    f.description = text_of(fd.description, sizeof(fd.description));
    f.compressed = (fd.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
    f.supported = from_fourcc(fd.pixelformat).has_value();
    for (std::uint32_t j = 0; j < 256; ++j) {
      v4l2_frmsizeenum fs{};
      fs.index = j;
      fs.pixel_format = fd.pixelformat;
      if (dev.ioctl(VIDIOC_ENUM_FRAMESIZES, &fs) < 0) break;
      FrameSizeInfo s;
      if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        s.width_px = static_cast<int>(fs.discrete.width);
        s.height_px = static_cast<int>(fs.discrete.height);
        rates(dev, fd.pixelformat, s);
        f.sizes.push_back(s);
      } else {
        s.stepwise = true;
        s.width_px = static_cast<int>(fs.stepwise.min_width);
        s.height_px = static_cast<int>(fs.stepwise.min_height);
        s.max_width_px = static_cast<int>(fs.stepwise.max_width);
        s.max_height_px = static_cast<int>(fs.stepwise.max_height);
        rates(dev, fd.pixelformat, s);
        f.sizes.push_back(s);
        break;
      }
    }
    info.formats.push_back(std::move(f));
  }
  dev.close();
  return info;
}

std::vector<DeviceInfo> list_devices(const std::vector<std::string>& paths, const DeviceFactory& factory) {
  std::vector<DeviceInfo> out;
  for (const auto& p : paths) {
    auto dev = factory();
    out.push_back(probe_device(p, *dev));
  }
  return out;
}

std::vector<DeviceInfo> list_devices() {
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("video", 0) != 0 || name.size() == 5) continue;
    const std::string digits = name.substr(5);
    if (!std::all_of(digits.begin(), digits.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) continue;
    nodes.emplace_back(std::stoi(digits), entry.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  std::vector<std::string> paths;
  for (auto& n : nodes) paths.push_back(n.second);
  return list_devices(paths, kernel_device_factory());
}

void print_devices(std::ostream& out, const std::vector<DeviceInfo>& devices) {
  if (devices.empty()) {
    out << "No V4L2 video devices (/dev/video*) found. Is the camera plugged in and is the user in the "
           "'video' group?\n";
    return;
  }
  for (const auto& d : devices) {
    out << d.path;
    if (!d.error.empty()) {
      out << ": " << d.error << "\n";
      continue;
    }
    out << ": " << d.card << " (driver " << d.driver << ", bus " << d.bus << ")";
    if (!d.capture) {
      out << " - not a video capture node\n";
      continue;
    }
    if (!d.streaming) out << " - no mmap streaming";
    out << "\n";
    for (const auto& f : d.formats) {
      const auto known = from_fourcc(f.fourcc);
      out << "  " << fourcc_text(f.fourcc) << (known ? std::string(" ") + name_of(*known) : std::string()) << " '" << f.description << "'"
          << (f.supported ? "" : " (not supported by tissuetrack)") << "\n";
      for (const auto& s : f.sizes) {
        out << "    " << s.width_px << "x" << s.height_px;
        if (s.stepwise) out << " .. " << s.max_width_px << "x" << s.max_height_px;
        out << " @";
        if (s.fps_range && s.fps.size() == 2) {
          out << " " << std::setprecision(4) << s.fps[0] << "-" << s.fps[1];
        } else {
          for (double r : s.fps) out << " " << std::setprecision(4) << r;
        }
        out << " fps\n";
      }
    }
  }
}

}  // namespace tt::v4l2
