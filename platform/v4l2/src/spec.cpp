#include "tissuetrack/v4l2/spec.hpp"

#include <algorithm>

#include "tissuetrack/v4l2/discovery.hpp"

namespace tt::v4l2 {
namespace {

const FormatInfo* find_format(const DeviceInfo& d, PixelFormat f) {
  for (const auto& fi : d.formats) {
    if (fi.fourcc == to_fourcc(f) && !fi.sizes.empty()) return &fi;
  }
  return nullptr;
}

bool offers(const FormatInfo& f, int w, int h) {
  return std::any_of(f.sizes.begin(), f.sizes.end(), [&](const FrameSizeInfo& s) {
    return s.stepwise ? (w >= s.width_px && w <= s.max_width_px && h >= s.height_px && h <= s.max_height_px)
                      : (s.width_px == w && s.height_px == h);
  });
}

double rate_for(const FormatInfo& f, int w, int h) {
  for (const auto& s : f.sizes) {
    if (s.stepwise || (s.width_px == w && s.height_px == h)) {
      if (s.fps.empty() || std::find(s.fps.begin(), s.fps.end(), 30.0) != s.fps.end() || s.fps_range) return 30.0;
      return s.fps.front();
    }
  }
  return 30.0;
}

}  // namespace

CameraConfig config_for_devices(const std::vector<std::string>& paths, const DeviceFactory& factory) {
  CameraConfig c;
  c.source_file = "v4l2:";
  for (std::size_t i = 0; i < paths.size(); ++i) c.source_file += (i ? "+" : "") + paths[i];
  if (paths.empty() || paths.size() > 2) {
    throw frame::SourceError("source '" + c.source_file + "': expected one device or colour+depth devices");
  }
  std::vector<std::pair<NodeConfig*, const FormatInfo*>> chosen;
  std::vector<DeviceInfo> infos = list_devices(paths, factory);
  for (const auto& d : infos) {
    if (!d.error.empty()) throw frame::SourceError("v4l2 " + d.path + ": " + d.error);
    if (!d.capture) throw frame::SourceError("v4l2 " + d.path + " (" + d.card + "): not a video capture node");
    const FormatInfo* f = find_format(d, PixelFormat::kZ16);
    NodeConfig* n = &c.depth;
    if (f != nullptr) {
      n->format = PixelFormat::kZ16;
    } else {
      n = &c.colour;
      for (PixelFormat p : {PixelFormat::kYuyv, PixelFormat::kMjpg, PixelFormat::kBgr24, PixelFormat::kRgb24,
                            PixelFormat::kGrey}) {
        if ((f = find_format(d, p)) != nullptr) {
          n->format = p;
          break;
        }
      }
    }
    if (f == nullptr) {
      throw frame::SourceError("v4l2 " + d.path + " (" + d.card +
                               "): offers none of Z16, YUYV, MJPG, BGR24, RGB24, GREY (see --list-devices)");
    }
    if (n->used()) {
      throw frame::SourceError("source '" + c.source_file + "': " + n->device + " and " + d.path + " are both " +
                               (n == &c.depth ? "depth" : "colour") + " nodes");
    }
    n->device = d.path;
    chosen.emplace_back(n, f);
  }
  // One size for all nodes, so depth and colour line up without a calibration.
  int w = 640;
  int h = 480;
  const bool all_vga = std::all_of(chosen.begin(), chosen.end(), [](const auto& p) { return offers(*p.second, 640, 480); });
  if (!all_vga) {
    const FrameSizeInfo& s = chosen.front().second->sizes.front();
    w = s.width_px;
    h = s.height_px;
    for (const auto& p : chosen) {
      if (!offers(*p.second, w, h)) {
        throw frame::SourceError("source '" + c.source_file + "': the nodes share no frame size; write a camera "
                                 "config with a calibration (docs/cameras.md)");
      }
    }
  }
  for (auto& [n, f] : chosen) {
    n->width_px = w;
    n->height_px = h;
    n->fps = rate_for(*f, w, h);
  }
  c.calibration.colour = nominal_intrinsics(w, h);
  c.calibration.depth = c.calibration.colour;
  return c;
}

std::unique_ptr<V4l2Source> make_source(const std::string& argument, const std::filesystem::path& calibration_file) {
  CameraConfig c;
  try {
    const std::filesystem::path p(argument);
    if (p.extension() == ".yaml" || p.extension() == ".yml") {
      c = load_camera_config(p);
    } else {
      std::vector<std::string> paths;
      std::size_t start = 0;
      for (std::size_t plus; (plus = argument.find('+', start)) != std::string::npos; start = plus + 1) {
        paths.push_back(argument.substr(start, plus - start));
      }
      paths.push_back(argument.substr(start));
      c = config_for_devices(paths, kernel_device_factory());
    }
    if (!calibration_file.empty()) {
      c.calibration = load_calibration(calibration_file);
      c.calibration_file = calibration_file.string();
      c.depth_units_per_m = c.calibration.colour.depth_scale_units_per_m;
    }
  } catch (const config::ConfigError& e) {
    throw frame::SourceError(e.what());
  }
  return std::make_unique<V4l2Source>(std::move(c));
}

}  // namespace tt::v4l2
