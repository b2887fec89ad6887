#include "tissuetrack/sim/scene.hpp"

#include <algorithm>
#include <cmath>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/recording/camera_file.hpp"

namespace tt::sim {
namespace fs = std::filesystem;

int Scene::frame_count() const {
  double d = duration_s;
  if (d <= 0.0) {
    for (const auto& p : presses) d = std::max(d, p.end_s() + 0.3);
  }
  return std::max(1, static_cast<int>(std::floor(d * fps + 1e-9)));
}

namespace {

fs::path resolve(const fs::path& p, const fs::path& config_dir) { return p.is_absolute() ? p : config_dir / p; }

Eigen::Vector3f colour(config::Section& s, const std::string& key, const Eigen::Vector3f& def) {
  const auto v = s.numbers(key, {def[0], def[1], def[2]}, "BGR 0..1", 3);
  for (const double c : v) {
    if (c < 0.0 || c > 1.0) throw s.error(key, "expected BGR components in [0, 1]");
  }
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

}  // namespace

std::vector<Press> jittered_presses(const std::vector<Press>& presses, const PressJitter& j, std::uint64_t seed) {
  if (!j.any()) return presses;
  // Counter-based numbers (as the sensor noise) on their own stream, one index per press and quantity.
  const auto sym = [seed](std::size_t press, std::uint64_t what) {
    return 2.0 * hash_uniform(seed, 0, 16 * press + what, 4) - 1.0;  // [-1, 1)
  };
  std::vector<Press> out;
  double shift_s = 0.0;
  for (std::size_t i = 0; i < presses.size(); ++i) {
    Press p = presses[i];
    const double old_end = p.end_s();
    p.start_s += shift_s;
    p.position_m += j.position_m * Eigen::Vector2d(sym(i, 0), sym(i, 1));
    p.depth_m *= 1.0 + j.depth_fraction * sym(i, 2);
    const double speed = 1.0 + j.speed_fraction * sym(i, 3);  // > 0: fraction < 0.9
    p.down_s /= speed;
    p.up_s /= 1.0 + j.speed_fraction * sym(i, 4);
    p.tilt_deg = std::clamp(p.tilt_deg + j.tilt_deg * sym(i, 5), 0.0, 45.0);
    shift_s = p.end_s() - old_end;
    out.push_back(p);
  }
  return out;
}

namespace {

// A unit vector uniform on the sphere from two numbers of `stream`'s index pair.
Eigen::Vector3d seeded_direction(std::uint64_t seed, std::uint64_t index) {
  const double z = 2.0 * hash_uniform(seed, 0, index, 5) - 1.0;
  const double phi = 2.0 * M_PI * hash_uniform(seed, 0, index + 1, 5);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

}  // namespace

Eigen::Isometry3d kinematic_offset(const KinematicsModel& k, std::uint64_t seed) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = k.offset_translation_m * seeded_direction(seed, 0);
  T.linear() = Eigen::AngleAxisd(k.offset_rotation_deg * M_PI / 180.0, seeded_direction(seed, 2)).toRotationMatrix();
  return T;
}

Eigen::Isometry3d kinematic_jitter(const KinematicsModel& k, std::uint64_t seed, std::uint64_t frame) {
  const auto n = [&](std::uint64_t i) { return hash_normal(seed, frame + 1, i, 5); };
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = k.jitter_translation_m * Eigen::Vector3d(n(0), n(1), n(2));
  const Eigen::Vector3d w = (k.jitter_rotation_deg * M_PI / 180.0) * Eigen::Vector3d(n(3), n(4), n(5));
  if (w.norm() > 0.0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  return T;
}

Scene load_scene(const std::string& name_or_file, const fs::path& config_dir) {
  Scene sc;
  const bool is_file = name_or_file.find('/') != std::string::npos || fs::path(name_or_file).extension() == ".yaml";
  sc.file = is_file ? fs::path(name_or_file) : config_dir / "scenes" / (name_or_file + ".yaml");
  if (!fs::exists(sc.file)) {
    throw config::ConfigError(sc.file.string() + ": no such scene (shipped scenes: sponge, kidney, brain in " +
                              (config_dir / "scenes").string() + ")");
  }
  config::Section root = config::load_file(sc.file);
  sc.name = root.text("name", sc.file.stem().string());

  config::Section ph = root.section("phantom", true);
  if (!ph.has("surface")) throw ph.error("surface", "is required but missing");
  sc.surface_file = resolve(ph.required_text("surface"), config_dir);
  if (!fs::exists(sc.surface_file)) throw ph.error("surface", "file " + sc.surface_file.string() + " does not exist");
  sc.material = ph.required_text("material");
  const std::string truth_law = ph.choice("truth_law", fem::to_string(sc.truth_law),
                                          {fem::to_string(fem::Law::kNeoHookean), fem::to_string(fem::Law::kSvk)});
  (void)fem::parse_law(truth_law, sc.truth_law);
  sc.truth_refinement = ph.in_range("truth_refinement", 4.0, 4.0, 64.0, "x tracker elements");
  sc.settle_residual = ph.in_range("settle_residual", sc.settle_residual, 1e-6, 0.1, "");
  sc.settle_speed_m_per_s = ph.in_range("settle_speed", sc.settle_speed_m_per_s, 1e-7, 0.1, "m/s");
  sc.fem_steps_per_check = static_cast<int>(ph.integer_in_range("fem_steps_per_check", sc.fem_steps_per_check, 1, 1000, "steps"));
  sc.fem_max_steps_per_frame =
      static_cast<int>(ph.integer_in_range("fem_max_steps_per_frame", sc.fem_max_steps_per_frame, 1, 1000000, "steps"));
  ph.finish();

  sc.board_file = resolve(root.text("board", "board.yaml"), config_dir);
  sc.board = pose::load_board(sc.board_file);

  config::Section tool = root.section("tool", true);
  sc.tool.diameter_m = tool.in_range("diameter", 0.015, 0.001, 0.1, "m");
  sc.tool.head_length_m = tool.in_range("head_length", 0.03, 0.001, 0.5, "m");
  sc.tool.shaft_diameter_m = tool.in_range("shaft_diameter", 0.006, 0.0005, 0.1, "m");
  sc.tool.shaft_length_m = tool.in_range("shaft_length", 0.15, 0.0, 1.0, "m");
  sc.tool.edge_radius_m = tool.in_range("edge_radius", sc.tool.edge_radius_m, 0.0, sc.tool.diameter_m / 2, "m");
  sc.approach_m = tool.in_range("approach", 0.01, 0.0, 0.2, "m");
  sc.tool_bgr = colour(tool, "colour", sc.tool_bgr);
  tool.finish();

  if (root.has("kinematics")) {
    config::Section kin = root.section("kinematics");
    auto& k = sc.kinematics;
    k.enabled = kin.boolean("enabled", true);
    k.offset_translation_m = kin.in_range("offset_translation", k.offset_translation_m, 0.0, 0.05, "m");
    k.offset_rotation_deg = kin.in_range("offset_rotation", k.offset_rotation_deg, 0.0, 10.0, "deg");
    k.jitter_translation_m = kin.in_range("jitter_translation", k.jitter_translation_m, 0.0, 0.01, "m");
    k.jitter_rotation_deg = kin.in_range("jitter_rotation", k.jitter_rotation_deg, 0.0, 5.0, "deg");
    kin.finish();
  }

  for (config::Section& p : root.sections("presses", true)) {
    Press pr;
    pr.start_s = p.in_range("start", 0.0, 0.0, 3600.0, "s");
    pr.down_s = p.in_range("down", 0.8, 0.01, 60.0, "s");
    pr.hold_s = p.in_range("hold", 0.4, 0.0, 60.0, "s");
    pr.up_s = p.in_range("up", 0.8, 0.01, 60.0, "s");
    pr.depth_m = p.in_range("depth", 0.006, 0.0, 0.1, "m");
    const auto at = p.numbers("position", {0.0, 0.0}, "m (model frame x, y)", 2);
    pr.position_m = {at[0], at[1]};
    pr.tilt_deg = p.in_range("tilt", 0.0, 0.0, 45.0, "deg");
    pr.tilt_azimuth_deg = p.in_range("tilt_azimuth", 0.0, -360.0, 360.0, "deg");
    p.finish();
    if (!sc.presses.empty() && pr.start_s < sc.presses.back().end_s()) {
      throw root.error("presses", "press starting at " + std::to_string(pr.start_s) +
                                      " s begins before the previous one ends (" +
                                      std::to_string(sc.presses.back().end_s()) + " s)");
    }
    sc.presses.push_back(pr);
  }
  if (sc.presses.empty()) throw root.error("presses", "expected at least one press");
  config::Section jit = root.section("press_jitter");
  sc.jitter.position_m = jit.in_range("position", 0.0, 0.0, 0.05, "m");
  sc.jitter.depth_fraction = jit.in_range("depth", 0.0, 0.0, 0.9, "fraction");
  sc.jitter.speed_fraction = jit.in_range("speed", 0.0, 0.0, 0.9, "fraction");
  sc.jitter.tilt_deg = jit.in_range("tilt", 0.0, 0.0, 20.0, "deg");
  jit.finish();

  config::Section cam = root.section("camera", true);
  const fs::path intr = resolve(cam.text("intrinsics", "camera.yaml"), config_dir);
  try {
    sc.intrinsics = recording::read_camera_file(intr).intrinsics;
  } catch (const recording::RecordingError& e) {
    throw config::ConfigError(e.what());
  }
  for (const double d : sc.intrinsics.distortion) {
    if (d != 0.0) throw cam.error("intrinsics", intr.string() + " has lens distortion; the simulated camera renders an ideal pinhole");
  }
  sc.fps = cam.in_range("fps", 30.0, 1.0, 240.0, "Hz");
  sc.camera.distance_m = cam.in_range("distance", 0.55, 0.2, 3.0, "m");
  sc.camera.elevation_deg = cam.in_range("elevation", 60.0, 10.0, 90.0, "deg");
  sc.camera.azimuth_deg = cam.in_range("azimuth", -90.0, -360.0, 360.0, "deg");
  sc.camera.orbit_deg_per_s = cam.in_range("orbit", 0.0, -30.0, 30.0, "deg/s");
  // Default target: the model's origin on the board.
  const Eigen::Vector3d t = sc.board.T_board_model.translation();
  const auto tgt = cam.numbers("target", {t.x(), t.y(), t.z()}, "m (board frame)", 3);
  sc.camera.target_board_m = {tgt[0], tgt[1], tgt[2]};
  cam.finish();
  sc.duration_s = root.in_range("duration", 0.0, 0.0, 3600.0, "s");

  config::Section n = root.section("noise");
  auto& m = sc.noise;
  m.base_m = n.in_range("axial_base", m.base_m, 0.0, 0.05, "m");
  m.per_m2 = n.in_range("axial_per_m2", m.per_m2, 0.0, 0.1, "1/m");
  m.angle_m = n.in_range("axial_angle", m.angle_m, 0.0, 0.01, "m");
  m.grazing_max_deg = n.in_range("grazing_max", m.grazing_max_deg, 10.0, 90.0, "deg");
  m.edge_jump_m = n.in_range("edge_jump", m.edge_jump_m, 0.0005, 1.0, "m");
  m.edge_px = static_cast<int>(n.integer_in_range("edge_px", m.edge_px, 0, 10, "px"));
  m.dropout_probability = n.in_range("dropout", m.dropout_probability, 0.0, 0.5, "");
  m.min_range_m = n.in_range("min_range", m.min_range_m, 0.0, 10.0, "m");
  m.max_range_m = n.in_range("max_range", m.max_range_m, 0.1, 20.0, "m");
  m.colour_sigma = n.in_range("colour_sigma", m.colour_sigma, 0.0, 50.0, "8-bit levels");
  n.finish();

  config::Section look = root.section("appearance");
  sc.tissue_bgr = colour(look, "tissue", sc.tissue_bgr);
  sc.table_bgr = colour(look, "table", sc.table_bgr);
  look.finish();
  root.finish();
  return sc;
}

}  // namespace tt::sim
