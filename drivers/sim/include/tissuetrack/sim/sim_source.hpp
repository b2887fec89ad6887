#pragma once
// The simulated RGB-D camera with ground truth, as a FrameSource ("sim:SCENE").
//
// open() loads the scene, prepares two FEM models of the phantom from the same surface -- a
// tracker-sized one (only to count its elements) and the truth mesh with at least
// scene.truth_refinement times as many elements and a refined surface -- and configures the TLED
// stepper on the truth mesh. Each read() moves the indenter to the frame's pose with the tissue in
// contact following it (ToolContact: unilateral, from the current positions; support fixed) and
// settles the stepper, renders the deformed surface, the tool and
// the board with a z-buffer, applies the depth-noise model, and keeps the frame's truth (surface,
// tool pose, reaction force, camera pose) for last_truth().
//
// read() does the whole simulation of one frame on the calling thread (tens of ms): it allocates
// nothing after open() and is deterministic for a seed, but it is not meant for a real-time thread.
// Use recordings of it for timing tests.
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/sim/scene.hpp"
#include "tissuetrack/sim/simulated_camera.hpp"

namespace tt::sim {

struct SimOptions {
  std::string scene;                      // name (config/scenes/<name>.yaml) or a .yaml path
  std::filesystem::path config_dir;       // empty: tt::config::default_config_dir()
  std::uint64_t seed = 1;
  bool live = false;                      // deliver frames at their simulated time on `clock`
  const rt::Clock* clock = nullptr;        // nullptr: CLOCK_MONOTONIC (live only)
  int fem_threads = 1;
  double start_stamp_s = 1000.0;          // timestamp of frame 0
  // false: read() simulates and keeps the truth but renders nothing (the frame's images are left as
  // they are), for sources that render views of their own (the simulated stereo camera).
  bool render = true;
};

// `T` as a recording's pose line (one quaternion sign, w >= 0, so files compare byte for byte).
recording::PoseStamped to_pose(double stamp_s, const Eigen::Isometry3d& T);
// The transform of a pose line (quaternion normalised).
Eigen::Isometry3d from_pose(const recording::PoseStamped& p);

// The pose of a camera on `path` at time t (camera -> board).
Eigen::Isometry3d camera_on_path(const CameraPath& path, double t_s);

// The indenter as drawn: the head and the shaft as closed cylinders, tool frame.
struct ToolMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;
  std::vector<std::array<std::int32_t, 3>> triangles;
};
ToolMesh tool_mesh(const ToolSpec& tool);

// With the scene's `kinematics` section, every frame also carries the robot's kinematic tool pose
// (frame.tool_pose: the true pose with the scene's seeded calibration offset and jitter,
// KinematicsModel in scene.hpp); tool_geometry() then gives the instrument for tool.yaml.
class SimSource final : public SimulatedCamera<frame::FrameSource> {
 public:
  explicit SimSource(SimOptions options);

  void open() override;
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override;
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& frame) noexcept override;

  // The truth surface (valid after open()): triangles as in truth_info(), rest positions in the
  // model frame (the material coordinates of the surface nodes), and the board <- model placement.
  [[nodiscard]] std::span<const std::array<std::int32_t, 3>> surface_triangles() const;
  [[nodiscard]] std::span<const Eigen::Vector3d> surface_rest_model_m() const;
  [[nodiscard]] const Eigen::Isometry3d& board_from_model() const;
  // FEM steps taken so far, and frames whose truth hit the step budget before settling.
  [[nodiscard]] std::uint64_t fem_steps() const;
  [[nodiscard]] std::uint64_t unsettled_frames() const;
  // The last frame read: the tool's depth below the rest surface (m; < 0 above it), the smallest
  // det F of the truth over the frame's FEM steps (1 when not stepped), the nodes held by the tool,
  // and whether the truth settled.
  struct FrameStats {
    double tool_depth_m = 0.0;
    double min_det_f = 1.0;
    std::size_t contact_nodes = 0;
    bool settled = true;
  };
  [[nodiscard]] const FrameStats& last_frame_stats() const;
  // The clean (noise-free) z-depth of the last frame, for noise statistics.
  [[nodiscard]] std::span<const float> clean_depth_m() const;
};

}  // namespace tt::sim
