#pragma once
// Structured tetrahedral meshes generated in code, for tests, validation decks and benchmarks.
#include <Eigen/Core>

#include "tissuetrack/fem/model.hpp"

namespace tt::fem {

// A box [0,size] split into nx*ny*nz cells, each cut into 6 tetrahedra sharing the cell diagonal
// (conforming across cells). Nodes are numbered x fastest, then y, then z.
TetMesh box_mesh(const Eigen::Vector3d& size_m, int nx, int ny, int nz);

// An organ-like ellipsoid centred at the origin with the given semi-axes: the cells of an n*n*n grid
// over its bounding box whose centres lie inside (a voxelised, stair-stepped surface; every element
// is well shaped). Nodes are numbered in grid order (x fastest).
TetMesh ellipsoid_mesh(const Eigen::Vector3d& radii_m, int n);

// Index of box-mesh node (i, j, k) for a mesh made with nx, ny cells.
inline int box_node(int i, int j, int k, int nx, int ny) { return i + (nx + 1) * (j + (ny + 1) * k); }

}  // namespace tt::fem
