#include "tissuetrack/fem/structured_mesh.hpp"

#include <cmath>
#include <stdexcept>

namespace tt::fem {

TetMesh box_mesh(const Eigen::Vector3d& size_m, int nx, int ny, int nz) {
  if (nx < 1 || ny < 1 || nz < 1) throw ModelError("box_mesh: cell counts must be >= 1");
  TetMesh m;
  m.nodes_m.reserve(static_cast<std::size_t>((nx + 1) * (ny + 1) * (nz + 1)));
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j <= ny; ++j) {
      for (int i = 0; i <= nx; ++i) {
        m.nodes_m.emplace_back(size_m.x() * i / nx, size_m.y() * j / ny, size_m.z() * k / nz);
      }
    }
  }
  // Kuhn subdivision: the 6 monotone paths from corner 000 to corner 111 of each cell.
  static constexpr int kPaths[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m.tets.reserve(static_cast<std::size_t>(6 * nx * ny * nz));
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        for (const auto& p : kPaths) {
          int c[3] = {i, j, k};
          std::array<std::int32_t, 4> t{};
          t[0] = box_node(c[0], c[1], c[2], nx, ny);
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            t[s + 1] = box_node(c[0], c[1], c[2], nx, ny);
          }
          m.tets.push_back(t);  // orientation is fixed by build_model
        }
      }
    }
  }
  return m;
}

TetMesh ellipsoid_mesh(const Eigen::Vector3d& radii_m, int n) {
  if (n < 1) throw ModelError("ellipsoid_mesh: n must be >= 1");
  // Voxelise: keep the cells of an n*n*n grid over the bounding box whose centre lies inside.
  const TetMesh grid = box_mesh(2.0 * radii_m, n, n, n);
  std::vector<std::int32_t> remap(grid.nodes_m.size(), -1);
  TetMesh m;
  for (std::size_t c = 0; c < grid.tets.size(); c += 6) {
    // The first tet of each cell runs from corner 000 to corner 111: its midpoint is the centre.
    const Eigen::Vector3d centre =
        0.5 * (grid.nodes_m[grid.tets[c][0]] + grid.nodes_m[grid.tets[c][3]]) - radii_m;
    if (centre.cwiseQuotient(radii_m).squaredNorm() > 1.0) continue;
    for (std::size_t t = c; t < c + 6; ++t) {
      std::array<std::int32_t, 4> tet{};
      for (int a = 0; a < 4; ++a) {
        auto& r = remap[grid.tets[t][a]];
        if (r < 0) {
          r = static_cast<std::int32_t>(m.nodes_m.size());
          m.nodes_m.push_back(grid.nodes_m[grid.tets[t][a]] - radii_m);
        }
        tet[a] = r;
      }
      m.tets.push_back(tet);
    }
  }
  if (m.tets.empty()) throw ModelError("ellipsoid_mesh: no cell lies inside the ellipsoid");
  return m;
}

}  // namespace tt::fem
