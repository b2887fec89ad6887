#pragma once
// The robot's tool pose corrected by what the depth camera sees of the instrument (decision 0462).
//
// A robot knows its instrument from its joint kinematics and a hand-eye calibration, whose residual
// (typically up to a millimetre) is fixed for a session. Under the tool that residual is the whole
// error of the press depth the tracker imposes, and at contact onset a few tenths of a millimetre
// are most of the force. The camera sees the instrument: the side of its head, the ring on top of
// the head around the shaft, the shaft. Each depth point near that surface, taken into the tool
// frame of the kinematic pose, says how far the surface lies from where the kinematics put it
// along the surface's normal. Their least-squares solution, accumulated over frames with a slow
// forgetting factor, is the calibration residual (a translation and a small rotation about the tip,
// in the tool frame); the corrected pose is the kinematic pose moved by it.
//
// The side of the head and the shaft fix the two directions across the axis; only the ring on top
// of the head (between the shaft and the head's rim) fixes the offset along the axis, so that needs
// the shaft's diameter to be known and smaller than the head's. Points on the lower half of the head
// are not used: tissue pressed up around the head would pass for its side. A direction that no
// point constrains keeps the zero-offset prior.
//
// configure() allocates nothing per frame later; update() and corrected() are real-time safe
// (noexcept, no allocation, deterministic).
#include <array>
#include <cstdint>

#include <Eigen/Geometry>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/correspondence/tool_targets.hpp"
#include "tissuetrack/frame/rgbd_frame.hpp"

namespace tt::correspondence {

struct ToolRegistrationConfig {
  bool enabled = false;
  // A depth point farther than this from the instrument's surface (at the corrected pose) is not
  // the instrument's: tissue, background or an outlier.
  double gate_m = 0.0015;
  // Forgetting: each frame's evidence weighs (1 - 1 / memory_frames) of the one before; the
  // calibration residual is taken as constant over about this many frames.
  int memory_frames = 300;
  // Weight of the zero-offset prior, in depth points: until that many points constrain a
  // direction, the estimate along it stays near zero.
  double prior_points = 30.0;
  // An estimate longer than this is not applied (the kinematics or the camera are off by more than
  // a calibration residual; reported as rejected).
  double max_offset_m = 0.003;
  int pixel_stride = 1;
  // The kinematics' frame-to-frame noise (1 sigma per axis, m). Above 0, each frame's pose is also
  // moved by that frame's own evidence, weighed against this noise; 0: the slow estimate only.
  double kinematic_jitter_m = 0.0;
  // Learn that noise from the frames (kinematic_jitter_m is where it starts): a frame's own
  // deviation spreads by the noise plus the uncertainty its depth points leave.
  bool estimate_kinematic_jitter = false;
};
// Reads the `tool_registration` section of config/vision.yaml; finish() is called on it.
ToolRegistrationConfig parse_tool_registration_config(config::Section section);

struct ToolRegistrationFrame {
  std::uint32_t side_points = 0;  // on the head's upper half and the shaft (across the axis)
  std::uint32_t ring_points = 0;  // on the ring on top of the head (along the axis)
  bool applied = false;           // corrected() moves the pose (an estimate within max_offset_m)
  // This frame's own deviation from the estimate (translation, tool frame; kinematic_jitter_m).
  Eigen::Vector3d frame_offset_m{0, 0, 0};
  double kinematic_jitter_m = 0.0;  // the kinematics' noise the frame was weighed against
};

class ToolRegistration {
 public:
  // Throws std::invalid_argument for a bad configuration or shape (the error names the field).
  void configure(const frame::CameraIntrinsics& intrinsics, const ToolShape& tool, const ToolRegistrationConfig& config);

  // One frame's depth with its camera pose (camera -> board) and the robot's tool pose
  // (`tx ty tz qx qy qz qw`, tool -> board). Frames without a valid camera or tool pose, or of
  // another size than the configured camera, add no evidence.
  ToolRegistrationFrame update(const frame::RgbdFrame& frame, const Eigen::Isometry3d& T_board_camera, bool camera_valid,
                               const std::array<double, 7>& tool_pose, bool tool_valid) noexcept;

  // `tool_pose` moved by the current estimate (unchanged while disabled or rejected), and by the
  // frame's own deviation when `frame` (update()'s answer for the frame of this pose) is given.
  [[nodiscard]] std::array<double, 7> corrected(const std::array<double, 7>& tool_pose,
                                                const ToolRegistrationFrame* frame = nullptr) const noexcept;

  // The current estimate: where the instrument is relative to its kinematic pose, tool frame, m.
  [[nodiscard]] Eigen::Vector3d offset_tool_m() const noexcept { return state_m_.head<3>(); }
  // The rotation part of the estimate (axis times angle, rad, about the tip, tool frame).
  [[nodiscard]] Eigen::Vector3d rotation_tool_rad() const noexcept { return state_m_.tail<3>(); }
  [[nodiscard]] bool applied() const noexcept { return applied_; }
  [[nodiscard]] bool enabled() const noexcept { return config_.enabled && radius_m_ > 0.0; }
  void reset() noexcept;

 private:
  ToolRegistrationConfig config_;
  frame::CameraIntrinsics intrinsics_;
  double radius_m_ = 0.0, head_m_ = 0.0, shaft_radius_m_ = 0.0;
  double forget_ = 1.0;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  Matrix6d normal_ = Matrix6d::Zero();    // sum of j j^T, j = (n, p x n)
  Vector6d residual_ = Vector6d::Zero();  // sum of j r
  Vector6d state_m_ = Vector6d::Zero();   // translation (m) and rotation (rad) about the tip, tool frame
  bool applied_ = false;
  double jitter_var_m2_ = 0.0;  // the kinematics' frame-to-frame noise, per axis (m^2)
  long jitter_frames_ = 0;      // frames it was learnt from

  // This frame's own deviation (translation) from the estimate, from its normal equations `Af`, `b`,
  // sum of squared residuals `rr` over `n_points`; zero when longer than three noise sigmas per
  // axis. Learns the kinematics' noise too (estimate_kinematic_jitter).
  Eigen::Vector3d frame_deviation(const Matrix6d& Af, const Vector6d& b, double rr, std::uint32_t n_points) noexcept;
  // The small motion of `state` as a transform of the tool frame.
  static Eigen::Isometry3d motion(const Vector6d& state) noexcept;
};

}  // namespace tt::correspondence
