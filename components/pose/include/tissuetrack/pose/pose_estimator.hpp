#pragma once
// Camera pose in the board frame (T_board_camera) from a marker board in the colour image, or from
// the recording's groundtruth.txt. Never reuses an earlier pose: every frame gets its own verdict.
//
// Not real-time safe: OpenCV's marker detector allocates. It runs on the vision stage (soft real
// time), see docs/decisions/0452-vision-stage-allocation.md.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/pose/board.hpp"

namespace tt::pose {

enum class PoseStatus : std::uint8_t {
  kValid,
  kBadImage,           // empty or wrongly sized colour image
  kNoBoard,            // no marker of the board found
  kTooFewMarkers,      // fewer than min_markers of the board
  kPnpFailed,          // solvePnP did not converge or gave a non-finite pose
  kReprojectionError,  // RMS reprojection error above max_reprojection_px
  kBoardBehindCamera,  // the solution puts the board behind the camera
  kNoGroundTruth,      // source groundtruth: no sample within max_time_offset_s
};
const char* to_string(PoseStatus s) noexcept;
inline constexpr int kPoseStatusCount = 8;

enum class PoseSource : std::uint8_t { kMarkers, kGroundTruth };
// kEdgeLines: sub-pixel corners, then lines fitted to each marker's four edges and intersected
// (decision 0456); the others are OpenCV's methods.
enum class CornerRefinement : std::uint8_t { kNone, kSubpix, kContour, kAprilTag, kEdgeLines };

struct PoseConfig {
  PoseSource source = PoseSource::kMarkers;
  CornerRefinement refinement = CornerRefinement::kEdgeLines;
  int subpix_window_px = 3;          // half window; 5 biases corners of markers under ~40 px
  double edge_half_profile_px = 2.5; // edge lines: search +- this far across each marker edge
  int min_markers = 4;
  double max_reprojection_px = 1.5;  // RMS over all used corners
  bool refine_detected = true;       // cv::aruco::refineDetectedMarkers (finds missed markers)
  double max_time_offset_s = 0.02;   // groundtruth source: nearest sample must be this close
  // Adaptive-threshold windows tried by the detector (OpenCV: min 3, max 23, step 10, i.e. three
  // passes). One window suited to the markers' size in the image is most of the frame budget.
  int threshold_window_min_px = 7;
  int threshold_window_max_px = 7;
  int threshold_window_step_px = 10;
};
// Reads the `pose` section of config/vision.yaml; finish() is called on it.
PoseConfig parse_pose_config(config::Section section);

struct PoseResult {
  PoseStatus status = PoseStatus::kNoBoard;
  Eigen::Isometry3d T_board_camera = Eigen::Isometry3d::Identity();  // meaningful only if valid
  int markers_used = 0;
  double reprojection_rms_px = 0.0;
  [[nodiscard]] bool valid() const noexcept { return status == PoseStatus::kValid; }
};

struct PoseHealth {
  std::uint64_t frames = 0;
  std::uint64_t valid = 0;
  std::uint64_t by_status[kPoseStatusCount] = {};
};

// A TUM trajectory (`t tx ty tz qx qy qz qw`, poses of the camera in the world frame).
class Trajectory {
 public:
  // Throws std::runtime_error naming file and line for malformed lines; '#' lines are comments.
  static Trajectory load(const std::filesystem::path& file);
  void add(double stamp_s, const Eigen::Isometry3d& pose);
  // Nearest sample within max_offset_s, or false.
  bool lookup(double stamp_s, double max_offset_s, Eigen::Isometry3d& pose) const noexcept;
  [[nodiscard]] std::size_t size() const noexcept { return stamps_.size(); }
  // Every pose followed by `camera_from_other`: the trajectory of another camera rigidly fixed to
  // this one (a stereo rig's rectified left camera: StereoDepthSource::left_from_rectified()).
  [[nodiscard]] Trajectory followed_by(const Eigen::Isometry3d& camera_from_other) const;

 private:
  std::vector<double> stamps_;  // sorted
  std::vector<Eigen::Isometry3d> poses_;
};
// One TUM line (no newline), 9 significant decimals for the translation, 9 for the quaternion.
std::string tum_line(double stamp_s, const Eigen::Isometry3d& pose);

class PoseEstimator {
 public:
  PoseEstimator();
  ~PoseEstimator();
  PoseEstimator(const PoseEstimator&) = delete;
  PoseEstimator& operator=(const PoseEstimator&) = delete;

  // Builds the board and detector. `ground_truth` is required when config.source is kGroundTruth
  // (throws std::invalid_argument otherwise).
  void configure(const BoardSpec& board, const PoseConfig& config,
                 const frame::CameraIntrinsics& intrinsics, Trajectory ground_truth = {});

  // Pose for one frame. Counts the verdict in health().
  PoseResult estimate(const frame::RgbdFrame& frame);
  [[nodiscard]] const PoseHealth& health() const noexcept { return health_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PoseHealth health_;
};

}  // namespace tt::pose
