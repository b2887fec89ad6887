#include "tissuetrack/v4l2/camera_config.hpp"

#include <cmath>

namespace tt::v4l2 {
namespace {

std::int64_t seconds_ns(config::Section& s, const std::string& key, double default_s, double min_s,
                        double max_s) {
  return static_cast<std::int64_t>(std::llround(s.in_range(key, default_s, min_s, max_s, "s") * 1e9));
}

NodeConfig read_node(config::Section& s, PixelFormat default_format) {
  NodeConfig n;
  n.device = s.text("device", "");
  const std::string fmt = s.choice("fourcc", name_of(default_format), format_names());
  n.format = *from_name(fmt);
  n.width_px = static_cast<int>(s.integer_in_range("width", 640, 16, 8192, "px"));
  n.height_px = static_cast<int>(s.integer_in_range("height", 480, 16, 8192, "px"));
  n.fps = s.in_range("fps", 30.0, 1.0, 1000.0, "1/s");
  if (n.format == PixelFormat::kYuyv && n.width_px % 2 != 0) {
    throw s.error("width", "YUYV needs an even width, got " + std::to_string(n.width_px));
  }
  s.finish();
  return n;
}

void read_intrinsics(config::Section& s, int default_w, int default_h, frame::CameraIntrinsics& k,
                     bool required) {
  k.width_px = static_cast<int>(s.integer_in_range("width", default_w, 16, 8192, "px"));
  k.height_px = static_cast<int>(s.integer_in_range("height", default_h, 16, 8192, "px"));
  if (required) {
    k.fx_px = s.required_number("fx", "px");
    k.fy_px = s.required_number("fy", "px");
    k.cx_px = s.required_number("cx", "px");
    k.cy_px = s.required_number("cy", "px");
  } else {
    k.fx_px = s.number("fx", k.fx_px, "px");
    k.fy_px = s.number("fy", k.fy_px, "px");
    k.cx_px = s.number("cx", k.cx_px, "px");
    k.cy_px = s.number("cy", k.cy_px, "px");
  }
  if (!(k.fx_px > 0.0)) throw s.error("fx", "expected a positive focal length in px");
  if (!(k.fy_px > 0.0)) throw s.error("fy", "expected a positive focal length in px");
  const auto d = s.numbers("distortion", {0, 0, 0, 0, 0}, "", 5);
  for (std::size_t i = 0; i < 5; ++i) k.distortion[i] = d[i];
}

// Node sizes must be those the calibration was made for.
void check_size(const CameraConfig& c, const std::string& role, const NodeConfig& n, const frame::CameraIntrinsics& k) {
  if (!n.used() || (k.width_px == n.width_px && k.height_px == n.height_px)) return;
  throw config::ConfigError(c.calibration_file + ": " + role + " intrinsics are " + std::to_string(k.width_px) + "x" +
                            std::to_string(k.height_px) + " but " + c.source_file + " key 'camera." + role +
                            "' asks for " + std::to_string(n.width_px) + "x" + std::to_string(n.height_px));
}

}  // namespace

frame::CameraIntrinsics nominal_intrinsics(int width_px, int height_px) {
  frame::CameraIntrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = width_px;
  k.fy_px = width_px;
  k.cx_px = (width_px - 1) * 0.5;
  k.cy_px = (height_px - 1) * 0.5;
  return k;
}

Calibration load_calibration(const std::filesystem::path& file) {
  config::Section root = config::load_file(file);
  Calibration c;
  c.present = true;
  read_intrinsics(root, 640, 480, c.colour, true);
  c.colour.depth_scale_units_per_m = root.positive("depth_scale", 5000.0, "units/m");
  if (root.has("depth_camera")) {
    config::Section d = root.section("depth_camera");
    c.has_depth_camera = true;
    read_intrinsics(d, c.colour.width_px, c.colour.height_px, c.depth, true);
    d.finish();
  } else {
    c.depth = c.colour;
  }
  c.depth.depth_scale_units_per_m = c.colour.depth_scale_units_per_m;
  if (root.has("depth_to_colour")) {
    config::Section x = root.section("depth_to_colour");
    const auto r = x.numbers("rotation", {1, 0, 0, 0, 1, 0, 0, 0, 1}, "", 9);
    const auto t = x.numbers("translation", {0, 0, 0}, "m", 3);
    for (std::size_t i = 0; i < 9; ++i) c.depth_to_colour.rotation[i] = r[i];
    for (std::size_t i = 0; i < 3; ++i) c.depth_to_colour.translation_m[i] = t[i];
    // Rotation must be orthonormal; a typo here silently warps every depth pixel otherwise.
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        double dot = 0.0;
        for (int k = 0; k < 3; ++k) dot += r[static_cast<std::size_t>(3 * i + k)] * r[static_cast<std::size_t>(3 * j + k)];
        worst = std::max(worst, std::abs(dot - (i == j ? 1.0 : 0.0)));
      }
    }
    if (worst > 1e-5) throw x.error("rotation", "expected an orthonormal 3x3 rotation (row-major)");
    const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                       r[2] * (r[3] * r[7] - r[4] * r[6]);
    if (det < 0.0) throw x.error("rotation", "expected a rotation (determinant +1), got a reflection");
    const frame::DepthToColour identity;
    c.depth_to_colour.identity = (r == std::vector<double>(identity.rotation.begin(), identity.rotation.end())) &&
                                 t[0] == 0.0 && t[1] == 0.0 && t[2] == 0.0;
    x.finish();
  }
  root.finish();
  return c;
}

CameraConfig read_camera_config(config::Section& camera, const std::filesystem::path& base_dir) {
  CameraConfig c;
  c.source_file = camera.file();
  if (camera.has("colour")) {
    config::Section s = camera.section("colour");
    c.colour = read_node(s, PixelFormat::kYuyv);
    if (!is_colour(c.colour.format)) {
      throw s.error("fourcc", "a colour node needs one of YUYV, MJPG, RGB24, BGR24, GREY");
    }
  }
  if (camera.has("depth")) {
    config::Section s = camera.section("depth");
    c.depth = read_node(s, PixelFormat::kZ16);
    if (c.depth.format != PixelFormat::kZ16) throw s.error("fourcc", "a depth node needs Z16");
  }
  c.buffer_count = static_cast<int>(camera.integer_in_range("buffer_count", 4, 2, 32, ""));
  c.strict_format = camera.boolean("strict_format", false);
  c.read_timeout_ns = seconds_ns(camera, "read_timeout", 0.05, 0.0, 10.0);
  c.poll_timeout_ns = seconds_ns(camera, "poll_timeout", 0.1, 0.001, 10.0);
  c.stall_timeout_ns = seconds_ns(camera, "stall_timeout", 1.0, 0.01, 60.0);
  c.retry_initial_ns = seconds_ns(camera, "retry_initial", 0.25, 0.001, 60.0);
  c.retry_max_ns = seconds_ns(camera, "retry_max", 4.0, 0.001, 600.0);
  if (c.retry_max_ns < c.retry_initial_ns) {
    throw camera.error("retry_max", "must not be smaller than retry_initial");
  }
  c.pairing_tolerance_ns = seconds_ns(camera, "pairing_tolerance", 0.010, 0.0, 1.0);
  const bool has_scale = camera.has("depth_units_per_m");
  c.depth_units_per_m = camera.positive("depth_units_per_m", 1000.0, "units/m");
  c.registration = camera.choice("registration", "auto", {"auto", "none"}) == "none" ? Registration::kNone
                                                                                      : Registration::kAuto;
  const std::string calib = camera.text("calibration", "");
  if (!calib.empty()) {
    std::filesystem::path p(calib);
    if (p.is_relative()) p = base_dir / p;
    c.calibration_file = p.string();
    c.calibration = load_calibration(p);
  }
  if (camera.has("libcamera")) {
    config::Section s = camera.section("libcamera");
    c.libcamera.camera_id = s.text("camera_id", "");
    c.libcamera.role = s.choice("role", "viewfinder", {"viewfinder", "video_recording", "still_capture"});
    c.libcamera.pixel_format = s.text("pixel_format", "RGB888");
    c.libcamera.width_px = static_cast<int>(s.integer_in_range("width", 640, 16, 8192, "px"));
    c.libcamera.height_px = static_cast<int>(s.integer_in_range("height", 480, 16, 8192, "px"));
    c.libcamera.buffer_count = static_cast<int>(s.integer_in_range("buffer_count", 4, 2, 32, ""));
    s.finish();
  }
  camera.finish();

  // Cross-checks that need the whole section.
  if (c.calibration.present) {
    if (!has_scale) c.depth_units_per_m = c.calibration.colour.depth_scale_units_per_m;
    check_size(c, "colour", c.colour, c.calibration.colour);
    check_size(c, "depth", c.depth, c.calibration.depth);
  } else {
    const NodeConfig& ref = c.colour.used() ? c.colour : c.depth;
    c.calibration.colour = nominal_intrinsics(ref.width_px, ref.height_px);
    c.calibration.depth = c.depth.used() ? nominal_intrinsics(c.depth.width_px, c.depth.height_px)
                                         : c.calibration.colour;
    c.calibration.has_depth_camera = c.colour.used() && c.depth.used() &&
                                     (c.depth.width_px != c.colour.width_px || c.depth.height_px != c.colour.height_px);
  }
  c.calibration.colour.depth_scale_units_per_m = c.depth_units_per_m;
  c.calibration.depth.depth_scale_units_per_m = c.depth_units_per_m;
  return c;
}

CameraConfig load_camera_config(const std::filesystem::path& file) {
  config::Section root = config::load_file(file);
  config::Section camera = root.section("camera", true);
  CameraConfig c = read_camera_config(camera, file.parent_path());
  root.finish();
  return c;
}

}  // namespace tt::v4l2
