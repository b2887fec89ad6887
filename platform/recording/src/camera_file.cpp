#include "tissuetrack/recording/camera_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "camera_sections.hpp"
#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::recording {
namespace {

CameraFile parse(config::Section root) {
  CameraFile out;
  auto& k = out.intrinsics;
  k = detail::parse_intrinsics(root);
  k.depth_scale_units_per_m = root.in_range("depth_scale", 5000.0, 1.0, 1.0e6, "units per metre");

  if (root.has("depth_to_colour")) {
    config::Section e = root.section("depth_to_colour");
    if (!e.has("rotation")) throw e.error("rotation", "is required but missing");
    if (!e.has("translation")) throw e.error("translation", "is required but missing");
    const auto r = e.numbers("rotation", {}, "row-major 3x3", 9);
    const auto t = e.numbers("translation", {}, "m", 3);
    detail::require_rotation(e, "rotation", r);
    for (std::size_t i = 0; i < 9; ++i) out.depth_to_colour.rotation[i] = r[i];
    for (std::size_t i = 0; i < 3; ++i) out.depth_to_colour.translation_m[i] = t[i];
    out.depth_to_colour.identity = false;
    e.finish();
  }
  root.finish();
  return out;
}

}  // namespace

CameraFile parse_camera_file(const std::string& text, const std::string& name) {
  try {
    return parse(config::load_text(text, name));
  } catch (const config::ConfigError& e) {
    throw RecordingError(e.what());
  }
}

CameraFile read_camera_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw RecordingError(file.string() + ": cannot open camera file (missing or unreadable); a recording needs "
                         "its camera.yaml, or pass one explicitly (e.g. config/cameras/tum_freiburg1.yaml)");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_camera_file(ss.str(), file.string());
}

std::string format_camera_file(const CameraFile& camera) {
  const auto& k = camera.intrinsics;
  std::ostringstream os;
  char buf[256];
  os << "# Camera model of this recording (docs/recording-format.md).\n";
  os << "width: " << k.width_px << "        # px\n";
  os << "height: " << k.height_px << "       # px\n";
  std::snprintf(buf, sizeof buf, "fx: %.17g\nfy: %.17g\ncx: %.17g\ncy: %.17g\n", k.fx_px, k.fy_px, k.cx_px, k.cy_px);
  os << buf;
  std::snprintf(buf, sizeof buf, "distortion: [%.17g, %.17g, %.17g, %.17g, %.17g]   # k1, k2, p1, p2, k3\n",
                k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3], k.distortion[4]);
  os << buf;
  std::snprintf(buf, sizeof buf, "depth_scale: %.17g   # depth PNG units per metre\n", k.depth_scale_units_per_m);
  os << buf;
  if (!camera.depth_to_colour.identity) {
    const auto& r = camera.depth_to_colour.rotation;
    const auto& t = camera.depth_to_colour.translation_m;
    os << "depth_to_colour:\n";
    std::snprintf(buf, sizeof buf, "  rotation: [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g]\n",
                  r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]);
    os << buf;
    std::snprintf(buf, sizeof buf, "  translation: [%.17g, %.17g, %.17g]   # m\n", t[0], t[1], t[2]);
    os << buf;
  }
  return os.str();
}

}  // namespace tt::recording
