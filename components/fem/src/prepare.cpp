#include "tissuetrack/fem/prepare.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/surface_io.hpp"

namespace tt::fem {

namespace {
// No tissue surface has a coordinate this far from its origin, in metres (a surface in micrometres
// read as metres has).
constexpr double kMaxCoordinateM = 1e4;
}  // namespace

PrepareOptions load_prepare_options(const std::filesystem::path& config_dir) {
  PrepareOptions o;
  const std::filesystem::path file = config_dir / "prepare.yaml";
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return o;
  tt::config::Section root = tt::config::load_file(file);
  tt::config::Section p = root.section("prepare", true);
  root.finish();
  tt::config::Section mesh = p.section("meshing");
  o.meshing.quality_radius_edge = mesh.in_range("quality_radius_edge", o.meshing.quality_radius_edge, 1.0, 10.0, "");
  o.auto_volume_divisor = mesh.positive("auto_volume_divisor", o.auto_volume_divisor, "");
  o.meshing.preserve_surface = mesh.boolean("preserve_surface", o.meshing.preserve_surface);
  o.meshing.timeout_s = mesh.positive("timeout_s", o.meshing.timeout_s, "s");
  mesh.finish();
  o.time_step_safety = p.in_range("time_step_safety", o.time_step_safety, 0.01, 1.0, "");
  tt::config::Section fixed = p.section("fixed_support");
  o.fixed_plane_tolerance_m = fixed.positive("plane_tolerance_m", o.fixed_plane_tolerance_m, "m");
  fixed.finish();
  tt::config::Section kp = p.section("keypoints");
  o.keypoints.spacing_m = kp.positive("spacing_m", o.keypoints.spacing_m, "m");
  o.keypoints.bbox_margin_m = kp.in_range("bbox_margin_m", o.keypoints.bbox_margin_m, 0.0, 1.0, "m");
  o.keypoints.bbox_faces = static_cast<int>(kp.integer_in_range("bbox_faces", o.keypoints.bbox_faces, 1, 6, ""));
  kp.finish();
  tt::config::Section obb = p.section("obb");
  o.obb.half_width = obb.positive("half_width_fraction", o.obb.half_width, "");
  o.obb.test1_half_height = obb.positive("test1_half_height_fraction", o.obb.test1_half_height, "");
  o.obb.test2_depth = obb.positive("test2_depth_fraction", o.obb.test2_depth, "");
  obb.finish();
  p.finish();
  return o;
}

Model prepare_model(const std::filesystem::path& surface_file, const PrepareOptions& options) {
  return prepare_model(read_surface(surface_file), surface_file.string(), options);
}

Model prepare_model(PolygonSurface surface, const std::string& what, const PrepareOptions& options) {
  if (!(options.unit_m > 0.0) || !std::isfinite(options.unit_m)) {
    throw ModelError(what + ": length unit " + std::to_string(options.unit_m) + " m: expected a positive length");
  }
  if (options.unit_m != 1.0) {
    for (auto& v : surface.vertices_m) v *= options.unit_m;
  }
  // A wild coordinate (1e30) would surface later as a degenerate face: name the vertex instead.
  for (std::size_t i = 0; i < surface.vertices_m.size(); ++i) {
    const Eigen::Vector3d& v = surface.vertices_m[i];
    if (!v.allFinite() || v.cwiseAbs().maxCoeff() > kMaxCoordinateM) {
      std::ostringstream os;
      os << what << ": vertex " << i << " at (" << v.x() << ", " << v.y() << ", " << v.z()
         << ") m is out of range (every coordinate within +-" << kMaxCoordinateM << " m)";
      throw ModelError(os.str());
    }
  }
  check_closed_manifold(surface, what);
  const double enclosed = std::abs(enclosed_volume_m3(surface));

  MeshingOptions meshing = options.meshing;
  if (meshing.max_tet_volume_m3 == 0.0) meshing.max_tet_volume_m3 = enclosed / options.auto_volume_divisor;
  TetgenResult tg = tetrahedralize_surface(surface, meshing, what);

  TetMesh mesh{std::move(tg.nodes_m), std::move(tg.tets)};
  // Boundary faces by marker, kept as node triples across the renumbering.
  std::vector<std::int32_t> old_to_new = reorder_for_locality(mesh);

  BuildOptions build;
  build.time_step_safety = options.time_step_safety;
  const std::string id = options.id.empty() ? std::filesystem::path(what).stem().string() : options.id;
  Model model = build_model(id, std::move(mesh), options.material, build);

  model.surface = extract_surface(model.mesh);
  NodeSet fixed{"fixed", {}};
  if (options.fixed == "plane") {
    fixed = plane_support(model.mesh, options.fixed_plane_tolerance_m, "fixed");
  } else if (options.fixed.rfind("marker:", 0) == 0) {
    int marker = 0;
    try {
      marker = std::stoi(options.fixed.substr(7));
    } catch (const std::exception&) {
      throw ModelError(what + ": fixed support '" + options.fixed + "': expected marker:N with an integer N");
    }
    std::set<std::int32_t> nodes;
    for (std::size_t f = 0; f < tg.boundary_faces.size(); ++f) {
      if (tg.boundary_markers[f] != marker) continue;
      for (auto v : tg.boundary_faces[f]) {
        if (v >= 0 && static_cast<std::size_t>(v) < old_to_new.size()) nodes.insert(old_to_new[static_cast<std::size_t>(v)]);
      }
    }
    if (nodes.empty()) throw ModelError(what + ": fixed support '" + options.fixed + "': no boundary face carries marker " + std::to_string(marker));
    fixed.nodes.assign(nodes.begin(), nodes.end());
  } else if (options.fixed != "none") {
    throw ModelError(what + ": fixed support '" + options.fixed + "': expected plane, none or marker:N");
  }
  if (options.fixed != "none") {
    if (fixed.nodes.size() < 3) throw ModelError(what + ": the fixed support holds only " + std::to_string(fixed.nodes.size()) + " nodes; expected a supporting face");
    model.node_sets.push_back(fixed);
  }
  model.keypoints = select_keypoints(model.mesh, model.surface, fixed.nodes, options.keypoints);
  if (model.keypoints.empty()) throw ModelError(what + ": no keypoints left after filtering; reduce keypoints.spacing_m or bbox_margin_m");
  if (model.bounds_m.isEmpty()) for (const auto& p : model.mesh.nodes_m) model.bounds_m.extend(p);
  model.obb = obb_from_bounds(model.bounds_m, options.obb);
  return model;
}

}  // namespace tt::fem
