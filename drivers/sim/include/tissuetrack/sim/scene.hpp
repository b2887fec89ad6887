#pragma once
// A simulated scene (config/scenes/<name>.yaml): phantom, board, indenter, presses, camera, noise.
// Not real-time safe.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/pose/board.hpp"
#include "tissuetrack/sim/depth_noise.hpp"

namespace tt::sim {

// A flat cylindrical indenter on a thinner shaft; tool frame: origin at the tip centre, +z along
// the shaft away from the tissue.
struct ToolSpec {
  double diameter_m = 0.015;
  double head_length_m = 0.03;
  double shaft_diameter_m = 0.006;
  double shaft_length_m = 0.15;
  double edge_radius_m = 0.0015;  // rounded rim of the flat tip (a sharp rim would invert the FEM there)
  [[nodiscard]] double length_m() const { return head_length_m + shaft_length_m; }
};

// One press: the tool comes down at `position_m` (model frame x, y), tilted by `tilt_deg` towards
// `tilt_azimuth_deg`, to `depth_m` below the rest surface, holds, and goes back up.
struct Press {
  double start_s = 0.0;
  double down_s = 0.8;
  double hold_s = 0.4;
  double up_s = 0.8;
  double depth_m = 0.006;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double tilt_deg = 0.0;
  double tilt_azimuth_deg = 0.0;
  [[nodiscard]] double end_s() const { return start_s + down_s + hold_s + up_s; }
};

// Seeded variation of the press trajectory, so recordings with different seeds differ (held-out
// evaluation data): each press's position moves by up to +-position_m in x and y, its depth and its
// down/up durations scale by a factor in [1 - fraction, 1 + fraction], its tilt by up to +-tilt_deg.
// Later presses shift so the gaps between presses stay as written.
struct PressJitter {
  double position_m = 0.0;
  double depth_fraction = 0.0;
  double speed_fraction = 0.0;
  double tilt_deg = 0.0;
  [[nodiscard]] bool any() const { return position_m > 0 || depth_fraction > 0 || speed_fraction > 0 || tilt_deg > 0; }
};

// Presses of `scene` varied by its jitter for `seed` (the presses unchanged when jitter is off).
// Deterministic: the same scene and seed give the same presses on any machine.
std::vector<Press> jittered_presses(const std::vector<Press>& presses, const PressJitter& jitter, std::uint64_t seed);

// The robot's kinematic estimate of the tool pose, written to tool.txt (docs/recording-format.md):
// the true pose composed, in the tool frame, with a calibration offset fixed for the recording (a
// translation of exactly offset_translation_m in a seeded direction and a rotation of exactly
// offset_rotation_deg about a seeded axis: the hand-eye calibration's residual) and per-frame jitter
// (each translation component and each small rotation angle normal with these standard deviations:
// joint encoder noise). Off (no tool.txt) unless the scene has a `kinematics` section.
struct KinematicsModel {
  bool enabled = false;
  double offset_translation_m = 0.0005;
  double offset_rotation_deg = 0.2;
  double jitter_translation_m = 0.0001;
  double jitter_rotation_deg = 0.05;
};

// The calibration offset of a recording (tool frame) and the jitter of frame `frame` for `seed`;
// deterministic on any machine (counter-based numbers, stream 5).
Eigen::Isometry3d kinematic_offset(const KinematicsModel& k, std::uint64_t seed);
Eigen::Isometry3d kinematic_jitter(const KinematicsModel& k, std::uint64_t seed, std::uint64_t frame);

// Camera on a sphere around `target_board_m`: elevation above the board plane, azimuth about its
// normal; it turns about the normal at `orbit_deg_per_s` (0: static).
struct CameraPath {
  double distance_m = 0.55;
  double elevation_deg = 60.0;
  double azimuth_deg = -90.0;
  double orbit_deg_per_s = 0.0;
  Eigen::Vector3d target_board_m = Eigen::Vector3d::Zero();
};

struct Scene {
  std::string name;
  std::filesystem::path file;
  std::filesystem::path surface_file;  // phantom surface (config/phantoms/*.off)
  std::string material;                // config/materials.yaml name
  // Law of the truth FEM (phantom.truth_law); the material's own law (materials.yaml) stays the
  // tracker's. Neo-Hookean by default: it tolerates the compression of deep presses.
  fem::Law truth_law = fem::Law::kNeoHookean;
  double truth_refinement = 4.0;       // truth mesh has at least this many times the tracker's elements
  // Quasi-static truth: per frame, step until the residual and the mean speed are below these.
  double settle_residual = 0.05;
  double settle_speed_m_per_s = 2e-4;
  int fem_steps_per_check = 25;
  int fem_max_steps_per_frame = 400;   // frames that reach it are counted as unsettled
  std::filesystem::path board_file;
  pose::BoardSpec board;
  ToolSpec tool;
  KinematicsModel kinematics;
  std::vector<Press> presses;
  double approach_m = 0.01;            // tool tip height above the surface between presses
  PressJitter jitter;                  // seeded variation of the presses (off when all zero)
  frame::CameraIntrinsics intrinsics;
  double fps = 30.0;
  double duration_s = 0.0;             // 0: until the last press ends plus 0.3 s
  CameraPath camera;
  DepthNoiseModel noise;
  Eigen::Vector3f tissue_bgr{0.55f, 0.55f, 0.85f};
  Eigen::Vector3f tool_bgr{0.75f, 0.75f, 0.78f};
  Eigen::Vector3f table_bgr{0.35f, 0.45f, 0.40f};

  [[nodiscard]] int frame_count() const;
};

// `name_or_file`: a scene name (config_dir/scenes/<name>.yaml) or a path to a .yaml file. Relative
// paths inside the scene are relative to config_dir. Throws tt::config::ConfigError naming
// file:line and key.
Scene load_scene(const std::string& name_or_file, const std::filesystem::path& config_dir);

}  // namespace tt::sim
