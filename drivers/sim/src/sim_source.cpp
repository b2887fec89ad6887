#include "tissuetrack/sim/sim_source.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <numbers>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/surface_io.hpp"
#include "tissuetrack/pose/board_cv.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/sim/rasteriser.hpp"
#include "tissuetrack/sim/tool_contact.hpp"
#include "tissuetrack/sim/tool_motion.hpp"
#include "simulation.hpp"

namespace tt::sim {
namespace fs = std::filesystem;
using frame::ReadStatus;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Cylinder side and caps in the tool frame (z from z0 to z1), appended to a mesh.
void add_cylinder(double radius, double z0, double z1, bool bottom_cap, std::vector<Eigen::Vector3f>& v,
                  std::vector<Eigen::Vector3f>& n, std::vector<std::array<std::int32_t, 3>>& t) {
  constexpr int kSeg = 32;
  const auto base = static_cast<std::int32_t>(v.size());
  for (int i = 0; i < kSeg; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kSeg;
    const Eigen::Vector3f radial(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f);
    v.emplace_back(static_cast<float>(radius) * radial + Eigen::Vector3f(0, 0, static_cast<float>(z0)));
    n.push_back(radial);
    v.emplace_back(static_cast<float>(radius) * radial + Eigen::Vector3f(0, 0, static_cast<float>(z1)));
    n.push_back(radial);
  }
  for (int i = 0; i < kSeg; ++i) {
    const std::int32_t a0 = base + 2 * i;
    const std::int32_t a1 = base + 2 * ((i + 1) % kSeg);
    t.push_back({a0, a1, a0 + 1});
    t.push_back({a1, a1 + 1, a0 + 1});
  }
  for (const int cap : {0, 1}) {
    if (cap == 0 && !bottom_cap) continue;
    const double z = cap == 0 ? z0 : z1;
    const Eigen::Vector3f normal(0, 0, cap == 0 ? -1.0f : 1.0f);
    const auto centre = static_cast<std::int32_t>(v.size());
    v.emplace_back(0.0f, 0.0f, static_cast<float>(z));
    n.push_back(normal);
    for (int i = 0; i < kSeg; ++i) {
      const double a = 2.0 * std::numbers::pi * i / kSeg;
      v.emplace_back(static_cast<float>(radius * std::cos(a)), static_cast<float>(radius * std::sin(a)),
                     static_cast<float>(z));
      n.push_back(normal);
    }
    for (int i = 0; i < kSeg; ++i) t.push_back({centre, centre + 1 + i, centre + 1 + (i + 1) % kSeg});
  }
}

// Scales node masses so that every element's critical step (bounded from below through the trace of
// its linear stiffness: omega_e^2 <= 4 (lambda + 4 mu) sum_a |grad N_a|^2 / rho) reaches `target_dt_s`;
// returns the total mass ratio.
double scale_masses_for_time_step(fem::Model& model, double target_dt_s) {
  const fem::Material& mat = model.material;
  const double stiff = 4.0 * (mat.lame_lambda_pa() + 4.0 * mat.lame_mu_pa()) / mat.density_kg_m3;
  std::vector<double> mass(model.node_mass_kg.size(), 0.0);
  double before = 0.0;
  double after = 0.0;
  for (std::size_t e = 0; e < model.mesh.tets.size(); ++e) {
    const double omega2 = stiff * model.shape_gradients_per_m[e].squaredNorm();
    const double dt_e = 2.0 / std::sqrt(omega2);
    const double scale = dt_e < target_dt_s ? (target_dt_s / dt_e) * (target_dt_s / dt_e) : 1.0;
    const double share = mat.density_kg_m3 * model.rest_volume_m3[e] / 4.0;
    for (const auto n : model.mesh.tets[e]) mass[static_cast<std::size_t>(n)] += scale * share;
    before += 4.0 * share;
    after += 4.0 * scale * share;
  }
  model.node_mass_kg = std::move(mass);
  return after / before;
}

// The phantom surface with every triangle split into four at its edge midpoints (same shape, half
// the edge length), written to `out`: the truth mesh keeps this finer surface (TetGen -Y), so its
// surface elements are well shaped and the indenter's footprint covers many nodes.
void write_subdivided_surface(const fs::path& in, const fs::path& out, int levels) {
  fem::PolygonSurface s = fem::read_surface(in);
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> mid;
    const auto midpoint = [&](std::int32_t a, std::int32_t b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const auto v = static_cast<std::int32_t>(s.vertices_m.size());
      s.vertices_m.push_back(0.5 * (s.vertices_m[static_cast<std::size_t>(a)] + s.vertices_m[static_cast<std::size_t>(b)]));
      mid.emplace(key, v);
      return v;
    };
    std::vector<std::vector<std::int32_t>> faces;
    std::vector<int> markers;
    for (std::size_t f = 0; f < s.faces.size(); ++f) {
      const auto& t = s.faces[f];
      if (t.size() != 3) throw fem::ModelError(in.string() + ": face " + std::to_string(f) + " is not a triangle");
      const std::int32_t ab = midpoint(t[0], t[1]);
      const std::int32_t bc = midpoint(t[1], t[2]);
      const std::int32_t ca = midpoint(t[2], t[0]);
      faces.push_back({t[0], ab, ca});
      faces.push_back({ab, t[1], bc});
      faces.push_back({ca, bc, t[2]});
      faces.push_back({ab, bc, ca});
      const int marker = f < s.face_markers.size() ? s.face_markers[f] : 0;
      markers.insert(markers.end(), 4, marker);
    }
    s.faces = std::move(faces);
    s.face_markers = std::move(markers);
  }
  fem::write_off(out, s);
}

// Removes the surface caps of the truth mesh: elements whose four nodes all lie on the surface and
// two of whose faces are boundary faces (TetGen -Y leaves them where the surface bends). Such an
// element is pinched between two surface triangles with no interior node to give it depth, often a
// sliver (V/l^3 ~ 1e-3): a bend of the surface by a fraction of its tiny height inverts it, far from
// the tool as well as under it. Taking it out swaps the diagonal of that surface quad (the body loses
// the sliver's volume, ~1e-11 m^3) and leaves every node in the mesh. A cap is kept when the swapped
// diagonal is already a surface edge (the surface would not stay manifold). Returns how many went.
std::size_t remove_surface_caps(fem::TetMesh& mesh) {
  const double kFlatCapCos = std::cos(60.0 * kDeg);
  using Face = std::array<std::int32_t, 3>;
  using Edge = std::pair<std::int32_t, std::int32_t>;
  constexpr std::array<std::array<int, 3>, 4> kFaces{{{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}}};  // opposite node k
  std::size_t removed = 0;
  for (int pass = 0; pass < 8; ++pass) {
    std::map<Face, int> uses;
    const auto face_of = [&](const std::array<std::int32_t, 4>& t, int k) {
      Face f{t[static_cast<std::size_t>(kFaces[static_cast<std::size_t>(k)][0])], t[static_cast<std::size_t>(kFaces[static_cast<std::size_t>(k)][1])],
             t[static_cast<std::size_t>(kFaces[static_cast<std::size_t>(k)][2])]};
      std::sort(f.begin(), f.end());
      return f;
    };
    for (const auto& t : mesh.tets) {
      for (int k = 0; k < 4; ++k) ++uses[face_of(t, k)];
    }
    std::vector<char> on_surface(mesh.nodes_m.size(), 0);
    std::map<Edge, int> surface_edges;
    for (const auto& [f, n] : uses) {
      if (n != 1) continue;
      for (int i = 0; i < 3; ++i) {
        on_surface[static_cast<std::size_t>(f[static_cast<std::size_t>(i)])] = 1;
        ++surface_edges[std::minmax(f[static_cast<std::size_t>(i)], f[static_cast<std::size_t>((i + 1) % 3)])];
      }
    }
    std::vector<char> drop(mesh.tets.size(), 0);
    std::vector<char> touched(mesh.nodes_m.size(), 0);  // one cap per node and pass: the checks stay valid
    std::size_t dropped = 0;
    for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
      const auto& t = mesh.tets[e];
      if (!std::all_of(t.begin(), t.end(), [&](std::int32_t n) { return on_surface[static_cast<std::size_t>(n)] && !touched[static_cast<std::size_t>(n)]; })) continue;
      std::array<int, 2> boundary{};
      int count = 0;
      for (int k = 0; k < 4; ++k) {
        if (uses[face_of(t, k)] == 1) {
          if (count < 2) boundary[static_cast<std::size_t>(count)] = k;
          ++count;
        }
      }
      if (count != 2) continue;
      // Only flat caps, whose two surface triangles are nearly coplanar (a curved patch of skin);
      // not the elements along an edge of a box, which carry its shape.
      const auto outward = [&](int k) {
        const Face f = face_of(t, k);
        const Eigen::Vector3d& a = mesh.nodes_m[static_cast<std::size_t>(f[0])];
        Eigen::Vector3d n = (mesh.nodes_m[static_cast<std::size_t>(f[1])] - a).cross(mesh.nodes_m[static_cast<std::size_t>(f[2])] - a);
        if (n.dot(mesh.nodes_m[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])] - a) > 0.0) n = -n;
        return n.normalized();
      };
      if (outward(boundary[0]).dot(outward(boundary[1])) < kFlatCapCos) continue;
      // The two boundary faces are opposite nodes boundary[0] and boundary[1]; those two nodes span
      // the diagonal that becomes a surface edge.
      const Edge diagonal = std::minmax(t[static_cast<std::size_t>(boundary[0])], t[static_cast<std::size_t>(boundary[1])]);
      if (surface_edges.count(diagonal) != 0) continue;
      drop[e] = 1;
      for (const auto n : t) touched[static_cast<std::size_t>(n)] = 1;
      ++dropped;
    }
    if (dropped == 0) break;
    std::size_t w = 0;
    for (std::size_t e = 0; e < mesh.tets.size(); ++e) {
      if (!drop[e]) mesh.tets[w++] = mesh.tets[e];
    }
    mesh.tets.resize(w);
    removed += dropped;
  }
  return removed;
}

// The truth model rebuilt without its flat surface caps (remove_surface_caps): element data,
// surface and the fixed support recomputed on the same nodes.
fem::Model without_surface_caps(fem::Model model, const fem::PrepareOptions& prep, std::size_t& removed) {
  fem::TetMesh mesh = std::move(model.mesh);
  removed = remove_surface_caps(mesh);
  fem::Model out = fem::build_model(model.id, std::move(mesh), model.material, {.time_step_safety = prep.time_step_safety});
  out.surface = fem::extract_surface(out.mesh);
  out.node_sets.push_back(fem::plane_support(out.mesh, prep.fixed_plane_tolerance_m, "fixed"));
  return out;
}


}  // namespace

recording::PoseStamped to_pose(double stamp, const Eigen::Isometry3d& T) {
  recording::PoseStamped p;
  p.stamp_s = stamp;
  p.translation_m = {T.translation().x(), T.translation().y(), T.translation().z()};
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;  // one sign convention, so files compare byte for byte
  p.quaternion_xyzw = {q.x(), q.y(), q.z(), q.w()};
  return p;
}

Eigen::Isometry3d from_pose(const recording::PoseStamped& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.quaternion_xyzw[3], p.quaternion_xyzw[0], p.quaternion_xyzw[1], p.quaternion_xyzw[2])
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.translation_m[0], p.translation_m[1], p.translation_m[2]);
  return T;
}

Eigen::Isometry3d camera_on_path(const CameraPath& c, double t) {
  const double az = (c.azimuth_deg + c.orbit_deg_per_s * t) * kDeg;
  const double el = c.elevation_deg * kDeg;
  // The board's z points into the sheet, so "above the table" is -z.
  const Eigen::Vector3d pos =
      c.target_board_m + c.distance_m * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), -std::sin(el));
  const Eigen::Vector3d f = (c.target_board_m - pos).normalized();
  const Eigen::Vector3d up(0, 0, -1);
  Eigen::Vector3d x = f.cross(up);
  x = x.norm() < 1e-9 ? Eigen::Vector3d(std::sin(az), -std::cos(az), 0.0) : x.normalized();
  const Eigen::Vector3d y = f.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = f;
  T.translation() = pos;
  return T;
}

ToolMesh tool_mesh(const ToolSpec& tool) {
  ToolMesh m;
  add_cylinder(tool.diameter_m / 2, 0.0, tool.head_length_m, true, m.vertices, m.normals, m.triangles);
  add_cylinder(tool.shaft_diameter_m / 2, tool.head_length_m, tool.length_m(), false, m.vertices, m.normals, m.triangles);
  return m;
}

bool Simulation::settle(const ToolState& from, const ToolState& to) noexcept {
  const bool moved = !(from.tip_model_m == to.tip_model_m && from.axis_model == to.axis_model);
  if (settled && !moved) return true;
  if (settled && contact.active_count() == 0 && contact.max_penetration_m(to, stepper.positions_m()) <= 0.0) return true;
  settled = false;
  // The tool moves through the frame's whole step budget: the slowest the tissue can be led.
  const int move_checks = moved ? std::max(1, max_steps_per_frame / steps_per_check) : 0;
  for (int check = 0, steps = 0; steps < max_steps_per_frame; ++check) {
    const ToolState tool = check < move_checks ? interpolate(from, to, (check + 1.0) / move_checks) : to;
    const bool changed = contact.update(tool, stepper.positions_m());
    if (stepper.set_targets(tool_set, contact.targets(tool)) != fem::TargetStatus::kOk) return false;
    if (!stepper.step_n(steps_per_check)) return false;
    steps += steps_per_check;
    fem_steps += static_cast<std::uint64_t>(steps_per_check);
    const fem::StepStats& st = stepper.stats();
    frame_stats.min_det_f = std::min(frame_stats.min_det_f, st.min_det_f);
    const double speed = total_mass_kg > 0 ? std::sqrt(2.0 * st.kinetic_energy_j / total_mass_kg) : 0.0;
    if (check + 1 >= move_checks && !changed && st.residual <= scene.settle_residual && speed <= scene.settle_speed_m_per_s) {
      settled = true;
      break;
    }
  }
  if (!settled) ++unsettled;
  return true;
}

void Simulation::render(std::uint64_t seed, const Eigen::Isometry3d& T_camera_board, const Eigen::Isometry3d& T_board_tool,
                        frame::RgbdFrame& f) noexcept {
  const Scene& sc = scene;
  auto& m = *this;
  const Eigen::Isometry3f T_ct = (T_camera_board * T_board_tool).cast<float>();
  for (std::size_t i = 0; i < m.tool_vertices.size(); ++i) {
    m.tool_cam[i] = T_ct * m.tool_vertices[i];
    m.tool_normals_cam[i] = T_ct.linear() * m.tool_normals[i];
  }
  m.raster.begin(T_camera_board);
  m.raster.draw({m.tissue_cam, m.tissue_normals_cam, m.surface_triangles, sc.tissue_bgr, 0.15f});
  m.raster.draw({m.tool_cam, m.tool_normals_cam, m.tool_triangles, sc.tool_bgr, 0.6f});

  const auto depth = m.raster.depth_m();
  std::copy(depth.begin(), depth.end(), m.clean_depth.begin());
  std::copy(depth.begin(), depth.end(), f.depth_m.begin());
  apply_depth_noise(sc.noise, seed, static_cast<std::uint64_t>(m.frame_index), sc.intrinsics.width_px,
                    sc.intrinsics.height_px, f.depth_m, m.raster.cos_incidence(), m.scratch);
  const auto bgr = m.raster.bgr();
  std::copy(bgr.begin(), bgr.end(), f.bgr.begin());
  apply_colour_noise(sc.noise, seed, static_cast<std::uint64_t>(m.frame_index), f.bgr);
}

void Simulation::open() {
  Simulation& m = *this;
  m.config_dir = opt.config_dir.empty() ? config::default_config_dir() : opt.config_dir;
  try {
    m.scene = load_scene(opt.scene, m.config_dir);
    m.scene.presses = jittered_presses(m.scene.presses, m.scene.jitter, opt.seed);
    const Scene& sc = m.scene;
    m.T_board_model = sc.board.T_board_model;

    // The tracker-sized model of the same phantom, only to know how many elements the tracker has.
    fem::PrepareOptions prep = fem::load_prepare_options(m.config_dir);
    prep.material = fem::load_material(sc.material, m.config_dir);
    prep.id = sc.name + "-tracker";
    const fem::Model tracker = fem::prepare_model(sc.surface_file, prep);
    m.tracker_elements = tracker.mesh.tets.size();
    double mean_volume = 0.0;
    for (const double v : tracker.rest_volume_m3) mean_volume += v;
    mean_volume /= static_cast<double>(std::max<std::size_t>(1, tracker.rest_volume_m3.size()));

    // The truth mesh: the phantom surface subdivided once (half the edge length), kept as it is,
    // and a volume bound tightened until it has at least truth_refinement x the tracker's elements.
    const double wanted = sc.truth_refinement * static_cast<double>(m.tracker_elements);
    const fs::path fine_surface =
        fs::temp_directory_path() / ("tt_sim_" + std::to_string(::getpid()) + "_" + sc.name + "_surface.off");
    write_subdivided_surface(sc.surface_file, fine_surface, 1);
    fem::PrepareOptions truth_prep = prep;
    truth_prep.id = sc.name + "-truth";
    truth_prep.material.law = sc.truth_law;  // the truth's law (phantom.truth_law), not the tracker's
    truth_prep.meshing.preserve_surface = true;
    truth_prep.meshing.max_tet_volume_m3 = 2.0 * mean_volume;
    for (int attempt = 0;; ++attempt) {
      try {
        m.model = without_surface_caps(fem::prepare_model(fine_surface, truth_prep), truth_prep, m.surface_caps_removed);
      } catch (...) {
        fs::remove(fine_surface);
        throw;
      }
      const auto got = static_cast<double>(m.model.mesh.tets.size());
      if (got >= wanted) break;
      if (attempt == 8) {
        fs::remove(fine_surface);
        throw frame::SourceError(sc.file.string() + ": the truth mesh reached only " + std::to_string(m.model.mesh.tets.size()) +
                                 " elements; " + std::to_string(sc.truth_refinement) + "x the tracker's " +
                                 std::to_string(m.tracker_elements) + " is required");
      }
      // Interior element count grows about inversely with the volume bound.
      truth_prep.meshing.max_tet_volume_m3 /= std::clamp(1.05 * wanted / got, 1.1, 3.0);
    }
    fs::remove(fine_surface);
    m.steps_per_check = std::max(1, sc.fem_steps_per_check);
    m.max_steps_per_frame = std::max(m.steps_per_check, sc.fem_max_steps_per_frame);

    // Surface in compact numbering.
    const fem::Surface& s = m.model.surface;
    m.surface_nodes = s.nodes;
    std::vector<std::int32_t> compact(m.model.mesh.nodes_m.size(), -1);
    for (std::size_t i = 0; i < s.nodes.size(); ++i) compact[static_cast<std::size_t>(s.nodes[i])] = static_cast<std::int32_t>(i);
    for (const auto& t : s.triangles) {
      m.surface_triangles.push_back({compact[static_cast<std::size_t>(t[0])], compact[static_cast<std::size_t>(t[1])],
                                     compact[static_cast<std::size_t>(t[2])]});
    }
    const fem::NodeSet* support = m.model.find_set("fixed");
    for (const auto n : s.nodes) m.surface_rest_m.push_back(m.model.mesh.nodes_m[static_cast<std::size_t>(n)]);
    m.contact = ToolContact(m.model, sc.tool);

    // Selective mass scaling: the elements that would force a smaller time step than the tracker's
    // model uses get heavier nodes (the equilibrium does not depend on mass), so the truth mesh steps
    // at the tracker model's time step.
    m.mass_scaling = scale_masses_for_time_step(m.model, tracker.time_step_s / tracker.time_step_safety);
    // Quasi-static truth (docs/decisions/0303-quasi-static-truth.md): every frame is stepped until
    // the mesh settles on the frame's contact, so physical time and density play no part.
    fem::StepperConfig cfg;
    cfg.threads = std::clamp(opt.fem_threads, 1, 8);
    cfg.time_step_s = tracker.time_step_s;
    cfg.ramp_steps = m.steps_per_check;  // contact targets move between updates, not in jumps
    cfg.sets = {{"support", support != nullptr ? support->nodes.size() : 0}, {"tool", s.nodes.size()}};
    m.stepper.configure(m.model, cfg);
    double total_mass = 0.0;
    for (const double mass : m.model.node_mass_kg) total_mass += mass;
    m.total_mass_kg = total_mass;
    m.support_set = m.stepper.set_index("support");
    m.tool_set = m.stepper.set_index("tool");
    if (support != nullptr) {
      const auto st = m.stepper.fix_at_rest(m.support_set, support->nodes, fem::kAllAxes);
      if (st != fem::TargetStatus::kOk) {
        throw frame::SourceError(sc.file.string() + ": cannot hold the support: " + fem::to_string(st));
      }
    }
    m.motion = ToolMotion(sc, m.surface_rest_m);

    // Rendering resources.
    const pose::BoardTexture tex = pose::render_board_texture(sc.board, 4000.0, 0.012);
    m.raster.configure(sc.intrinsics, tex.image, tex.board_from_texture, sc.table_bgr);
    ToolMesh tm = tool_mesh(sc.tool);
    m.tool_vertices = std::move(tm.vertices);
    m.tool_normals = std::move(tm.normals);
    m.tool_triangles = std::move(tm.triangles);
    m.tool_cam.resize(m.tool_vertices.size());
    m.tool_normals_cam.resize(m.tool_vertices.size());
    m.tissue_cam.resize(m.surface_nodes.size());
    m.tissue_normals_cam.resize(m.surface_nodes.size());
    const auto pixels = static_cast<std::size_t>(sc.intrinsics.width_px) * static_cast<std::size_t>(sc.intrinsics.height_px);
    m.scratch.resize(pixels);
    m.clean_depth.resize(pixels);

    m.info.scene = sc.name;
    m.info.seed = opt.seed;
    m.info.tool_diameter_m = sc.tool.diameter_m;
    m.info.tool_length_m = sc.tool.length_m();
    m.info.surface_vertices = m.surface_nodes.size();
    m.info.triangles = m.surface_triangles;
    m.info.truth_elements = m.model.mesh.tets.size();
    m.info.tracker_elements = m.tracker_elements;
    m.info.mass_scaling = m.mass_scaling;
    m.info.law = fem::to_string(m.model.material.law);
    m.truth.surface_m.resize(m.surface_nodes.size());
    m.truth.camera_pose = recording::PoseStamped{};
    m.truth.stamp_text.reserve(32);
    m.frames = sc.frame_count();
    if (sc.kinematics.enabled) m.T_tool_offset = kinematic_offset(sc.kinematics, opt.seed);
  } catch (const config::ConfigError& e) {
    throw frame::SourceError(e.what());
  } catch (const fem::ModelError& e) {
    throw frame::SourceError(std::string("sim:") + opt.scene + ": " + e.what());
  }
  m.clock = opt.clock != nullptr ? opt.clock : &m.monotonic;
}

void Simulation::start() {
  Simulation& m = *this;
  if (m.frames == 0) throw frame::SourceError("sim:" + opt.scene + ": start() before a successful open()");
  m.started = true;
  m.start_ns = m.clock->now_ns();
}

ReadStatus Simulation::read(frame::RgbdFrame& f) noexcept {
  Simulation& m = *this;
  if (!m.started || m.failed) return ReadStatus::kFailed;
  if (m.frame_index >= m.frames) return ReadStatus::kEndOfStream;
  const Scene& sc = m.scene;
  const auto pixels = m.clean_depth.size();
  if (f.bgr.size() != 3 * pixels || f.depth_m.size() != pixels) {
    m.fail("read(): the frame is not allocated for the camera size");
    return ReadStatus::kFailed;
  }
  const double t = m.frame_index / sc.fps;
  const std::int64_t due = m.start_ns + std::llround(t * 1e9);
  if (opt.live) {
    const std::int64_t now = m.clock->now_ns();
    if (now < due) return ReadStatus::kNotReady;
    if (now - due > 10'000'000) m.late.fetch_add(1, std::memory_order_relaxed);
  }

  // 1. The indenter at this frame's time; the tissue in contact with it follows it
  // (tool_contact.hpp: unilateral, from the current positions).
  const ToolState tool = m.motion.at(t);
  const ToolState previous = m.frame_index == 0 ? tool : m.motion.at((m.frame_index - 1) / sc.fps);
  m.frame_stats = {};
  m.frame_stats.tool_depth_m = tool.depth_m;
  const bool truth_ok = m.settle(previous, tool);
  m.frame_stats.contact_nodes = m.contact.active_count();
  m.frame_stats.settled = m.settled;
  if (!truth_ok) {
    std::lock_guard<std::mutex> lock(m.error_mutex);
    m.failed = true;
    try {
      m.last_error = "FEM ground truth: " + m.stepper.describe_invalid();
    } catch (...) {
    }
    return ReadStatus::kFailed;
  }

  // 2. Truth: the deformed surface, tool pose and force in the board frame, camera pose.
  const std::span<const Eigen::Vector3f> pos = m.stepper.positions_m();
  const Eigen::Isometry3d T_board_camera = m.camera_in_board(t);
  const Eigen::Isometry3d T_camera_board = T_board_camera.inverse();
  const Eigen::Isometry3f T_cm = (T_camera_board * m.T_board_model).cast<float>();
  const Eigen::Isometry3f T_bm = m.T_board_model.cast<float>();
  for (std::size_t i = 0; i < m.surface_nodes.size(); ++i) {
    const Eigen::Vector3f& p = pos[static_cast<std::size_t>(m.surface_nodes[i])];
    const Eigen::Vector3f b = T_bm * p;
    m.truth.surface_m[i] = {b.x(), b.y(), b.z()};
    m.tissue_cam[i] = T_cm * p;
    m.tissue_normals_cam[i].setZero();
  }
  for (const auto& tri : m.surface_triangles) {
    const Eigen::Vector3f n = (m.tissue_cam[static_cast<std::size_t>(tri[1])] - m.tissue_cam[static_cast<std::size_t>(tri[0])])
                                  .cross(m.tissue_cam[static_cast<std::size_t>(tri[2])] - m.tissue_cam[static_cast<std::size_t>(tri[0])]);
    for (const auto v : tri) m.tissue_normals_cam[static_cast<std::size_t>(v)] += n;  // area-weighted
  }
  for (auto& n : m.tissue_normals_cam) n.normalize();
  Eigen::Isometry3d T_model_tool = Eigen::Isometry3d::Identity();
  T_model_tool.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), tool.axis_model).toRotationMatrix();
  T_model_tool.translation() = tool.tip_model_m;
  const Eigen::Isometry3d T_board_tool = m.T_board_model * T_model_tool;
  const double stamp = opt.start_stamp_s + t;
  m.truth.stamp_s = stamp;
  char stamp_text[32];
  std::snprintf(stamp_text, sizeof stamp_text, "%.6f", stamp);  // as recording::format_stamp, no allocation
  m.truth.stamp_text.assign(stamp_text);
  m.truth.tool_pose = to_pose(stamp, T_board_tool);
  const Eigen::Vector3d force = m.T_board_model.linear() * m.stepper.reaction_n(m.tool_set);
  m.truth.tool_force_n = {force.x(), force.y(), force.z()};
  *m.truth.camera_pose = to_pose(stamp, T_board_camera);
  f.tool_pose_valid = sc.kinematics.enabled;
  if (sc.kinematics.enabled) {
    const Eigen::Isometry3d T_kin =
        T_board_tool * m.T_tool_offset * kinematic_jitter(sc.kinematics, opt.seed, static_cast<std::uint64_t>(m.frame_index));
    const Eigen::Quaterniond q(T_kin.rotation());
    f.tool_pose = {T_kin.translation().x(), T_kin.translation().y(), T_kin.translation().z(), q.x(), q.y(), q.z(), q.w()};
  }

  if (opt.render) m.render(opt.seed, T_camera_board, T_board_tool, f);
  f.width_px = sc.intrinsics.width_px;
  f.height_px = sc.intrinsics.height_px;
  f.intrinsics = sc.intrinsics;
  f.sequence = static_cast<std::uint64_t>(m.frame_index);
  f.stamp_s = stamp;
  f.capture_time_ns = due;
  ++m.frame_index;
  m.delivered.fetch_add(1, std::memory_order_relaxed);
  return ReadStatus::kFrame;
}

frame::SourceHealth Simulation::health() const noexcept {
  frame::SourceHealth h;
  h.delivered = delivered.load(std::memory_order_relaxed);
  h.late = late.load(std::memory_order_relaxed);
  std::lock_guard<std::mutex> lock(error_mutex);
  std::snprintf(h.last_error, sizeof h.last_error, "%s", last_error.c_str());
  return h;
}

void Simulation::fail(const char* what) noexcept {
  std::lock_guard<std::mutex> lock(error_mutex);
  failed = true;
  try {
    last_error = what;
  } catch (...) {
  }
}

std::optional<recording::ToolGeometry> Simulation::tool_geometry() const {
  if (!scene.kinematics.enabled) return std::nullopt;
  return recording::ToolGeometry{scene.tool.diameter_m, scene.tool.edge_radius_m, scene.tool.head_length_m,
                                 scene.tool.shaft_diameter_m, scene.tool.shaft_length_m};
}

SimSource::SimSource(SimOptions options) : SimulatedCamera("sim:" + options.scene) {
  sim_ = std::make_unique<Simulation>(std::move(options));
}

void SimSource::open() { sim_->open(); }
frame::CameraIntrinsics SimSource::intrinsics() const { return sim_->scene.intrinsics; }
ReadStatus SimSource::read(frame::RgbdFrame& f) noexcept { return sim_->read(f); }
std::uint64_t SimSource::fem_steps() const { return sim_->fem_steps; }
std::uint64_t SimSource::unsettled_frames() const { return sim_->unsettled; }
std::span<const std::array<std::int32_t, 3>> SimSource::surface_triangles() const { return sim_->surface_triangles; }
std::span<const Eigen::Vector3d> SimSource::surface_rest_model_m() const { return sim_->surface_rest_m; }
const Eigen::Isometry3d& SimSource::board_from_model() const { return sim_->T_board_model; }
const SimSource::FrameStats& SimSource::last_frame_stats() const { return sim_->frame_stats; }
std::span<const float> SimSource::clean_depth_m() const { return sim_->clean_depth; }

}  // namespace tt::sim
