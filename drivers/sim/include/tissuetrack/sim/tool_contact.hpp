#pragma once
// Contact of the indenter with the truth mesh's surface, decided from the CURRENT node positions
// (docs/decisions/0305-unilateral-tool-contact.md).
//
// The tool is a flat cylinder whose bottom rim is rounded (edge_radius). A free surface node that
// lies inside the tool (flat face, rounded rim or side wall) is projected onto the nearest tool
// surface and becomes active: it sticks to the tool at that point (tool frame) and moves with it.
// An active node is released when its reaction is tensile, i.e. the tool would have to pull it to
// keep it (no adhesion). So the tissue follows the tool down, and lets go of it on lift-off node by
// node as the tissue's own recovery falls behind the tool. An element with all four nodes on
// the surface is never pressed flat: its fourth node is pinned to the tool below the other three.
//
// Construction allocates; everything else is real-time safe (noexcept, no allocation) and
// deterministic.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/sim/scene.hpp"
#include "tissuetrack/sim/tool_motion.hpp"

namespace tt::sim {

// `t` of the way from `a` to `b` (tip linear, axis normalised linear).
[[nodiscard]] ToolState interpolate(const ToolState& a, const ToolState& b, double t) noexcept;

class ToolContact {
 public:
  ToolContact() = default;
  // `model`: the truth model (surface, element data, material), which must outlive this; nodes of
  // its "fixed" set never touch the tool.
  ToolContact(const fem::Model& model, const ToolSpec& tool);

  // Releases active nodes whose reaction (from `positions_m`, the stepper's current positions) is
  // tensile, then activates free surface nodes inside the tool at pose `tool`. Returns whether the
  // active set changed.
  bool update(const ToolState& tool, std::span<const Eigen::Vector3f> positions_m) noexcept;
  // Targets of the active nodes with the tool at `tool` (their contact points moved with it).
  [[nodiscard]] std::span<const fem::NodeTarget> targets(const ToolState& tool) noexcept;
  [[nodiscard]] std::size_t active_count() const noexcept { return active_count_; }
  // Deepest a surface node lies inside the tool at `tool` (m; 0 when none does). Active nodes
  // count too, as they are at their targets only after the stepper has ramped them in.
  [[nodiscard]] double max_penetration_m(const ToolState& tool, std::span<const Eigen::Vector3f> positions_m) const noexcept;
  // Force the tool applies to surface node `i` (index into surface_nodes()), N, from the elastic
  // forces of its elements at `positions_m` (the model material's law, as the stepper).
  [[nodiscard]] Eigen::Vector3d reaction_n(std::size_t i, std::span<const Eigen::Vector3f> positions_m) const noexcept;
  [[nodiscard]] std::span<const std::int32_t> surface_nodes() const noexcept { return nodes_; }
  [[nodiscard]] bool active(std::size_t i) const noexcept { return active_[i] != 0; }
  void clear() noexcept;

 private:
  struct Local {
    Eigen::Vector3d q;  // tool frame: z along the axis from the tip centre
    double depth_m;     // how far inside the tool (< 0: outside)
    Eigen::Vector3d surface;  // nearest point on the tool surface, tool frame
  };
  [[nodiscard]] Local locate(const ToolState& tool, const Eigen::Matrix3d& R, const Eigen::Vector3f& p) const noexcept;
  [[nodiscard]] Eigen::Vector3d outward_normal(const Eigen::Vector3d& anchor) const noexcept;  // tool frame
  // Lowers `anchor` of node i so that no element with all four nodes on the surface becomes flat
  // with the other active nodes; false when that cannot be done (the node stays free).
  bool keep_caps_open(std::size_t i, Eigen::Vector3d& anchor) const noexcept;
  // Whether node i is the pin of a cap whose four nodes are all active (it is not released then).
  [[nodiscard]] bool pins_cap(std::size_t i) const noexcept;
  // Whether the other three nodes of a cap of node i are active.
  [[nodiscard]] bool completes_cap(std::size_t i) const noexcept;

  double radius_m_ = 0.0;
  double fillet_m_ = 0.0;
  double head_m_ = 0.0;
  double lambda_ = 0.0;
  double mu_ = 0.0;
  fem::Law law_ = fem::Law::kSvk;
  std::vector<std::int32_t> nodes_;              // surface nodes that can touch the tool
  std::vector<std::uint8_t> active_;            // free, stuck to the tool, or pinning a cap
  std::vector<Eigen::Vector3d> anchor_;          // contact point, tool frame
  std::size_t active_count_ = 0;
  std::vector<fem::NodeTarget> targets_;
  // Elements incident to each surface node (CSR), with the node's corner in each.
  std::vector<std::int32_t> incident_offset_;
  std::vector<std::int32_t> incident_element_;
  std::vector<std::int8_t> incident_corner_;
  const fem::Model* model_ = nullptr;  // kept alive by the owner
  // Elements with all four nodes among nodes_ (as local indices), per node (CSR).
  std::vector<std::array<std::int32_t, 4>> caps_;
  std::vector<std::int32_t> cap_offset_;
  std::vector<std::int32_t> cap_index_;
};

}  // namespace tt::sim
