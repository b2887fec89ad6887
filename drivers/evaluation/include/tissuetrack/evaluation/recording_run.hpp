#pragma once
// Offline runs over a recording (TUM layout, docs/recording-format.md): the camera pose alone, or
// the whole tracker (pose -> correspondences -> FEM, the same Tracker the real-time node runs), and
// their errors against what the recording knows: groundtruth.txt (camera pose) and truth/ (the true
// deformed surface). Used by `tissuetrack pose`, `tissuetrack track` and label training.
// Not real-time safe.
#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tissuetrack/evaluation/error_stats.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/pose/pose_estimator.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/tracking/tracker.hpp"
#include "tissuetrack/json/json_file.hpp"

namespace tt::evaluation {

// Translation (m) and rotation (deg) between two poses.
double translation_error_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

// What a recording directory holds besides its frames.
struct RecordingInfo {
  std::filesystem::path dir;
  std::string name;                     // the directory's name
  std::filesystem::path board_file;     // resolved: explicit, DIR/board.yaml, or the shipped one
  pose::BoardSpec board;
  frame::CameraIntrinsics intrinsics;
  pose::Trajectory groundtruth;         // empty without groundtruth.txt
  bool has_truth = false;               // truth/ present
  std::optional<recording::ToolGeometry> tool;  // tool.yaml, when the recording has tool.txt
  // A stereo recording (stereo.yaml, right.txt): its frames are the stereo depth of the rectified
  // left camera (sources::StereoDepthSource), `intrinsics` and `groundtruth` that camera's.
  bool stereo = false;
};
// Whether `dir` holds a stereo recording (docs/recording-format.md).
bool is_stereo_recording(const std::filesystem::path& dir);
// Throws (recording::RecordingError, config::ConfigError, std::runtime_error) naming the file.
RecordingInfo inspect_recording(const std::filesystem::path& dir, const std::filesystem::path& board_file = {});

struct Counts {
  std::size_t frames = 0;
  std::size_t dropped = 0;  // frames the replay could not decode
};

// ------------------------------------------------------------------------------------------ pose

struct PoseFrame {
  std::size_t index = 0;
  double stamp_s = 0.0;
  pose::PoseResult result;
  bool has_groundtruth = false;  // a groundtruth.txt sample within tolerance
  double translation_error_m = 0.0, rotation_error_deg = 0.0;  // when valid and has_groundtruth
};

struct PoseReport {
  std::string name;
  Counts counts;
  std::size_t valid = 0;
  std::array<std::size_t, pose::kPoseStatusCount> by_status{};
  bool has_groundtruth = false;
  ErrorSamples translation_m, rotation_deg;  // valid frames with a groundtruth sample
  ErrorSamples seconds;                      // estimate() time per frame
};

struct PoseRunOptions {
  std::filesystem::path board_file;
  pose::PoseConfig config;
  double groundtruth_tolerance_s = 0.005;
  std::size_t max_frames = 0;  // 0: all
};

PoseReport run_pose(const std::filesystem::path& dir, const PoseRunOptions& options,
                    const std::function<void(const PoseFrame&)>& visit = {});
// The summary `tissuetrack pose` prints.
std::string format_pose_report(const PoseReport& r);

// -------------------------------------------------------------------------------------- tracking

struct TrackOptions {
  std::filesystem::path board_file;
  tracking::TrackerConfig tracker;         // e.g. load_tracker_config(config/vision.yaml)
  std::size_t max_frames = 0;              // 0: all
  double groundtruth_tolerance_s = 0.005;
  double truth_tolerance_s = 1e-4;         // truth/ frames carry the colour timestamps
  // Keypoints whose true displacement is below this are "not deformed": a kDeformed target on one
  // of them is a false positive.
  double still_threshold_m = 0.0005;
  // The model must lie on the recording's true rest surface: median distance of its surface nodes
  // above this means it is not this recording's phantom (or not placed as the board file says).
  double max_tie_distance_m = 0.001;
};

// Errors of one frame against truth/ (lengths in m).
struct FrameErrors {
  bool evaluated = false;  // a tracked mesh and a truth frame exist
  double vertex_mean_m = 0.0, vertex_max_m = 0.0;
  std::size_t deformed_targets = 0, false_deformed = 0, still_targets = 0;
  double true_force_n = 0.0;
  double estimated_force_n = 0.0;  // FEM force estimate (Tracker::keypoint_set reaction), tracked frames, with or without truth
};

struct FrameView {
  std::size_t index = 0;
  const frame::RgbdFrame& frame;
  const tracking::FrameSummary& summary;
  const tracking::Tracker& tracker;
  const recording::TruthFrame* truth;  // nullptr without truth for this frame
  const FrameErrors& errors;
};

struct StageTimes {
  ErrorSamples pose_s, crop_s, octree_s, match_s, vision_s, fem_s, total_s;  // vision = pose+crop+octree+match
};

struct TrackReport {
  std::string name;
  Counts counts;
  std::size_t tracked = 0, held = 0, fem_invalid = 0, unsettled = 0, pose_valid = 0;
  std::array<std::size_t, pose::kPoseStatusCount> pose_status{};
  std::array<std::size_t, correspondence::kFrameStatusCount> match_status{};
  bool has_groundtruth = false, has_truth = false;
  ErrorSamples pose_translation_m, pose_rotation_deg;
  // Against truth/: every surface node of the model in every evaluated frame; the distance of
  // each OBB-test-2 target (and each rest anchor) to the true surface; keypoints matched while
  // truly still, and how many of those were reported deformed.
  std::size_t evaluated_frames = 0;
  std::size_t surface_nodes = 0;
  ErrorSamples vertex_m, frame_max_vertex_m;
  ErrorSamples target_m, rest_target_m;
  std::size_t still_targets = 0, false_deformed = 0;
  // Kinematic tool targets: frames that had any, and all of them; estimated vs true force
  // magnitude over the tracked frames with truth.
  bool has_kinematics = false;
  std::size_t tool_frames = 0, tool_targets = 0;
  ErrorSamples force_error_n;
  StageTimes times;

  [[nodiscard]] double false_deformed_rate() const noexcept {
    return still_targets == 0 ? 0.0 : static_cast<double>(false_deformed) / static_cast<double>(still_targets);
  }
};

// Runs the tracker over every frame of the recording in order. `visit` sees each frame after the
// tracker processed it (the mesh is tracker.positions_m(), model frame). Throws on unreadable
// input, a model that does not fit the recording's truth, or a replay failure.
TrackReport run_tracker(const fem::Model& model, const std::filesystem::path& dir, const TrackOptions& options,
                        const std::function<void(const FrameView&)>& visit = {});

// The error table in the form of the RGB-D/FEM seed's tables 2 and 3 (one row per recording:
// frames, mean, standard deviation and maximum vertex error in mm), then correspondence accuracy,
// pose errors and per-stage timing.
std::string format_track_report(const std::vector<TrackReport>& reports);
tt::json::Json track_report(const std::vector<TrackReport>& reports);
std::string track_report_json(const std::vector<TrackReport>& reports);  // track_report as text

}  // namespace tt::evaluation
