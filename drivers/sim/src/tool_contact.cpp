#include "tissuetrack/sim/tool_contact.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "tissuetrack/fem/reference_stepper.hpp"

namespace tt::sim {

namespace {

constexpr double kCapReach_m = 0.001;  // how far below the tool face a cap's fourth node is pinned
constexpr std::uint8_t kFree = 0, kStuck = 1, kPinned = 2;  // contact state of a node

Eigen::Matrix3d tool_rotation(const ToolState& tool) noexcept {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), tool.axis_model).toRotationMatrix();
}

}  // namespace

ToolState interpolate(const ToolState& a, const ToolState& b, double t) noexcept {
  ToolState s;
  s.tip_model_m = (1.0 - t) * a.tip_model_m + t * b.tip_model_m;
  const Eigen::Vector3d axis = (1.0 - t) * a.axis_model + t * b.axis_model;
  s.axis_model = axis.norm() > 1e-12 ? Eigen::Vector3d(axis.normalized()) : b.axis_model;
  s.depth_m = (1.0 - t) * a.depth_m + t * b.depth_m;
  return s;
}

ToolContact::ToolContact(const fem::Model& model, const ToolSpec& tool)
    : radius_m_(tool.diameter_m / 2),
      fillet_m_(std::min(tool.edge_radius_m, tool.diameter_m / 2)),
      head_m_(tool.head_length_m),
      lambda_(model.material.lame_lambda_pa()),
      mu_(model.material.lame_mu_pa()),
      law_(model.material.law),
      model_(&model) {
  const std::size_t n_nodes = model.mesh.nodes_m.size();
  std::vector<char> fixed(n_nodes, 0);
  if (const fem::NodeSet* support = model.find_set("fixed"); support != nullptr) {
    for (const auto n : support->nodes) fixed[static_cast<std::size_t>(n)] = 1;
  }
  std::vector<std::int32_t> local(n_nodes, -1);
  for (const auto n : model.surface.nodes) {
    if (fixed[static_cast<std::size_t>(n)]) continue;
    local[static_cast<std::size_t>(n)] = static_cast<std::int32_t>(nodes_.size());
    nodes_.push_back(n);
  }
  const std::size_t count = nodes_.size();
  active_.assign(count, 0);
  anchor_.assign(count, Eigen::Vector3d::Zero());
  targets_.reserve(count);

  std::vector<std::int32_t> degree(count, 0), cap_degree(count, 0);
  for (const auto& t : model.mesh.tets) {
    bool all = true;
    for (const auto n : t) {
      const std::int32_t l = local[static_cast<std::size_t>(n)];
      if (l >= 0) ++degree[static_cast<std::size_t>(l)];
      all = all && l >= 0;
    }
    if (!all) continue;
    std::array<std::int32_t, 4> cap{};
    for (std::size_t k = 0; k < 4; ++k) {
      cap[k] = local[static_cast<std::size_t>(t[k])];
      ++cap_degree[static_cast<std::size_t>(cap[k])];
    }
    caps_.push_back(cap);
  }
  incident_offset_.assign(count + 1, 0);
  cap_offset_.assign(count + 1, 0);
  for (std::size_t i = 0; i < count; ++i) {
    incident_offset_[i + 1] = incident_offset_[i] + degree[i];
    cap_offset_[i + 1] = cap_offset_[i] + cap_degree[i];
  }
  incident_element_.resize(static_cast<std::size_t>(incident_offset_[count]));
  incident_corner_.resize(incident_element_.size());
  cap_index_.resize(static_cast<std::size_t>(cap_offset_[count]));
  std::vector<std::int32_t> fill(incident_offset_.begin(), incident_offset_.end() - 1);
  for (std::size_t e = 0; e < model.mesh.tets.size(); ++e) {
    for (std::size_t k = 0; k < 4; ++k) {
      const std::int32_t l = local[static_cast<std::size_t>(model.mesh.tets[e][k])];
      if (l < 0) continue;
      const auto slot = static_cast<std::size_t>(fill[static_cast<std::size_t>(l)]++);
      incident_element_[slot] = static_cast<std::int32_t>(e);
      incident_corner_[slot] = static_cast<std::int8_t>(k);
    }
  }
  std::vector<std::int32_t> cap_fill(cap_offset_.begin(), cap_offset_.end() - 1);
  for (std::size_t c = 0; c < caps_.size(); ++c) {
    for (const auto l : caps_[c]) cap_index_[static_cast<std::size_t>(cap_fill[static_cast<std::size_t>(l)]++)] = static_cast<std::int32_t>(c);
  }
}

void ToolContact::clear() noexcept {
  std::fill(active_.begin(), active_.end(), std::uint8_t{0});
  active_count_ = 0;
}

ToolContact::Local ToolContact::locate(const ToolState& tool, const Eigen::Matrix3d& R, const Eigen::Vector3f& p) const noexcept {
  Local out{R.transpose() * (p.cast<double>() - tool.tip_model_m), -1.0, Eigen::Vector3d::Zero()};
  const double rho = std::hypot(out.q.x(), out.q.y());
  const double h = out.q.z();
  if (rho >= radius_m_ || h >= head_m_) return out;
  const double rim = rho - (radius_m_ - fillet_m_);  // > 0: under the rounded rim
  const double profile = rim > 0.0 ? fillet_m_ - std::sqrt(std::max(fillet_m_ * fillet_m_ - rim * rim, 0.0)) : 0.0;
  if (h <= profile) return out;
  // Nearest tool surface: the bottom profile straight below, or the side wall straight out.
  out.depth_m = h - profile;
  out.surface = Eigen::Vector3d(out.q.x(), out.q.y(), profile);
  const double side = radius_m_ - rho;
  if (h > fillet_m_ && side < out.depth_m && rho > 0.0) {
    out.depth_m = side;
    out.surface = Eigen::Vector3d(out.q.x() * radius_m_ / rho, out.q.y() * radius_m_ / rho, h);
  }
  return out;
}

Eigen::Vector3d ToolContact::outward_normal(const Eigen::Vector3d& a) const noexcept {
  const double rho = std::hypot(a.x(), a.y());
  if (rho <= radius_m_ - fillet_m_ || rho <= 0.0) return -Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d radial(a.x() / rho, a.y() / rho, 0.0);
  if (a.z() >= fillet_m_) return radial;
  const Eigen::Vector3d centre = (radius_m_ - fillet_m_) * radial + fillet_m_ * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d n = a - centre;
  return n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : radial;
}

Eigen::Vector3d ToolContact::reaction_n(std::size_t i, std::span<const Eigen::Vector3f> pos) const noexcept {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  const fem::Model& m = *model_;
  for (auto s = static_cast<std::size_t>(incident_offset_[i]); s < static_cast<std::size_t>(incident_offset_[i + 1]); ++s) {
    const auto e = static_cast<std::size_t>(incident_element_[s]);
    const auto& t = m.mesh.tets[e];
    const Eigen::Matrix<double, 4, 3>& g = m.shape_gradients_per_m[e];
    Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
    for (std::size_t b = 0; b < 4; ++b) F += pos[static_cast<std::size_t>(t[b])].cast<double>() * g.row(static_cast<Eigen::Index>(b));
    // The model's own law (svk or neo_hookean), as the stepper; NaN for an inverted element.
    const Eigen::Matrix3d S = fem::ReferenceStepper<double>::second_piola_kirchhoff(law_, lambda_, mu_, F, nullptr);
    // The element's restoring force on the node is -V0 P dN/dX; the tool holds it with the opposite.
    r += m.rest_volume_m3[e] * (F * S) * g.row(incident_corner_[s]).transpose();
  }
  return r;
}

bool ToolContact::keep_caps_open(std::size_t i, Eigen::Vector3d& anchor) const noexcept {
  const fem::Model& m = *model_;
  for (auto s = static_cast<std::size_t>(cap_offset_[i]); s < static_cast<std::size_t>(cap_offset_[i + 1]); ++s) {
    const auto& cap = caps_[static_cast<std::size_t>(cap_index_[s])];
    bool others = true;
    for (const auto l : cap) others = others && (static_cast<std::size_t>(l) == i || active_[static_cast<std::size_t>(l)] != kFree);
    if (!others) continue;
    // All four would stick to the tool: their tool-frame volume must stay positive. Find the
    // element of the cap among the node's incident elements for its rest volume and node order.
    const auto volume_with = [&](const Eigen::Vector3d& a) {
      std::array<Eigen::Vector3d, 4> x;
      for (std::size_t k = 0; k < 4; ++k) {
        const auto l = static_cast<std::size_t>(cap[k]);
        x[k] = l == i ? a : anchor_[l];
      }
      return (x[1] - x[0]).cross(x[2] - x[0]).dot(x[3] - x[0]) / 6.0;
    };
    double rest = 0.0;
    for (auto k = static_cast<std::size_t>(incident_offset_[i]); k < static_cast<std::size_t>(incident_offset_[i + 1]); ++k) {
      const auto& t = m.mesh.tets[static_cast<std::size_t>(incident_element_[k])];
      bool same = true;
      for (std::size_t c = 0; c < 4; ++c) same = same && t[c] == nodes_[static_cast<std::size_t>(cap[c])];
      if (same) rest = m.rest_volume_m3[static_cast<std::size_t>(incident_element_[k])];
    }
    const double want = 0.25 * rest;
    const double v0 = volume_with(anchor);
    if (v0 >= want) continue;
    // The volume is affine in the node's position: lower the node into the tissue (along -z of the
    // tool) just enough, by at most a millimetre.
    const double slope = volume_with(anchor - Eigen::Vector3d::UnitZ() * 1e-3) - v0;  // per mm
    if (!(slope > 0.0)) return false;
    const double lower_mm = (want - v0) / slope;
    if (lower_mm > 1.0) return false;
    anchor.z() -= lower_mm * 1e-3;
  }
  return true;
}

bool ToolContact::update(const ToolState& tool, std::span<const Eigen::Vector3f> pos) noexcept {
  if (pos.empty()) return false;
  bool changed = false;
  const Eigen::Matrix3d R = tool_rotation(tool);
  const auto release = [&](std::size_t i) {
    active_[i] = kFree;
    --active_count_;
    changed = true;
  };
  // Release: a node when the tool would have to pull it (no adhesion); a cap's pin only once its
  // cap is no longer held by the other three.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (active_[i] == kFree) continue;
    if (active_[i] == kPinned) {
      if (pins_cap(i)) continue;
      active_[i] = kStuck;
    }
    if (reaction_n(i, pos).dot(R * outward_normal(anchor_[i])) < 0.0) release(i);
  }
  // Activate the free nodes inside the tool: they stick to its surface where they touched it.
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (active_[i] != kFree) continue;
    const Local where = locate(tool, R, pos[static_cast<std::size_t>(nodes_[i])]);
    if (where.depth_m <= 0.0) continue;
    Eigen::Vector3d anchor = where.surface;
    const bool closes_cap = completes_cap(i);
    if (closes_cap && !keep_caps_open(i, anchor)) continue;
    anchor_[i] = anchor;
    active_[i] = closes_cap ? kPinned : kStuck;
    ++active_count_;
    changed = true;
  }
  // A surface cap (four surface nodes) with three nodes on the tool and the fourth free just below
  // them would be squeezed flat by the tissue underneath: the fourth is pinned to the tool where it
  // is, kept below the others (keep_caps_open), so the element cannot be flattened.
  for (const auto& cap : caps_) {
    std::size_t free = cap.size();
    int on = 0;
    for (const auto l : cap) {
      if (active_[static_cast<std::size_t>(l)] != kFree) {
        ++on;
      } else {
        free = static_cast<std::size_t>(l);
      }
    }
    if (on != 3) continue;
    Eigen::Vector3d anchor = R.transpose() * (pos[static_cast<std::size_t>(nodes_[free])].cast<double>() - tool.tip_model_m);
    if (std::hypot(anchor.x(), anchor.y()) >= radius_m_ || anchor.z() < -kCapReach_m) continue;
    if (!keep_caps_open(free, anchor)) continue;
    anchor_[free] = anchor;
    active_[free] = kPinned;
    ++active_count_;
    changed = true;
  }
  return changed;
}

bool ToolContact::completes_cap(std::size_t i) const noexcept {
  for (auto s = static_cast<std::size_t>(cap_offset_[i]); s < static_cast<std::size_t>(cap_offset_[i + 1]); ++s) {
    bool others = true;
    for (const auto l : caps_[static_cast<std::size_t>(cap_index_[s])]) {
      others = others && (static_cast<std::size_t>(l) == i || active_[static_cast<std::size_t>(l)] != kFree);
    }
    if (others) return true;
  }
  return false;
}

bool ToolContact::pins_cap(std::size_t i) const noexcept {
  for (auto s = static_cast<std::size_t>(cap_offset_[i]); s < static_cast<std::size_t>(cap_offset_[i + 1]); ++s) {
    bool others = true;
    for (const auto l : caps_[static_cast<std::size_t>(cap_index_[s])]) others = others && active_[static_cast<std::size_t>(l)] != kFree;
    if (others) return true;
  }
  return false;
}

std::span<const fem::NodeTarget> ToolContact::targets(const ToolState& tool) noexcept {
  targets_.clear();
  const Eigen::Matrix3d R = tool_rotation(tool);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (active_[i] == kFree) continue;
    targets_.push_back({nodes_[i], (tool.tip_model_m + R * anchor_[i]).cast<float>(), fem::kAllAxes});
  }
  return targets_;
}

double ToolContact::max_penetration_m(const ToolState& tool, std::span<const Eigen::Vector3f> pos) const noexcept {
  double deepest = 0.0;
  if (pos.empty()) return deepest;
  const Eigen::Matrix3d R = tool_rotation(tool);
  for (const auto n : nodes_) deepest = std::max(deepest, locate(tool, R, pos[static_cast<std::size_t>(n)]).depth_m);
  return deepest;
}

}  // namespace tt::sim
