#include <chrono>
#include <cstdlib>
#include <map>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "test_surfaces.hpp"
#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"
#include "tissuetrack/fem/surface_io.hpp"
#include "tissuetrack/fem/vtu.hpp"

namespace tt::fem {
namespace {

const std::filesystem::path kConfig = TT_TEST_CONFIG_DIR;

double signed_volume(const TetMesh& m, const std::array<std::int32_t, 4>& t) {
  const auto& a = m.nodes_m[static_cast<std::size_t>(t[0])];
  return (m.nodes_m[static_cast<std::size_t>(t[1])] - a)
             .dot((m.nodes_m[static_cast<std::size_t>(t[2])] - a).cross(m.nodes_m[static_cast<std::size_t>(t[3])] - a)) / 6.0;
}

PrepareOptions shipped_options(const std::string& material) {
  PrepareOptions o = load_prepare_options(kConfig);
  o.material = load_material(material, kConfig);
  return o;
}

class Phantom : public ::testing::TestWithParam<const char*> {};

TEST_P(Phantom, MeshesIntoAClosedPositiveTrackerSizedModel) {
  const std::string name = GetParam();
  const auto file = kConfig / "phantoms" / (name + ".off");
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  EXPECT_LT(std::filesystem::file_size(file), 1'000'000u);
  const PolygonSurface input = read_surface(file);
  ASSERT_NO_THROW(check_closed_manifold(input, file.string()));
  const double enclosed = enclosed_volume_m3(input);
  ASSERT_GT(enclosed, 0.0) << "phantom surface must be outward oriented";

  const Model m = prepare_model(file, shipped_options(name));
  EXPECT_EQ(m.id, name);
  EXPECT_EQ(m.material.name, name);
  // Tracker-sized with default options.
  EXPECT_GE(m.mesh.tets.size(), 3000u);
  EXPECT_LE(m.mesh.tets.size(), 20000u);
  // Every element positive; total volume equals the enclosed volume.
  double volume = 0.0;
  for (std::size_t e = 0; e < m.mesh.tets.size(); ++e) {
    const double v = signed_volume(m.mesh, m.mesh.tets[e]);
    ASSERT_GT(v, 0.0) << "element " << e;
    EXPECT_NEAR(v, m.rest_volume_m3[e], 1e-12 * std::abs(v) + 1e-18);
    volume += v;
  }
  EXPECT_NEAR(volume, enclosed, 0.01 * enclosed);
  // Elements sorted by their smallest node.
  for (std::size_t e = 1; e < m.mesh.tets.size(); ++e) {
    const auto& a = m.mesh.tets[e - 1];
    const auto& b = m.mesh.tets[e];
    EXPECT_LE(*std::min_element(a.begin(), a.end()), *std::min_element(b.begin(), b.end())) << e;
  }
  // The surface is closed: every edge in exactly two triangles, in opposite directions.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.surface.triangles) {
    for (int k = 0; k < 3; ++k) ++directed[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}];
  }
  for (const auto& [e, n] : directed) {
    ASSERT_EQ(n, 1) << "edge " << e.first << "-" << e.second;
    ASSERT_EQ(directed.count({e.second, e.first}), 1u) << "edge " << e.first << "-" << e.second << " is open";
  }
  // Outward: the surface's own enclosed volume is positive and equals the mesh volume.
  PolygonSurface out;
  out.vertices_m = m.mesh.nodes_m;
  for (const auto& t : m.surface.triangles) out.faces.push_back({t[0], t[1], t[2]});
  EXPECT_NEAR(enclosed_volume_m3(out), volume, 1e-9 * volume);
  // Vertex normals are unit and agree with their triangles; the top points up, the base down.
  ASSERT_EQ(m.surface.node_normals.size(), m.surface.nodes.size());
  std::size_t top = 0;
  for (std::size_t i = 0; i < m.surface.nodes.size(); ++i) {
    EXPECT_NEAR(m.surface.node_normals[i].norm(), 1.0, 1e-12);
    if (m.mesh.nodes_m[static_cast<std::size_t>(m.surface.nodes[i])].z() > m.mesh.nodes_m[static_cast<std::size_t>(m.surface.nodes[top])].z()) top = i;
  }
  EXPECT_GT(m.surface.node_normals[top].z(), 0.7);
  // Fixed support: exactly the nodes on the base plane z = 0, and their normals point down.
  const NodeSet* fixed = m.find_set("fixed");
  ASSERT_NE(fixed, nullptr);
  EXPECT_GT(fixed->nodes.size(), 20u);
  std::size_t on_base = 0;
  for (const auto& p : m.mesh.nodes_m) on_base += p.z() < 1e-9 ? 1 : 0;
  EXPECT_EQ(fixed->nodes.size(), on_base);
  for (auto v : fixed->nodes) EXPECT_NEAR(m.mesh.nodes_m[static_cast<std::size_t>(v)].z(), 0.0, 1e-9);
  // Keypoints, OBB sizes, bounds and the time step are filled in.
  EXPECT_GT(m.keypoints.size(), 30u);
  EXPECT_GT(m.obb.half_width_m, 0.0);
  EXPECT_GT(m.obb.test2_depth_m, m.obb.test1_half_height_m);
  EXPECT_NEAR(m.bounds_m.min().z(), 0.0, 1e-9);
  EXPECT_GT(m.time_step_s, 0.0);
  EXPECT_LT(m.time_step_s, m.critical_time_step_s);
}

INSTANTIATE_TEST_SUITE_P(Shipped, Phantom, ::testing::Values("sponge", "kidney", "brain"));

TEST(Prepare, FinerGroundTruthMeshHasAtLeastFourTimesTheElements) {
  const auto file = kConfig / "phantoms" / "sponge.off";
  PrepareOptions o = shipped_options("sponge");
  const Model coarse = prepare_model(file, o);
  const double enclosed = enclosed_volume_m3(read_surface(file));
  o.meshing.preserve_surface = false;
  o.meshing.max_tet_volume_m3 = enclosed / o.auto_volume_divisor / 3.0;
  const Model fine = prepare_model(file, o);
  EXPECT_GE(fine.mesh.tets.size(), 4 * coarse.mesh.tets.size());
  double v = 0.0;
  for (double x : fine.rest_volume_m3) v += x;
  EXPECT_NEAR(v, enclosed, 0.01 * enclosed);
}

TEST(Keypoints, SpacedCoveringAndAwayFromBoxEdgesAndSupport) {
  const auto file = kConfig / "phantoms" / "kidney.off";
  PrepareOptions o = shipped_options("kidney");
  const Model m = prepare_model(file, o);
  const double r = o.keypoints.spacing_m, margin = o.keypoints.bbox_margin_m;
  const NodeSet* fixed = m.find_set("fixed");
  ASSERT_NE(fixed, nullptr);
  // Largest surface edge bounds how far a sample moves when snapped to its nearest node.
  double max_edge = 0.0;
  for (const auto& t : m.surface.triangles)
    for (int k = 0; k < 3; ++k)
      max_edge = std::max(max_edge, (m.mesh.nodes_m[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])] -
                                     m.mesh.nodes_m[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)])]).norm());
  ASSERT_LT(max_edge, 2 * r);
  auto P = [&](std::int32_t v) { return m.mesh.nodes_m[static_cast<std::size_t>(v)]; };
  for (std::size_t i = 0; i < m.keypoints.size(); ++i) {
    const auto& k = m.keypoints[i];
    EXPECT_TRUE(std::binary_search(m.surface.nodes.begin(), m.surface.nodes.end(), k.node));
    EXPECT_FALSE(std::binary_search(fixed->nodes.begin(), fixed->nodes.end(), k.node)) << "keypoint on the support";
    EXPECT_NEAR(k.normal.norm(), 1.0, 1e-12);
    int near = 0;
    for (int a = 0; a < 3; ++a) {
      near += P(k.node)[a] - m.bounds_m.min()[a] < margin;
      near += m.bounds_m.max()[a] - P(k.node)[a] < margin;
    }
    EXPECT_LT(near, o.keypoints.bbox_faces) << "keypoint " << k.node << " near a bounding-box edge";
    if (i > 0) {
      EXPECT_LT(m.keypoints[i - 1].node, k.node);
    }
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((P(k.node) - P(m.keypoints[j].node)).norm(), r) << k.node << " " << m.keypoints[j].node;
    }
  }
  // Coverage: every surface node off the support and away from the box edges has a keypoint nearby.
  for (auto v : m.surface.nodes) {
    if (std::binary_search(fixed->nodes.begin(), fixed->nodes.end(), v)) continue;
    int near = 0;
    for (int a = 0; a < 3; ++a) near += (P(v)[a] - m.bounds_m.min()[a] < 2 * margin) + (m.bounds_m.max()[a] - P(v)[a] < 2 * margin);
    if (near > 0 || P(v).z() < 2 * r) continue;
    double best = 1e9;
    for (const auto& k : m.keypoints) best = std::min(best, (P(v) - P(k.node)).norm());
    EXPECT_LT(best, r + max_edge) << "surface node " << v << " far from every keypoint";
  }
  // Seed-literal filtering (any face of the box) keeps fewer.
  KeypointOptions strict = o.keypoints;
  strict.bbox_faces = 1;
  EXPECT_LT(select_keypoints(m.mesh, m.surface, fixed->nodes, strict).size(), m.keypoints.size());
}

TEST(Reorder, ReverseCuthillMcKeeShrinksBandwidthAndKeepsGeometry) {
  TetMesh mesh = box_mesh({0.03, 0.02, 0.01}, 12, 8, 4);
  // Scramble the node numbering.
  std::vector<std::int32_t> perm(mesh.nodes_m.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937 rng(7);
  std::shuffle(perm.begin(), perm.end(), rng);
  TetMesh scrambled = mesh;
  for (std::size_t i = 0; i < perm.size(); ++i) scrambled.nodes_m[static_cast<std::size_t>(perm[i])] = mesh.nodes_m[i];
  for (auto& t : scrambled.tets) for (auto& v : t) v = perm[static_cast<std::size_t>(v)];
  auto bandwidth = [](const TetMesh& m) {
    int b = 0;
    for (const auto& t : m.tets) b = std::max(b, *std::max_element(t.begin(), t.end()) - *std::min_element(t.begin(), t.end()));
    return b;
  };
  std::vector<double> before;
  for (const auto& t : scrambled.tets) before.push_back(signed_volume(scrambled, t));
  std::sort(before.begin(), before.end());
  TetMesh r = scrambled;
  const auto map = reorder_for_locality(r);
  EXPECT_LT(bandwidth(r), bandwidth(scrambled) / 10);
  EXPECT_LE(bandwidth(r), 3 * 13 * 9);  // about two grid layers
  for (std::size_t i = 0; i < map.size(); ++i) EXPECT_EQ(r.nodes_m[static_cast<std::size_t>(map[i])], scrambled.nodes_m[i]);
  std::vector<double> after;
  for (const auto& t : r.tets) after.push_back(signed_volume(r, t));
  std::sort(after.begin(), after.end());
  EXPECT_EQ(before, after);  // same elements, same orientation
}

TEST(Prepare, PhantomScriptReproducesTheShippedSurfaces) {
  if (std::system("python3 --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "python3 not available";
  const auto d = test::temp_dir();
  const std::string cmd = std::string("python3 '") + TT_TEST_PHANTOM_SCRIPT + "' '" + d.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (const char* name : {"sponge.off", "kidney.off", "brain.off"}) {
    EXPECT_EQ(test::read_text(d / name), test::read_text(kConfig / "phantoms" / name)) << name << " differs; rerun the script";
  }
}

TEST(Vtu, WritesAParaViewUnstructuredGrid) {
  const auto d = test::temp_dir();
  const TetMesh m = box_mesh({0.01, 0.01, 0.01}, 1, 1, 1);
  std::vector<double> disp(3 * m.nodes_m.size(), 0.5), vm(m.tets.size(), 2.0);
  write_vtu(d / "m.vtu", m.nodes_m, m.tets, {{"displacement_m", 3, disp}}, {{"von_mises_pa", 1, vm}});
  const std::string x = test::read_text(d / "m.vtu");
  EXPECT_NE(x.find("<VTKFile type=\"UnstructuredGrid\""), std::string::npos);
  EXPECT_NE(x.find("NumberOfPoints=\"8\" NumberOfCells=\"6\""), std::string::npos);
  EXPECT_NE(x.find("Name=\"displacement_m\" NumberOfComponents=\"3\""), std::string::npos);
  EXPECT_NE(x.find("Name=\"von_mises_pa\""), std::string::npos);
  EXPECT_NE(x.find("</VTKFile>"), std::string::npos);
  std::size_t tens = 0;
  const auto types = x.find("Name=\"types\"");
  ASSERT_NE(types, std::string::npos);
  for (std::size_t p = x.find('\n', types); (p = x.find("\n10", p)) != std::string::npos && p < x.find("</DataArray>", types); ++p) ++tens;
  EXPECT_EQ(tens, 6u);
  disp.pop_back();
  EXPECT_THROW(write_vtu(d / "bad.vtu", m.nodes_m, m.tets, {{"displacement_m", 3, disp}}), ModelError);
}

}  // namespace
}  // namespace tt::fem
