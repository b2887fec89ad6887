#pragma once
// Offline model preparation: closed surface -> TetGen -> reordered tetrahedral mesh -> Model with
// precomputed element data, surface, fixed support, keypoints and OBB sizes.
// Not real-time safe.
#include <filesystem>
#include <string>

#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/tetgen_mesher.hpp"

namespace tt::fem {

struct PrepareOptions {
  std::string id;  // model id; empty: the surface file's stem
  double unit_m = 1.0;  // length of one unit of the surface file in metres (0.001: a surface in millimetres)
  Material material;
  MeshingOptions meshing;
  // When meshing.max_tet_volume_m3 is 0: enclosed volume / auto_volume_divisor (about 2x as many
  // tetrahedra as this divisor; a tracker-sized mesh).
  double auto_volume_divisor = 2500.0;
  double time_step_safety = 0.5;
  // Fixed support: "plane" (nodes on the lowest z within the tolerance), "none", or "marker:N"
  // (nodes on boundary faces carrying marker N in a .poly/.mesh input).
  std::string fixed = "plane";
  double fixed_plane_tolerance_m = 0.0001;
  KeypointOptions keypoints;
  ObbFractions obb;
};

// Reads <config_dir>/prepare.yaml into the non-material fields (missing file: defaults).
PrepareOptions load_prepare_options(const std::filesystem::path& config_dir);

// Throws ModelError naming the surface file for unreadable, open, non-manifold or
// self-intersecting input, and whatever build_model rejects.
Model prepare_model(const std::filesystem::path& surface, const PrepareOptions& options);
// The same for a surface already read (in options.unit_m); `what` is its file: named in errors, its
// stem the id when options.id is empty.
Model prepare_model(PolygonSurface surface, const std::string& what, const PrepareOptions& options);

}  // namespace tt::fem
