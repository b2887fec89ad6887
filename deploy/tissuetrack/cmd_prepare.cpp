// tissuetrack prepare: closed surface -> tetrahedral model file (and optionally a .vtu).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/surface_io.hpp"
#include "tissuetrack/fem/vtu.hpp"

namespace tt::app {
namespace {

struct PrepareArgs {
  std::string surface;
  std::string material = "kidney";
  std::string out;
  std::string vtu;
  std::string fixed = "plane";
  std::string id;
  std::string config_dir;
  std::string unit = "m";
  double max_tet_volume_m3 = 0.0;
  double quality = 0.0;
  bool refine_surface = false;
};

// Whether two paths name the same file (or would, once written).
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::exists(b, ec) && std::filesystem::equivalent(a, b, ec)) return true;
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

int run_prepare(const PrepareArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  // Writing the model over the surface it is made from would destroy the input.
  for (const auto& [flag, path] : {std::pair<const char*, const std::string&>{"--out", a.out}, {"--vtu", a.vtu}}) {
    if (!path.empty() && same_file(a.surface, path)) {
      std::fprintf(stderr, "tissuetrack prepare: %s %s is the input surface; refusing to overwrite it\n", flag, path.c_str());
      return kExitUsage;
    }
  }
  if (!a.vtu.empty() && same_file(a.out, a.vtu)) {
    std::fprintf(stderr, "tissuetrack prepare: --out and --vtu name the same file %s\n", a.out.c_str());
    return kExitUsage;
  }
  const std::filesystem::path config = a.config_dir.empty() ? tt::config::default_config_dir() : std::filesystem::path(a.config_dir);
  tt::fem::PrepareOptions o = tt::fem::load_prepare_options(config);
  o.material = tt::fem::load_material(a.material, config);
  o.id = a.id;
  o.unit_m = a.unit == "mm" ? 0.001 : a.unit == "cm" ? 0.01 : 1.0;
  o.fixed = a.fixed;
  if (a.max_tet_volume_m3 > 0.0) o.meshing.max_tet_volume_m3 = a.max_tet_volume_m3;
  if (a.quality > 0.0) o.meshing.quality_radius_edge = a.quality;
  if (a.refine_surface) o.meshing.preserve_surface = false;
  // A surface in the wrong unit (millimetres read as metres) makes a phantom the size of a building:
  // tissue models are millimetres to decimetres across. Said before meshing, which may fail on it.
  tt::fem::PolygonSurface surface = tt::fem::read_surface(a.surface);
  {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const auto& p : surface.vertices_m) {
      if (!p.allFinite()) continue;  // prepare_model names such a vertex
      lo = lo.cwiseMin(p * o.unit_m);
      hi = hi.cwiseMax(p * o.unit_m);
    }
    const double extent_m = surface.vertices_m.empty() ? 0.0 : (hi - lo).maxCoeff();
    if (std::isfinite(extent_m) && (extent_m > 1.0 || extent_m < 0.001)) {
      std::fprintf(stderr,
                   "tissuetrack prepare: WARNING: %s is %.4g m across (--unit %s), implausible for tissue (1 mm to 1 m); "
                   "is the surface in %s? (--unit m | cm | mm)\n",
                   a.surface.c_str(), extent_m, a.unit.c_str(), extent_m > 1.0 ? "millimetres" : "metres");
    }
  }
  const tt::fem::Model m = tt::fem::prepare_model(std::move(surface), a.surface, o);
  tt::fem::save_model(a.out, m);
  if (!a.vtu.empty()) {
    std::vector<double> mass(m.node_mass_kg), fixed(m.mesh.nodes_m.size(), 0.0), key(m.mesh.nodes_m.size(), 0.0);
    if (const auto* s = m.find_set("fixed")) for (auto v : s->nodes) fixed[static_cast<std::size_t>(v)] = 1.0;
    for (const auto& k : m.keypoints) key[static_cast<std::size_t>(k.node)] = 1.0;
    tt::fem::write_vtu(a.vtu, m.mesh.nodes_m, m.mesh.tets,
                       {{"node_mass_kg", 1, mass}, {"fixed", 1, fixed}, {"keypoint", 1, key}},
                       {{"rest_volume_m3", 1, m.rest_volume_m3}});
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double volume = 0.0;
  for (double v : m.rest_volume_m3) volume += v;
  std::printf("model '%s' (%s): %zu nodes, %zu tetrahedra, volume %.4g m^3, %zu surface triangles, %zu keypoints, "
              "%zu fixed nodes\n",
              m.id.c_str(), m.material.name.c_str(), m.mesh.nodes_m.size(), m.mesh.tets.size(), volume,
              m.surface.triangles.size(), m.keypoints.size(), m.find_set("fixed") ? m.find_set("fixed")->nodes.size() : 0u);
  std::printf("time step %.4g s (critical %.4g s x %.2f); written %s in %.2f s\n", m.time_step_s,
              m.critical_time_step_s, m.time_step_safety, a.out.c_str(), secs);
  return kExitOk;
}

}  // namespace

void register_prepare(CLI::App& root, Action& action) {
  auto args = std::make_shared<PrepareArgs>();
  auto* cmd = root.add_subcommand("prepare", "mesh a closed surface into a tissue model file (offline, once per model)");
  cmd->add_option("surface", args->surface, "closed surface: .off, .ply, .stl, .poly, .smesh or .mesh (in --unit, metres by default; z up)")
      ->required();
  cmd->add_option("--material", args->material, "material name from materials.yaml")->capture_default_str();
  cmd->add_option("--out", args->out, "model file to write")->required();
  cmd->add_option("--max-tet-volume", args->max_tet_volume_m3,
                  "largest tetrahedron volume in m^3 (default: enclosed volume / meshing.auto_volume_divisor)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--quality", args->quality, "largest radius-edge ratio (TetGen -q; default from prepare.yaml, 1.3)")
      ->check(CLI::Range(1.0, 10.0));
  cmd->add_flag("--refine-surface", args->refine_surface,
                "let TetGen split surface triangles too (finer ground-truth meshes; default keeps them, -Y)");
  cmd->add_option("--fixed", args->fixed, "fixed support: plane (lowest z), none, or marker:N")->capture_default_str();
  cmd->add_option("--unit", args->unit, "length unit of the surface file: m, cm or mm")
      ->check(CLI::IsMember({"m", "cm", "mm"}))
      ->capture_default_str();
  cmd->add_option("--id", args->id, "model id (default: the surface file's name)");
  cmd->add_option("--vtu", args->vtu, "also write the mesh as a ParaView .vtu");
  cmd->add_option("--config-dir", args->config_dir, "configuration directory (default: the shipped config)");
  cmd->callback([&action, args] { action = [args] { return run_prepare(*args); }; });
}

}  // namespace tt::app
