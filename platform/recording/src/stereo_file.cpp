#include "tissuetrack/recording/stereo_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "camera_sections.hpp"
#include "tissuetrack/config/yaml_reader.hpp"

namespace tt::recording {
namespace {

frame::StereoCalibration parse(config::Section root) {
  frame::StereoCalibration c;
  for (const char* key : {"left", "right", "rotation", "translation"}) {
    if (!root.has(key)) throw root.error(key, "is required but missing");
  }
  config::Section left = root.section("left");
  c.left = detail::parse_intrinsics(left);
  left.finish();
  config::Section right = root.section("right");
  c.right = detail::parse_intrinsics(right);
  if (c.right.width_px != c.left.width_px || c.right.height_px != c.left.height_px) {
    throw right.error("width", "the right camera is " + std::to_string(c.right.width_px) + "x" +
                                   std::to_string(c.right.height_px) + ", expected the left camera's size " +
                                   std::to_string(c.left.width_px) + "x" + std::to_string(c.left.height_px));
  }
  right.finish();
  const auto r = root.numbers("rotation", {}, "row-major 3x3", 9);
  detail::require_rotation(root, "rotation", r);
  const auto t = root.numbers("translation", {}, "m", 3);
  const double baseline_m = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  if (!(baseline_m > 1e-6)) throw root.error("translation", "the baseline |T| must be more than 1 um (the cameras must not coincide)");
  for (std::size_t i = 0; i < 9; ++i) c.rotation[i] = r[i];
  for (std::size_t i = 0; i < 3; ++i) c.translation_m[i] = t[i];
  root.finish();
  return c;
}

void format_camera(std::ostringstream& os, const char* name, const frame::CameraIntrinsics& k) {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%s:\n  width: %d\n  height: %d\n  fx: %.17g\n  fy: %.17g\n  cx: %.17g\n  cy: %.17g\n"
                "  distortion: [%.17g, %.17g, %.17g, %.17g, %.17g]\n",
                name, k.width_px, k.height_px, k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.distortion[0], k.distortion[1],
                k.distortion[2], k.distortion[3], k.distortion[4]);
  os << buf;
}

}  // namespace

frame::StereoCalibration parse_stereo_file(const std::string& text, const std::string& name) {
  try {
    return parse(config::load_text(text, name));
  } catch (const config::ConfigError& e) {
    throw RecordingError(e.what());
  }
}

frame::StereoCalibration read_stereo_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RecordingError(file.string() + ": cannot open the stereo calibration (missing or unreadable)");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_stereo_file(ss.str(), file.string());
}

std::string format_stereo_file(const frame::StereoCalibration& c) {
  std::ostringstream os;
  os << "# Stereo calibration of this recording: x_right = R x_left + T (docs/recording-format.md).\n";
  format_camera(os, "left", c.left);
  format_camera(os, "right", c.right);
  char buf[320];
  const auto& r = c.rotation;
  std::snprintf(buf, sizeof buf, "rotation: [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g]\n", r[0], r[1],
                r[2], r[3], r[4], r[5], r[6], r[7], r[8]);
  os << buf;
  std::snprintf(buf, sizeof buf, "translation: [%.17g, %.17g, %.17g]   # m\n", c.translation_m[0], c.translation_m[1],
                c.translation_m[2]);
  os << buf;
  return os.str();
}

}  // namespace tt::recording
