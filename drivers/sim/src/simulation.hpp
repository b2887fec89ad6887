#pragma once
// The simulation behind both simulated cameras (SimSource, StereoSimSource): the scene, the FEM
// truth stepped frame by frame under the tool, the RGB-D view of it and the frames' pacing. It is
// what SimSource's header describes; the stereo camera runs one with `render` off and draws its own
// views of the same truth.
#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/sim/rasteriser.hpp"
#include "tissuetrack/sim/scene.hpp"
#include "tissuetrack/sim/sim_source.hpp"
#include "tissuetrack/sim/tool_contact.hpp"
#include "tissuetrack/sim/tool_motion.hpp"

namespace tt::sim {

struct Simulation {
  explicit Simulation(SimOptions options) : opt(std::move(options)) {}

  // As SimSource's open(), start(), read() and health(). read() renders into the frame only with
  // opt.render; it still needs `f` allocated for the scene's camera.
  void open();
  void start();
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& f) noexcept;
  [[nodiscard]] frame::SourceHealth health() const noexcept;
  // Fails the stream with `what` as its last error (the failure path: it takes the lock).
  void fail(const char* what) noexcept;
  [[nodiscard]] std::optional<recording::ToolGeometry> tool_geometry() const;

  SimOptions opt;
  Scene scene;
  std::filesystem::path config_dir;
  fem::Model model;
  fem::Stepper stepper;
  int tool_set = -1;
  int support_set = -1;
  int steps_per_check = 25;
  int max_steps_per_frame = 4000;
  double mass_scaling = 1.0;
  double total_mass_kg = 0.0;
  bool settled = true;          // the state is in equilibrium with the tool's last pose
  ToolContact contact;
  std::uint64_t fem_steps = 0;
  std::uint64_t unsettled = 0;
  SimSource::FrameStats frame_stats;
  std::size_t tracker_elements = 0;
  std::size_t surface_caps_removed = 0;
  Eigen::Isometry3d T_board_model = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_tool_offset = Eigen::Isometry3d::Identity();  // kinematic calibration error
  ToolMotion motion;

  // Surface of the truth mesh, compactly indexed.
  std::vector<std::int32_t> surface_nodes;
  std::vector<Eigen::Vector3d> surface_rest_m;
  std::vector<std::array<std::int32_t, 3>> surface_triangles;

  // Rendering.
  Rasteriser raster;
  std::vector<Eigen::Vector3f> tissue_cam;
  std::vector<Eigen::Vector3f> tissue_normals_cam;
  std::vector<Eigen::Vector3f> tool_vertices;
  std::vector<Eigen::Vector3f> tool_normals;
  std::vector<std::array<std::int32_t, 3>> tool_triangles;
  std::vector<Eigen::Vector3f> tool_cam;
  std::vector<Eigen::Vector3f> tool_normals_cam;
  std::vector<std::uint8_t> scratch;
  std::vector<float> clean_depth;

  recording::TruthInfo info;
  recording::TruthFrame truth;
  int frame_index = 0;
  int frames = 0;
  bool started = false;
  bool failed = false;
  rt::MonotonicClock monotonic;
  const rt::Clock* clock = nullptr;
  std::int64_t start_ns = 0;
  std::atomic<std::uint64_t> delivered{0};
  std::atomic<std::uint64_t> late{0};
  mutable std::mutex error_mutex;  // guards last_error; taken only on the failure path
  std::string last_error;

  // Moves the tool from `from` to `to` over the first move_steps steps, updating the contact from the
  // current positions every steps_per_check steps, then steps on until the mesh settles or the
  // frame's step budget is spent. Nothing is stepped when the state has settled and the tool either
  // stands still or touches nothing. Returns false when the FEM became invalid.
  bool settle(const ToolState& from, const ToolState& to) noexcept;

  [[nodiscard]] Eigen::Isometry3d camera_in_board(double t) const { return camera_on_path(scene.camera, t); }

  // 3. Render: table and board, tissue, tool (which occludes the tissue where it is in front);
  // 4. the sensor: depth noise and missing depth, colour noise.
  void render(std::uint64_t seed, const Eigen::Isometry3d& T_camera_board, const Eigen::Isometry3d& T_board_tool,
              frame::RgbdFrame& f) noexcept;
};

}  // namespace tt::sim
