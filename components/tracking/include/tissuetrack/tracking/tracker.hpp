#pragma once
// The per-frame tracker in two stages that the offline `track` command (Tracker) and the
// real-time node (one stage per task) drive alike:
//   VisionFrontEnd: camera pose -> keypoint correspondences -> kinematic tool targets: the frame's
//     FEM targets;
//   FemRelaxer: the FEM stepper with the support held, driven by the newest targets (warm start,
//     quasi-static relaxation) and the settle rule of a frame.
// Tracker chains them and steps each frame until settled.
//
// configure() allocates and may throw. process_frame() is noexcept and keeps to preallocated
// buffers of its own, except inside the pose detector (OpenCV), which allocates, and the
// correspondence search when `search: octree` is chosen over the default preallocated grid
// (config/vision.yaml, docs/decisions/0452-vision-stage-allocation.md, 0457); so it runs on the
// vision stage.
#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include <Eigen/Core>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/correspondence/tool_registration.hpp"
#include "tissuetrack/correspondence/tool_targets.hpp"
#include "tissuetrack/fem/boundary.hpp"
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
  int min_steps_per_frame = 48;
  int max_steps_per_frame = 4000;
  int steps_per_check = 16;
  double settle_residual = 0.1;         // stepper residual below which the frame is settled
  // Quasi-static relaxation (the default, stepper.relaxation): and the stepper's estimated distance
  // to equilibrium (StepStats::error_bound_m) within this, m.
  double settle_tolerance_m = 3e-4;
  // Dynamic relaxation: and kinetic energy small: sqrt(2 KE / mass).
  double settle_max_speed_m_per_s = 1e-3;
  // A model displaced nowhere more than this is at rest and settled: its residual is then a ratio of
  // two vanishing forces and says nothing.
  double settle_rest_displacement_m = 1e-4;
  // Dynamic relaxation only. Mass-proportional damping: kModel keeps the stepper's estimate from the model's size and
  // wave speed (or stepper.damping if set); kSlowestMode critically damps the slowest mode of the
  // model held on the support set (fem::lowest_mode), computed once at configure().
  enum class Damping : std::uint8_t { kModel, kSlowestMode };
  Damping damping = Damping::kModel;
  // The instrument whose kinematic pose frames carry (tool.yaml of a recording); diameter 0: none.
  // Used when matcher.tool_kinematics is on.
  correspondence::ToolShape tool;
  // The kinematic tool pose corrected by the instrument's surface in the depth image (section
  // `tool_registration` of vision.yaml, decision 0462). Off: the kinematic pose as it comes.
  correspondence::ToolRegistrationConfig tool_registration;
  // Tool contact on the deformed surface (FemRelaxer): on a settled state, surface nodes that have
  // moved into the tool join the tool's targets and the FEM relaxes again; at most this many such
  // rounds per frame (0: only nodes whose rest position the tool occupies are driven).
  int contact_rounds = 4;
  // Also look for that contact at every settle check once the frame's minimum steps are done, not
  // only on a settled state: the tissue found moving into the tool then joins it while the state
  // still relaxes, instead of after a settled state that must relax again (decision 0307 amendment).
  bool contact_while_relaxing = false;
  // Tool contact sticks (the tissue under the face holds its place on it). When the FEM turns
  // invalid while the tool drives it, the next frames hold the tool's nodes only along the tool's
  // axis instead (sliding contact), until a frame has no tool targets: a coarse mesh that cannot
  // wrap the rim with sticking nodes can still relax that way (decision 0459, second amendment).
  // Only while the tool's axis lies within 5 degrees of a model axis (the stepper prescribes per
  // model axis); otherwise contact keeps sticking.
  bool sliding_contact_fallback = false;
  // Quasi-static: compressed elements stiffen (neo-Hookean) beyond the small-strain stiffness the
  // fictitious masses were sized for, and the precomputed step would overshoot and invert them. Once
  // an element's det F falls below stiffening_det_f the masses of its nodes are scaled by
  // (stiffening_det_f / det F)^stiffening_exponent, at most max_mass_scale (Stepper::stiffen_masses).
  double stiffening_det_f = 0.8;
  double stiffening_exponent = 2.0;
  double max_mass_scale = 64.0;
  // Steps between those mass updates, whatever the caller's step count per call: the node (24
  // steps a tick) and `track` (16 between settle checks) then step the same way.
  int stiffening_interval_steps = 8;
  // Quasi-static: the share of the keypoints on the side away from the support that are held, with
  // the support, when the slowest mode for the damping is estimated at configure (0: the support
  // alone). A tracked frame drives most of the visible keypoints, which raises the slowest mode
  // well above the support's; the damping designed for the support's mode then contracts every mode
  // only at that mode's rate (decision 0204, amendment).
  double mode_keypoint_share = 0.25;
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
  std::uint32_t contact_targets = 0;  // nodes the tool drove by contact with the deformed surface (FemRelaxer)
  std::uint32_t released_tool_targets = 0;  // tool targets left free: the node already lay below the face (FemRelaxer)
  bool sliding_contact = false;       // the tool's nodes held along its axis only (sliding_contact_fallback)
  double mass_scale = 1.0;            // fictitious mass scale the FEM ended the frame with
  int fem_steps = 0;
  bool settled = false;
  double residual = 0.0;
  double max_displacement_m = 0.0;
  std::int64_t pose_ns = 0, match_ns = 0, fem_ns = 0;
  std::int64_t now_ns = 0;  // as passed in
  correspondence::KeypointCounts keypoints;  // why each keypoint was or was not used
  correspondence::Timings match_timings;     // crop, octree and matching parts of match_ns
  std::uint32_t cloud_points = 0;            // depth points kept after the crop
  // The robot's tool pose as corrected by the depth image (tool_registration): the estimate in the
  // tool frame, how many instrument points this frame gave, whether it is applied.
  Eigen::Vector3f tool_offset_m{0, 0, 0};
  std::uint32_t tool_side_points = 0, tool_ring_points = 0;
  bool tool_offset_applied = false;
};

struct TrackerHealth {
  std::uint64_t frames = 0;
  std::uint64_t tracked = 0;
  std::uint64_t held = 0;
  std::uint64_t fem_invalid = 0;
  std::uint64_t unsettled = 0;  // tracked frames that hit max_steps_per_frame
};

// Whether a frame's FEM state counts as settled: quasi-static, StepStats::settled with
// settle_tolerance_m, settle_residual and settle_rest_displacement_m; dynamic, balanced and the free
// nodes slower than settle_max_speed_m_per_s. The tracker and the node both use it.
[[nodiscard]] bool settle_rule(const TrackerConfig& config, fem::Relaxation relaxation, double total_mass_kg,
                               const fem::StepStats& stats) noexcept;

// Reads the `tracking` section of config/vision.yaml (FEM stepping per frame); finish() is called.
// The stepper's thread count comes from `fem_threads`.
void parse_tracking_section(config::Section section, TrackerConfig& config);
// The whole tracker configuration from a vision.yaml (sections pose, correspondence, tracking).
// Throws config::ConfigError naming file:line and key.
TrackerConfig load_tracker_config(const std::filesystem::path& vision_yaml);

// The first stage: per frame, the camera pose, the correspondences and the tool targets, merged into
// one list of FEM targets (tool targets first; a visual target for a node the tool drives is
// dropped). configure() allocates and may throw; estimate_pose() and make_targets() are noexcept and
// use preallocated buffers (OpenCV and PCL allocate inside, decision 0452).
class VisionFrontEnd {
 public:
  void configure(const fem::Model& model, const pose::BoardSpec& board, const frame::CameraIntrinsics& intrinsics,
                 const TrackerConfig& config, pose::Trajectory ground_truth = {});
  // The camera pose of `frame` (kept for make_targets()).
  const pose::PoseResult& estimate_pose(const frame::RgbdFrame& frame) noexcept;
  // Correspondences from the last estimated pose and the tool targets of `frame`'s tool pose into
  // targets(); fills the vision fields of `summary` (statuses, counts, timings of the match). A rest
  // anchor that contradicts a tool target nearby (deeper than the small box's half height plus
  // correspondence.rest_conflict_slope x distance, decision 0458) is dropped, as the matcher drops
  // those contradicting its own deformed targets: counted in keypoints.rest_conflicting. With
  // correspondence.rim_deformed_targets off, so is a deformed target on a node that shares an
  // element with a tool-driven one (decision 0461): counted in keypoints.beside_tool.
  void make_targets(const frame::RgbdFrame& frame, FrameSummary& summary) noexcept;

  [[nodiscard]] std::span<const fem::NodeTarget> targets() const noexcept { return {node_targets_.data(), count_}; }
  // The frame's tool pose the targets were made with (tx ty tz qx qy qz qw, board frame): the
  // robot's, corrected by the registration when it is on (decision 0462), and whether it is valid.
  [[nodiscard]] const std::array<double, 7>& tool_pose() const noexcept { return tool_pose_; }
  [[nodiscard]] bool tool_pose_valid() const noexcept { return tool_pose_valid_; }
  // The registration of the robot's tool pose (its estimate; corrected() for another frame's pose).
  [[nodiscard]] const correspondence::ToolRegistration& tool_registration() const noexcept { return registration_; }
  // How many of targets() (the first ones) come from the tool kinematics.
  [[nodiscard]] std::size_t tool_target_count() const noexcept { return tool_count_; }
  [[nodiscard]] std::size_t max_targets() const noexcept { return node_targets_.size(); }
  [[nodiscard]] const pose::PoseResult& last_pose() const noexcept { return last_pose_; }
  [[nodiscard]] const correspondence::TargetList& last_visual_targets() const noexcept { return visual_; }
  [[nodiscard]] const correspondence::TargetList& last_tool_targets() const noexcept { return tool_targets_; }
  [[nodiscard]] const pose::PoseHealth& pose_health() const noexcept { return pose_.health(); }
  [[nodiscard]] const correspondence::Health& match_health() const noexcept { return matcher_.health(); }

 private:
  pose::PoseEstimator pose_;
  correspondence::Matcher matcher_;
  correspondence::TargetList visual_;
  correspondence::ToolTargets tool_;
  correspondence::ToolRegistration registration_;
  std::array<double, 7> tool_pose_{};
  bool tool_pose_valid_ = false;
  correspondence::TargetList tool_targets_;
  std::vector<std::uint8_t> tool_driven_;  // per mesh node: a tool target drives it this frame
  std::vector<Eigen::Vector3f> rest_m_;    // per mesh node, model frame
  std::vector<float> tool_depth_m_;        // per tool target of the frame: how far it is pressed in
  fem::NodeNeighbours mesh_graph_;          // with tool targets and rim_deformed_targets off
  std::vector<std::uint8_t> tool_rim_;     // per mesh node: next to a tool-driven node this frame
  float rest_half_height_m_ = 0.0f;        // OBB test 1's small box: what a rest anchor asserts
  float rest_conflict_slope_ = 0.0f;
  std::vector<fem::NodeTarget> node_targets_;
  std::size_t count_ = 0;
  std::size_t tool_count_ = 0;
  pose::PoseResult last_pose_;
};

// The second stage: the stepper as the tracking configuration sets it up (relaxation, ramp, the
// support set held at rest, the set of driven nodes whose reaction is the tool force), and the
// settle rule. configure() allocates and may throw; the rest is real-time safe.
class FemRelaxer {
 public:
  // `T_board_model` places the model on the board, where the tool pose is given (contact).
  void configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model, const TrackerConfig& config,
                 std::size_t max_targets);
  // New targets (nodes no longer listed become free); the previous state is the warm start. The
  // first `tool_count` are the tool's, held in a set of their own: with the tool kinematics the
  // force of the tool is the reaction of the nodes it drives, not of the visual anchors around it
  // (which carry part of the load back). After an invalid state the stepper first restarts
  // (restart()), and the targets ramp in from there.
  // With the frame's tool pose (board frame, `tx ty tz qx qy qz qw`) and the tool configured, the
  // tool also drives every surface node of the current (deformed) state inside it, and later ones
  // that move into it before the frame settles (TrackerConfig::contact_rounds); a visual target for
  // such a node is dropped. A tool target of a node the tool did not drive on the previous targets
  // that already lies deeper than its target is left free (released_tool_targets()). After an
  // invalid state under the tool, with sliding_contact_fallback, the tool's nodes are held along its
  // axis only until a call without tool targets (sliding_contact()).
  fem::TargetStatus apply(std::span<const fem::NodeTarget> targets, std::size_t tool_count = 0,
                          const std::array<double, 7>* tool_pose = nullptr) noexcept;
  // Steps n steps; false once invalid.
  bool step(int n) noexcept;
  // Steps taken on the current targets satisfy the settle rule (settle_rule()) and no surface node
  // has moved into the tool (or the frame's contact rounds are spent); on new contact the targets
  // grow and it is false. The first settled state on each set of targets is kept as the state to
  // restart from.
  bool check_settled() noexcept;
  // Steps to take before the next check_settled(): up to the stepper's next error bound (the rest of
  // the ramp and of its 16-step block), at most TrackerConfig::steps_per_check.
  [[nodiscard]] int steps_to_next_check() const noexcept {
    return std::max(1, std::min(config_.steps_per_check, stepper_.steps_to_error_bound()));
  }
  // Valid again after an invalid state: from the last settled state (a deep press goes on from
  // where it was instead of ramping in again from rest), or from rest if there is none or if the
  // FEM already failed from that state without settling since. True when it resumed from a kept
  // state, false when it went back to rest.
  bool restart() noexcept;
  // Back to rest, valid again; forgets the kept state.
  void reset() noexcept;

  [[nodiscard]] const fem::Stepper& stepper() const noexcept { return stepper_; }
  // The set whose reaction is the tool force: the tool's when the frame has tool targets, else the
  // visual targets' (what the measured surface exerts on the model).
  [[nodiscard]] int force_set() const noexcept { return driven_tool_count_ > 0 ? tool_set_ : driven_set_; }
  [[nodiscard]] std::span<const std::int32_t> driven_nodes() const noexcept { return {driven_.data(), driven_count_}; }
  // Tool-driven nodes of the current targets found by contact with the deformed surface.
  [[nodiscard]] std::size_t contact_count() const noexcept { return contacts_.size(); }
  // Tool targets of this frame left free: their nodes, not driven by the tool on the previous
  // targets, already lay deeper than the tool's face there (dragged down by pressed neighbours), so
  // the tool does not touch them yet; driving them would pull them up against their neighbours
  // (at a rim that inverts elements). Contact with the deformed surface takes them once it does.
  [[nodiscard]] std::size_t released_tool_targets() const noexcept { return released_; }
  // The current targets hold the tool's nodes along its axis only (TrackerConfig::sliding_contact_fallback).
  [[nodiscard]] bool sliding_contact() const noexcept { return sliding_ && tool_axes_ != fem::kAllAxes; }

 private:
  // The frame's targets with the contact nodes into the stepper's sets.
  fem::TargetStatus load_targets() noexcept;
  // Adds the surface nodes now inside the tool; how many.
  std::size_t find_contacts() noexcept;
  // Drops the frame's tool targets of nodes the tool did not drive before that already lie deeper
  // than their target along the tool's axis `up` (model frame; not in contact yet); how many.
  std::size_t release_tool_targets_below(const Eigen::Vector3f& up) noexcept;

  TrackerConfig config_;
  fem::Stepper stepper_;
  correspondence::ToolTargets contact_;
  correspondence::TargetList contacts_;        // this frame's contact targets
  std::vector<fem::NodeTarget> input_;         // this frame's targets as given
  std::size_t input_count_ = 0, input_tool_count_ = 0;
  std::vector<fem::NodeTarget> merged_;        // input tool targets, contacts, then visual ones
  std::vector<std::uint8_t> node_mask_;        // per mesh node: tool-driven (scratch, all 0 between uses)
  std::array<double, 7> tool_pose_{};
  bool tool_pose_valid_ = false;
  int contact_rounds_left_ = 0;

  int driven_set_ = -1;
  int tool_set_ = -1;
  double total_mass_kg_ = 0.0;
  std::vector<std::int32_t> driven_;
  std::size_t driven_count_ = 0;
  std::size_t driven_tool_count_ = 0;  // the first of driven_ are the tool's
  std::size_t released_ = 0;           // this frame's tool targets released (release_tool_targets_below)
  bool sliding_ = false;               // sliding contact since the FEM failed under the tool
  std::uint8_t tool_axes_ = fem::kAllAxes;  // axes the tool's targets prescribe this frame
  std::int64_t steps_on_targets_ = 0;
  fem::SavedState last_settled_;
  bool saved_on_targets_ = false;    // last_settled_ is of the current targets
  bool resumed_unsettled_ = false;   // restarted from last_settled_ and not settled since
};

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
  // and the index of the constraint set whose reaction is the force estimate (FemRelaxer::force_set:
  // the tool's nodes when the frame has tool targets, else the keypoint targets).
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
