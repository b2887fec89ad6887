#include "tissuetrack/fem/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>
#include <span>
#include <unordered_map>

namespace tt::fem {
namespace {

// The four faces of a tetrahedron with the node opposite each.
constexpr int kFaces[4][4] = {{1, 2, 3, 0}, {0, 3, 2, 1}, {0, 1, 3, 2}, {0, 2, 1, 3}};

// Deterministic uniform numbers in [0, 1) (splitmix64; std distributions differ between libraries).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  double uniform() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t s_;
};

// Uniform hash grid over points for radius queries.
class Grid {
 public:
  explicit Grid(double cell) : cell_(cell) {}
  void insert(const Eigen::Vector3d& p, std::int32_t id) { cells_[key(p)].push_back({p, id}); }
  // Any stored point within r (r <= cell)?
  bool any_within(const Eigen::Vector3d& p, double r) const {
    const auto c = coords(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(pack(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == cells_.end()) continue;
          for (const auto& e : it->second) if ((e.p - p).squaredNorm() < r * r) return true;
        }
    return false;
  }

 private:
  struct Entry { Eigen::Vector3d p; std::int32_t id; };
  std::array<std::int64_t, 3> coords(const Eigen::Vector3d& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x() / cell_)), static_cast<std::int64_t>(std::floor(p.y() / cell_)),
            static_cast<std::int64_t>(std::floor(p.z() / cell_))};
  }
  static std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1fffffu; };
    return (u(x) << 42) | (u(y) << 21) | u(z);
  }
  std::uint64_t key(const Eigen::Vector3d& p) const { const auto c = coords(p); return pack(c[0], c[1], c[2]); }
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<Entry>> cells_;
};

}  // namespace

Surface extract_surface(const TetMesh& mesh) {
  // Sorted face -> (count, oriented face of the first user).
  struct Use { int count = 0; std::array<std::int32_t, 3> oriented{}; };
  std::map<std::array<std::int32_t, 3>, Use> faces;
  for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
    const auto& t = mesh.tets[e];
    for (const auto& f : kFaces) {
      std::array<std::int32_t, 3> tri{t[static_cast<std::size_t>(f[0])], t[static_cast<std::size_t>(f[1])], t[static_cast<std::size_t>(f[2])]};
      // Orient away from the opposite node, whatever the tet's own orientation.
      const Eigen::Vector3d& a = mesh.nodes_m[static_cast<std::size_t>(tri[0])];
      const Eigen::Vector3d n = (mesh.nodes_m[static_cast<std::size_t>(tri[1])] - a).cross(mesh.nodes_m[static_cast<std::size_t>(tri[2])] - a);
      if (n.dot(mesh.nodes_m[static_cast<std::size_t>(t[static_cast<std::size_t>(f[3])])] - a) > 0.0) std::swap(tri[1], tri[2]);
      auto key = tri;
      std::sort(key.begin(), key.end());
      Use& u = faces[key];
      if (++u.count == 1) u.oriented = tri;
      if (u.count > 2) {
        throw ModelError("tetrahedral mesh: face (" + std::to_string(key[0]) + ", " + std::to_string(key[1]) + ", " +
                         std::to_string(key[2]) + ") is shared by more than two tetrahedra (element " + std::to_string(e) + ")");
      }
    }
  }
  Surface s;
  for (const auto& [key, u] : faces) if (u.count == 1) s.triangles.push_back(u.oriented);
  std::vector<Eigen::Vector3d> normal(mesh.nodes_m.size(), Eigen::Vector3d::Zero());
  std::vector<char> on(mesh.nodes_m.size(), 0);
  for (const auto& tri : s.triangles) {
    const Eigen::Vector3d& a = mesh.nodes_m[static_cast<std::size_t>(tri[0])];
    // |cross| is twice the area: area weighting for free.
    const Eigen::Vector3d n = (mesh.nodes_m[static_cast<std::size_t>(tri[1])] - a).cross(mesh.nodes_m[static_cast<std::size_t>(tri[2])] - a);
    for (auto v : tri) { normal[static_cast<std::size_t>(v)] += n; on[static_cast<std::size_t>(v)] = 1; }
  }
  for (std::size_t v = 0; v < on.size(); ++v) {
    if (!on[v]) continue;
    s.nodes.push_back(static_cast<std::int32_t>(v));
    const double len = normal[v].norm();
    s.node_normals.push_back(len > 0.0 ? Eigen::Vector3d(normal[v] / len) : Eigen::Vector3d::UnitZ());
  }
  return s;
}

NodeSet plane_support(const TetMesh& mesh, double tolerance_m, const std::string& name) {
  NodeSet set{name, {}};
  if (mesh.nodes_m.empty()) return set;
  double zmin = mesh.nodes_m[0].z();
  for (const auto& p : mesh.nodes_m) zmin = std::min(zmin, p.z());
  for (std::size_t i = 0; i < mesh.nodes_m.size(); ++i) {
    if (mesh.nodes_m[i].z() <= zmin + tolerance_m) set.nodes.push_back(static_cast<std::int32_t>(i));
  }
  return set;
}

std::vector<Keypoint> select_keypoints(const TetMesh& mesh, const Surface& surface,
                                       const std::vector<std::int32_t>& excluded,
                                       const KeypointOptions& options) {
  std::vector<Keypoint> out;
  if (surface.triangles.empty() || !(options.spacing_m > 0.0)) return out;
  // Cumulative triangle areas for area-uniform sampling.
  std::vector<double> cumulative;
  cumulative.reserve(surface.triangles.size());
  double area = 0.0;
  auto P = [&](std::int32_t v) -> const Eigen::Vector3d& { return mesh.nodes_m[static_cast<std::size_t>(v)]; };
  for (const auto& t : surface.triangles) {
    area += 0.5 * (P(t[1]) - P(t[0])).cross(P(t[2]) - P(t[0])).norm();
    cumulative.push_back(area);
  }
  const double r = options.spacing_m;
  const auto candidates = static_cast<std::size_t>(std::min(8.0e6, std::ceil(60.0 * area / (r * r)) + 16.0));
  // Dart throwing in node space: each area-uniform sample proposes the nearest node of the
  // triangle it falls in, accepted if no accepted node lies within the spacing. Keypoints are thus
  // exactly `spacing` apart at least, and uniform over the area whatever the node density.
  Rng rng(options.seed);
  Grid accepted(r);
  std::vector<char> taken(mesh.nodes_m.size(), 0);
  std::vector<std::int32_t> chosen;
  for (std::size_t i = 0; i < candidates; ++i) {
    const double pick = rng.uniform() * area;
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), pick);
    const auto& t = surface.triangles[std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()), surface.triangles.size() - 1)];
    double u = rng.uniform(), w = rng.uniform();
    if (u + w > 1.0) { u = 1.0 - u; w = 1.0 - w; }
    const Eigen::Vector3d p = P(t[0]) + u * (P(t[1]) - P(t[0])) + w * (P(t[2]) - P(t[0]));
    std::int32_t best = t[0];
    for (auto v : t) if ((P(v) - p).squaredNorm() < (P(best) - p).squaredNorm()) best = v;
    if (taken[static_cast<std::size_t>(best)] || accepted.any_within(P(best), r)) continue;
    taken[static_cast<std::size_t>(best)] = 1;
    accepted.insert(P(best), best);
    chosen.push_back(best);
  }
  // Bounding box of the mesh; nodes near `bbox_faces` or more of its faces are dropped.
  Eigen::AlignedBox3d box;
  for (const auto& p : mesh.nodes_m) box.extend(p);
  std::vector<char> skip(mesh.nodes_m.size(), 0);
  for (auto v : excluded) if (v >= 0 && static_cast<std::size_t>(v) < skip.size()) skip[static_cast<std::size_t>(v)] = 1;
  std::sort(chosen.begin(), chosen.end());
  for (auto v : chosen) {
    if (skip[static_cast<std::size_t>(v)]) continue;
    const Eigen::Vector3d& p = P(v);
    int near = 0;
    for (int k = 0; k < 3; ++k) {
      if (p[k] - box.min()[k] < options.bbox_margin_m) ++near;
      if (box.max()[k] - p[k] < options.bbox_margin_m) ++near;
    }
    if (near >= options.bbox_faces) continue;
    const auto it = std::lower_bound(surface.nodes.begin(), surface.nodes.end(), v);
    out.push_back({v, surface.node_normals[static_cast<std::size_t>(it - surface.nodes.begin())]});
  }
  return out;
}

ObbSizes obb_from_bounds(const Eigen::AlignedBox3d& bounds_m, const ObbFractions& fractions) {
  const double smallest = bounds_m.isEmpty() ? 0.0 : bounds_m.sizes().minCoeff();
  return {fractions.half_width * smallest, fractions.test1_half_height * smallest, fractions.test2_depth * smallest};
}

NodeNeighbours node_neighbours(const TetMesh& mesh) {
  const std::size_t n = mesh.nodes_m.size();
  // Every ordered pair of nodes of each element as one key node * n + neighbour: sorted and made
  // unique, the keys are the rows in order.
  std::vector<std::int64_t> keys;
  keys.reserve(mesh.tets.size() * 12);
  for (const auto& t : mesh.tets) {
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        if (i != j) keys.push_back(static_cast<std::int64_t>(t[static_cast<std::size_t>(i)]) * static_cast<std::int64_t>(n) + t[static_cast<std::size_t>(j)]);
      }
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  NodeNeighbours g;
  g.begin.assign(n + 1, 0);
  g.neighbours.resize(keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    g.neighbours[k] = static_cast<std::int32_t>(keys[k] % static_cast<std::int64_t>(n));
    ++g.begin[static_cast<std::size_t>(keys[k] / static_cast<std::int64_t>(n)) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) g.begin[i + 1] += g.begin[i];
  return g;
}

std::vector<std::int32_t> reorder_for_locality(TetMesh& mesh) {
  const std::size_t n = mesh.nodes_m.size();
  const NodeNeighbours graph = node_neighbours(mesh);
  const auto adj = [&](std::int32_t v) {
    const auto i = static_cast<std::size_t>(v);
    return std::span<const std::int32_t>(graph.neighbours.data() + graph.begin[i], graph.degree(i));
  };
  auto degree = [&](std::int32_t v) { return graph.degree(static_cast<std::size_t>(v)); };
  std::vector<std::int32_t> order;
  order.reserve(n);
  std::vector<char> visited(n, 0);
  std::vector<std::int32_t> level(n, -1);
  auto bfs_last = [&](std::int32_t start) {
    // Breadth-first search; returns the minimum-degree node of the last level (pseudo-peripheral).
    std::fill(level.begin(), level.end(), -1);
    std::queue<std::int32_t> q;
    q.push(start);
    level[static_cast<std::size_t>(start)] = 0;
    std::int32_t last = start;
    while (!q.empty()) {
      const auto v = q.front();
      q.pop();
      const auto lv = level[static_cast<std::size_t>(v)], ll = level[static_cast<std::size_t>(last)];
      if (lv > ll || (lv == ll && degree(v) < degree(last))) last = v;
      for (auto w : adj(v)) {
        if (level[static_cast<std::size_t>(w)] < 0) { level[static_cast<std::size_t>(w)] = lv + 1; q.push(w); }
      }
    }
    return last;
  };
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (visited[seed]) continue;
    std::int32_t start = bfs_last(static_cast<std::int32_t>(seed));
    start = bfs_last(start);
    // Cuthill-McKee from the pseudo-peripheral node, neighbours by increasing degree.
    std::size_t head = order.size();
    order.push_back(start);
    visited[static_cast<std::size_t>(start)] = 1;
    while (head < order.size()) {
      const auto v = order[head++];
      std::vector<std::int32_t> next;
      for (auto w : adj(v)) if (!visited[static_cast<std::size_t>(w)]) next.push_back(w);
      std::stable_sort(next.begin(), next.end(), [&](auto a, auto b) { return degree(a) < degree(b); });
      for (auto w : next) { visited[static_cast<std::size_t>(w)] = 1; order.push_back(w); }
    }
  }
  std::reverse(order.begin(), order.end());
  std::vector<std::int32_t> old_to_new(n);
  for (std::size_t i = 0; i < n; ++i) old_to_new[static_cast<std::size_t>(order[i])] = static_cast<std::int32_t>(i);
  std::vector<Eigen::Vector3d> nodes(n);
  for (std::size_t i = 0; i < n; ++i) nodes[static_cast<std::size_t>(old_to_new[i])] = mesh.nodes_m[i];
  mesh.nodes_m = std::move(nodes);
  for (auto& t : mesh.tets) for (auto& v : t) v = old_to_new[static_cast<std::size_t>(v)];
  std::stable_sort(mesh.tets.begin(), mesh.tets.end(), [](const auto& a, const auto& b) {
    auto sa = a, sb = b;
    std::sort(sa.begin(), sa.end());
    std::sort(sb.begin(), sb.end());
    return sa < sb;
  });
  return old_to_new;
}

}  // namespace tt::fem
