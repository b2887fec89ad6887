#pragma once
// The per-frame tracker: camera pose -> keypoint correspondences -> FEM driven by the targets until
// it settles, warm-started from the previous frame's state. The offline `track` command and the
// real-time node call the same object.
//
// configure() allocates and may throw. process_frame() is noexcept and keeps to preallocated
// buffers of its own; the pose detector (OpenCV) and the correspondence octree (PCL) allocate
// inside (docs/decisions/0452-vision-stage-allocation.md), so it runs on the vision stage.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include <Eigen/Core>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/correspondence/tool_targets.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/pose/board.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"

namespace tt::tracking {

struct TrackerConfig {
  pose::PoseConfig pose;
  correspondence::MatcherConfig matcher;
  fem::StepperConfig stepper;           // `sets` is filled by the tracker
  std::string support_set = "fixed";    // model node set held at rest (absent: nothing is held)
  int min_steps_per_frame = 50;
  int max_steps_per_frame = 4000;
  int steps_per_check = 50;
  double settle_residual = 2e-3;        // stepper residual below which the frame is settled
  double settle_max_speed_m_per_s = 1e-3;  // and kinetic energy small: sqrt(2 KE / mass)
  // A model displaced nowhere more than this is at rest and settled: its residual is then a ratio of
  // two vanishing forces and says nothing.
  double settle_rest_displacement_m = 1e-6;
  // Mass-proportional damping: kModel keeps the stepper's estimate from the model's size and
  // wave speed (or stepper.damping if set); kSlowestMode critically damps the slowest mode of the
  // model held on the support set (fem::lowest_mode), computed once at configure().
  enum class Damping : std::uint8_t { kModel, kSlowestMode };
  Damping damping = Damping::kModel;
  // The instrument whose kinematic pose frames carry (tool.yaml of a recording); diameter 0: none.
  // Used when matcher.tool_kinematics is on.
  correspondence::ToolShape tool;
};

enum class FrameOutcome : std::uint8_t {
  kTracked,    // targets applied, FEM stepped (tool targets alone suffice, whatever the match status)
  kHeld,       // no usable correspondences: FEM state kept from the previous frame, not stepped
  kFemInvalid, // the FEM became invalid (see describe_invalid()); reset on the next frame
};
const char* to_string(FrameOutcome o) noexcept;

struct FrameSummary {
  FrameOutcome outcome = FrameOutcome::kHeld;
  pose::PoseStatus pose_status = pose::PoseStatus::kNoBoard;
  correspondence::FrameStatus match_status = correspondence::FrameStatus::kPoseInvalid;
  std::uint32_t targets = 0;
  std::uint32_t deformed_targets = 0;
  std::uint32_t tool_targets = 0;     // nodes driven by the kinematic tool pose (also in targets)
  std::uint32_t replaced_targets = 0; // visual targets dropped for nodes a tool target drives
  int fem_steps = 0;
  bool settled = false;
  double residual = 0.0;
  double max_displacement_m = 0.0;
  std::int64_t pose_ns = 0, match_ns = 0, fem_ns = 0;
  std::int64_t now_ns = 0;  // as passed in
  correspondence::KeypointCounts keypoints;  // why each keypoint was or was not used
  correspondence::Timings match_timings;     // crop, octree and matching parts of match_ns
  std::uint32_t cloud_points = 0;            // depth points kept after the crop
};

struct TrackerHealth {
  std::uint64_t frames = 0;
  std::uint64_t tracked = 0;
  std::uint64_t held = 0;
  std::uint64_t fem_invalid = 0;
  std::uint64_t unsettled = 0;  // tracked frames that hit max_steps_per_frame
};

// Reads the `tracking` section of config/vision.yaml (FEM stepping per frame); finish() is called.
// The stepper's thread count comes from `fem_threads`.
void parse_tracking_section(config::Section section, TrackerConfig& config);
// The whole tracker configuration from a vision.yaml (sections pose, correspondence, tracking).
// Throws config::ConfigError naming file:line and key.
TrackerConfig load_tracker_config(const std::filesystem::path& vision_yaml);

class Tracker {
 public:
  Tracker();
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // `ground_truth` is needed only when config.pose.source is groundtruth. Throws std::exception
  // subclasses (fem::ModelError, std::invalid_argument) with a readable message.
  void configure(const fem::Model& model, const pose::BoardSpec& board, const frame::CameraIntrinsics& intrinsics,
                 const TrackerConfig& config, pose::Trajectory ground_truth = {});

  FrameSummary process_frame(const frame::RgbdFrame& frame, std::int64_t now_ns) noexcept;

  // The deformed mesh after the last frame (model frame); empty while the FEM state is invalid.
  [[nodiscard]] std::span<const Eigen::Vector3f> positions_m() const noexcept;
  // The visual targets of the last frame (the matcher's, before tool targets replaced any).
  [[nodiscard]] const correspondence::TargetList& last_targets() const noexcept;
  // The tool targets of the last frame (empty without kinematics).
  [[nodiscard]] const correspondence::TargetList& last_tool_targets() const noexcept;
  [[nodiscard]] const pose::PoseResult& last_pose() const noexcept;
  [[nodiscard]] const TrackerHealth& health() const noexcept { return health_; }
  [[nodiscard]] const pose::PoseHealth& pose_health() const noexcept;
  [[nodiscard]] const correspondence::Health& match_health() const noexcept;
  [[nodiscard]] std::string describe_invalid() const;
  // The FEM state behind positions_m(), for quantities derived from it (force features, stresses),
  // and the index of the constraint set that holds the keypoint targets (its reaction is the
  // force the measured surface exerts on the model).
  [[nodiscard]] const fem::Stepper& stepper() const noexcept;
  [[nodiscard]] int keypoint_set() const noexcept;
  // The nodes the FEM was driven at in the last frame: tool targets first, then the visual targets
  // not replaced by them.
  [[nodiscard]] std::span<const std::int32_t> target_nodes() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  TrackerHealth health_;
};

}  // namespace tt::tracking
