#include "tissuetrack/correspondence/tool_targets.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tt::correspondence {

void ToolTargets::configure(const fem::Model& model, const Eigen::Isometry3d& T_board_model, const ToolShape& tool,
                            double min_penetration_m, std::span<const std::int32_t> excluded) {
  if (!(tool.diameter_m >= 0.0) || !(tool.edge_radius_m >= 0.0) || !(tool.head_length_m > 0.0) ||
      !(min_penetration_m >= 0.0)) {
    throw std::invalid_argument("tool targets: diameter, edge radius and margin must be >= 0, head length > 0");
  }
  if (tool.edge_radius_m > tool.diameter_m / 2) {
    throw std::invalid_argument("tool targets: edge radius " + std::to_string(tool.edge_radius_m) +
                                " m is larger than the tool's radius " + std::to_string(tool.diameter_m / 2) + " m");
  }
  radius_m_ = tool.diameter_m / 2;
  fillet_m_ = tool.edge_radius_m;
  head_m_ = tool.head_length_m;
  min_penetration_m_ = min_penetration_m;
  T_model_board_ = T_board_model.inverse();
  nodes_.clear();
  rest_m_.clear();
  std::vector<char> skip(model.mesh.nodes_m.size(), 0);
  for (const auto n : excluded) {
    if (n >= 0 && static_cast<std::size_t>(n) < skip.size()) skip[static_cast<std::size_t>(n)] = 1;
  }
  for (const auto n : model.surface.nodes) {
    if (n < 0 || static_cast<std::size_t>(n) >= skip.size() || skip[static_cast<std::size_t>(n)]) continue;
    nodes_.push_back(n);
    rest_m_.push_back(model.mesh.nodes_m[static_cast<std::size_t>(n)]);
  }
}

bool board_from_tool_pose(const std::array<double, 7>& pose, Eigen::Isometry3d& T_board_tool) noexcept {
  for (const double v : pose) {
    if (!std::isfinite(v)) return false;
  }
  const Eigen::Quaterniond q(pose[6], pose[3], pose[4], pose[5]);
  if (!(q.norm() > 0.5)) return false;
  T_board_tool = Eigen::Isometry3d::Identity();
  T_board_tool.linear() = q.normalized().toRotationMatrix();
  T_board_tool.translation() = Eigen::Vector3d(pose[0], pose[1], pose[2]);
  return true;
}

bool ToolTargets::model_from_tool(const std::array<double, 7>& pose, bool valid,
                                  Eigen::Isometry3d& T_model_tool) const noexcept {
  Eigen::Isometry3d T_board_tool;
  if (!valid || !enabled() || !board_from_tool_pose(pose, T_board_tool)) return false;
  T_model_tool = T_model_board_ * T_board_tool;
  return true;
}

bool ToolTargets::axis_in_model(const std::array<double, 7>& pose, bool valid, Eigen::Vector3f& up_m) const noexcept {
  Eigen::Isometry3d T_model_tool;
  if (!model_from_tool(pose, valid, T_model_tool)) return false;
  up_m = T_model_tool.linear().col(2).cast<float>();
  return true;
}

bool ToolTargets::project(const Eigen::Isometry3d& T_model_tool, const Eigen::Vector3d& p,
                          Eigen::Vector3f& target_m) const noexcept {
  const double rho = std::hypot(p.x(), p.y());
  if (rho >= radius_m_ || p.z() >= head_m_) return false;
  // Height of the tool's bottom surface at this radius: the flat face, then the rounded rim.
  const double rim = rho - (radius_m_ - fillet_m_);
  const double profile = rim > 0.0 ? fillet_m_ - std::sqrt(std::max(fillet_m_ * fillet_m_ - rim * rim, 0.0)) : 0.0;
  if (p.z() - profile <= min_penetration_m_) return false;
  // Along the tool axis onto the face or rim: the tissue there sticks to the tool.
  target_m = (T_model_tool * Eigen::Vector3d(p.x(), p.y(), profile)).cast<float>();
  return true;
}

std::size_t ToolTargets::process(const std::array<double, 7>& pose, bool valid, TargetList& out) noexcept {
  out.clear();
  Eigen::Isometry3d T_model_tool;
  if (!model_from_tool(pose, valid, T_model_tool)) return 0;
  const Eigen::Isometry3d T_tool_model = T_model_tool.inverse();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    Target t;
    if (!project(T_model_tool, T_tool_model * rest_m_[i], t.position_m)) continue;
    t.node = nodes_[i];
    t.keypoint = -1;
    t.kind = TargetKind::kTool;
    if (!out.push(t)) break;
  }
  return out.size();
}

std::size_t ToolTargets::process_deformed(const std::array<double, 7>& pose, bool valid,
                                          std::span<const Eigen::Vector3f> positions_m,
                                          std::span<const std::uint8_t> skip, TargetList& out) noexcept {
  Eigen::Isometry3d T_model_tool;
  if (!model_from_tool(pose, valid, T_model_tool)) return 0;
  const Eigen::Isometry3d T_tool_model = T_model_tool.inverse();
  std::size_t added = 0;
  for (const auto n : nodes_) {
    const auto k = static_cast<std::size_t>(n);
    if (k >= positions_m.size() || (k < skip.size() && skip[k] != 0)) continue;
    Target t;
    if (!project(T_model_tool, T_tool_model * positions_m[k].cast<double>(), t.position_m)) continue;
    t.node = n;
    t.keypoint = -1;
    t.kind = TargetKind::kTool;
    if (!out.push(t)) break;
    ++added;
  }
  return added;
}

}  // namespace tt::correspondence
