#pragma once
// Tool contact targets from the robot's kinematic tool pose (docs/decisions/0459-tool-kinematics-targets.md).
//
// The camera cannot see the tissue under the indenter; the robot knows where the indenter is. Every
// model surface node whose REST position the tool would penetrate (inside the cylinder, above the
// flat face or its rounded rim, below the top of the head) gets a target on the tool surface: its
// rest position projected along the tool axis onto the face or rim. This mirrors the simulated
// truth's unilateral contact (decision 0305): tissue in contact sticks to the tool, and while the
// tool is inside the rest shape the tissue presses on it.
//
// configure() allocates; process() is real-time safe (noexcept, no allocation, deterministic).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "tissuetrack/correspondence/matcher.hpp"
#include "tissuetrack/fem/model.hpp"

namespace tt::correspondence {

// A flat-tipped cylindrical instrument, tool frame: origin at the centre of the flat tip, +z up the
// shaft away from the tissue.
struct ToolShape {
  double diameter_m = 0.0;     // 0: no instrument known (process() gives no targets)
  double edge_radius_m = 0.0;  // rounded rim of the flat tip
  double head_length_m = 0.03; // full-diameter part above the tip
  double shaft_diameter_m = 0.0; // above the head; 0: not known (tool_registration.hpp)
};

// The instrument's pose `tx ty tz qx qy qz qw` (tool frame -> board frame) as a transform; false if a
// value is not finite or the quaternion is degenerate.
bool board_from_tool_pose(const std::array<double, 7>& pose, Eigen::Isometry3d& T_board_tool) noexcept;

class ToolTargets {
 public:
  // Candidates: the model's surface nodes except `excluded` (nodes held otherwise, e.g. the
  // support). `min_penetration_m`: a rest position must lie at least this deep inside the tool to
  // get a target (margin against the kinematic error when the tool only grazes the tissue).
  // Throws std::invalid_argument for a negative size or a rim larger than the radius.
  void configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model, const ToolShape& tool,
                 double min_penetration_m, std::span<const std::int32_t> excluded);

  // Targets (model frame, kind kTool, keypoint -1) for the tool pose `T_board_tool` given as
  // `tx ty tz qx qy qz qw`. An invalid or non-finite pose, or no instrument configured, gives none.
  std::size_t process(const std::array<double, 7>& T_board_tool, bool valid, TargetList& out) noexcept;

  // Contact of the DEFORMED surface (model frame, one position per mesh node): every candidate whose
  // current position lies inside the tool by more than the margin and whose `skip` entry is 0 gets a
  // target, its current position projected along the axis onto the face or rim (where it touches,
  // it sticks). Appended to `out` (not cleared); returns how many were added. Tissue dragged down
  // beside the footprint would otherwise pass through the tool and fold the elements at its rim.
  std::size_t process_deformed(const std::array<double, 7>& T_board_tool, bool valid,
                               std::span<const Eigen::Vector3f> positions_m, std::span<const std::uint8_t> skip,
                               TargetList& out) noexcept;

  // The tool's +z axis (up the shaft, away from the tissue) in the model frame for the pose
  // `tx ty tz qx qy qz qw`; false for an invalid or non-finite pose or no instrument.
  bool axis_in_model(const std::array<double, 7>& T_board_tool, bool valid, Eigen::Vector3f& up_m) const noexcept;

  [[nodiscard]] bool enabled() const noexcept { return radius_m_ > 0.0; }
  // Capacity a TargetList for process() needs.
  [[nodiscard]] std::size_t candidate_count() const noexcept { return nodes_.size(); }

 private:
  double radius_m_ = 0.0, fillet_m_ = 0.0, head_m_ = 0.0, min_penetration_m_ = 0.0;
  Eigen::Isometry3d T_model_board_ = Eigen::Isometry3d::Identity();
  std::vector<std::int32_t> nodes_;
  std::vector<Eigen::Vector3d> rest_m_;

  // The tool's pose in the model frame from `tx ty tz qx qy qz qw`; false if invalid or not finite.
  bool model_from_tool(const std::array<double, 7>& pose, bool valid, Eigen::Isometry3d& T_model_tool) const noexcept;
  // Target for a point p (tool frame) inside the tool, else false.
  bool project(const Eigen::Isometry3d& T_model_tool, const Eigen::Vector3d& p_tool, Eigen::Vector3f& target_m) const noexcept;
};

}  // namespace tt::correspondence
