#pragma once
// Boundary data of a tetrahedral mesh: surface extraction, vertex normals, the fixed support,
// keypoints and correspondence box sizes. Offline only; not real-time safe.
#include <cstdint>
#include <vector>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// Faces used by exactly one tetrahedron, oriented outward (away from the tet's fourth node), and
// area-weighted unit vertex normals for every surface node. Throws ModelError if a face is shared
// by more than two tetrahedra.
Surface extract_surface(const TetMesh& mesh);

// Nodes whose z lies within `tolerance_m` of the lowest node: the supporting plane (z up).
NodeSet plane_support(const TetMesh& mesh, double tolerance_m, const std::string& name = "fixed");

struct KeypointOptions {
  double spacing_m = 0.006;      // Poisson-disk spacing of the surface samples
  double bbox_margin_m = 0.003;  // keypoints this close to the bounding box are dropped ...
  int bbox_faces = 2;            // ... when near at least this many of its faces (2: edges, corners)
  std::uint64_t seed = 0x7155u;  // sample generator seed (results are deterministic)
};

// Poisson-disk keypoints: area-uniform surface samples each propose the nearest node of their
// triangle, accepted when at least spacing_m from every accepted one (decision 0253); then
// nodes in `excluded` (e.g. the fixed support) and nodes near the bounding box are dropped.
// Sorted by node index; normals are the surface vertex normals.
std::vector<Keypoint> select_keypoints(const TetMesh& mesh, const Surface& surface,
                                       const std::vector<std::int32_t>& excluded,
                                       const KeypointOptions& options);

// Fractions of the smallest bounding-box extent.
struct ObbFractions {
  double half_width = 0.05;
  double test1_half_height = 0.03;
  double test2_depth = 0.4;
};
ObbSizes obb_from_bounds(const Eigen::AlignedBox3d& bounds_m, const ObbFractions& fractions);

// The node graph: nodes sharing an element, in compressed rows. Node i's neighbours, ascending,
// are neighbours[begin[i] .. begin[i + 1]).
struct NodeNeighbours {
  std::vector<std::int32_t> begin;
  std::vector<std::int32_t> neighbours;
  [[nodiscard]] std::size_t degree(std::size_t node) const { return static_cast<std::size_t>(begin[node + 1] - begin[node]); }
};
NodeNeighbours node_neighbours(const TetMesh& mesh);

// Reverse Cuthill-McKee renumbering of the node graph, then elements sorted by their smallest
// node, for memory locality in the stepper. Keeps the node order inside each element (and so its
// orientation). Returns old->new node index map.
std::vector<std::int32_t> reorder_for_locality(TetMesh& mesh);

}  // namespace tt::fem
