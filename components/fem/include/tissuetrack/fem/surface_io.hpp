#pragma once
// Closed input surfaces for model preparation: reading (.off, .ply, .stl natively; .poly, .mesh,
// .smesh through TetGen's own loader) and topology checks. Offline only; not real-time safe.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tt::fem {

// A polygonal surface as read from a file. Faces are vertex index loops (>= 3 entries).
struct PolygonSurface {
  std::vector<Eigen::Vector3d> vertices_m;
  std::vector<std::vector<std::int32_t>> faces;
  std::vector<int> face_markers;  // per face boundary marker (0 if the format has none)
};

// Reads a surface file; the format is chosen by extension. Throws ModelError naming the file and,
// for text formats, the line and what was expected (missing, empty, truncated, malformed, indices
// out of range).
PolygonSurface read_surface(const std::filesystem::path& file);

// Requires a closed, oriented 2-manifold: no degenerate faces, every edge shared by exactly two
// faces traversing it in opposite directions, non-zero enclosed volume. `what` names the source
// in messages. Throws ModelError.
void check_closed_manifold(const PolygonSurface& surface, const std::string& what);

// Signed volume enclosed by the surface (divergence theorem on a fan triangulation), m^3.
double enclosed_volume_m3(const PolygonSurface& surface);

// Writes an ASCII .off file (used by tests and tools).
void write_off(const std::filesystem::path& file, const PolygonSurface& surface);

}  // namespace tt::fem
