#pragma once
// Tetrahedralisation of a closed surface with TetGen (library mode). Offline only.
//
// TetGen 1.5 in library mode reports errors by throwing an int from deep inside the mesher and
// then frees its memory twice while unwinding, which corrupts the heap. It therefore always runs
// in a forked child process: whatever happens there (error, crash, hang) comes back as a
// ModelError naming the file and what TetGen reported. See docs/decisions/0251.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tissuetrack/fem/surface_io.hpp"

namespace tt::fem {

struct MeshingOptions {
  double quality_radius_edge = 1.3;  // TetGen -q: maximum radius-edge ratio
  double max_tet_volume_m3 = 0.0;    // TetGen -a; 0: no volume constraint
  bool preserve_surface = true;      // TetGen -Y: keep the input surface triangles (decision 0252)
  double timeout_s = 300.0;          // the child is killed after this long
};

struct TetgenResult {
  std::vector<Eigen::Vector3d> nodes_m;
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<std::array<std::int32_t, 3>> boundary_faces;  // as TetGen reports them
  std::vector<int> boundary_markers;                        // one per boundary face
  std::string switches;                                     // what TetGen was run with
};

// Meshes `surface` (which should have passed check_closed_manifold). Self-intersections are
// detected first (TetGen -d) and reported with the location of an offending face.
TetgenResult tetrahedralize_surface(const PolygonSurface& surface, const MeshingOptions& options,
                                    const std::string& what);

// Reads a .poly/.smesh/.mesh/.node file with TetGen's loader (in a child process).
PolygonSurface load_plc_with_tetgen(const std::filesystem::path& file, double timeout_s = 60.0);

}  // namespace tt::fem
