#include <cstring>

#include <gtest/gtest.h>

#include "test_surfaces.hpp"
#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

Model small_model() {
  Material mat;
  mat.name = "kidney";
  Model m = build_model("block", box_mesh({0.02, 0.01, 0.01}, 4, 2, 2), mat, BuildOptions{});
  m.surface = extract_surface(m.mesh);
  m.node_sets.push_back(plane_support(m.mesh, 1e-6));
  m.node_sets.push_back({"tool", {1, 2, 3}});
  KeypointOptions k;
  k.spacing_m = 0.004;
  k.bbox_faces = 3;
  m.keypoints = select_keypoints(m.mesh, m.surface, m.node_sets[0].nodes, k);
  m.obb = obb_from_bounds(m.bounds_m, ObbFractions{});
  return m;
}

void expect_refused(const std::filesystem::path& f, const std::string& what) {
  try {
    load_model(f);
    ADD_FAILURE() << "expected " << what;
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(f.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(ModelFile, MaterialLawIsKept) {
  const auto d = test::temp_dir();
  Model m = small_model();
  EXPECT_EQ(m.material.law, Law::kSvk);
  m.material.law = Law::kNeoHookean;
  save_model(d / "nh.ttm", m);
  EXPECT_EQ(load_model(d / "nh.ttm").material.law, Law::kNeoHookean);
}

// `prepare --out DIR`: the message says the path is a directory (it used to end "(Success)"), and
// nothing is left beside it.
TEST(ModelFile, SavingOntoADirectorySaysSoAndLeavesNothingBehind) {
  const auto d = test::temp_dir();
  const auto target = d / "models";
  std::filesystem::create_directories(target);
  try {
    save_model(target, small_model());
    ADD_FAILURE() << "a directory was accepted as the model file";
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(target.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("is a directory"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("Success"), std::string::npos) << msg;
  }
  EXPECT_FALSE(std::filesystem::exists(target.string() + ".partial"));
  EXPECT_TRUE(std::filesystem::is_directory(target));
}

TEST(ModelFile, RoundTripIsBitExact) {
  const auto d = test::temp_dir();
  const Model m = small_model();
  ASSERT_FALSE(m.keypoints.empty());
  save_model(d / "a.ttm", m);
  const Model r = load_model(d / "a.ttm");
  EXPECT_EQ(r.id, m.id);
  EXPECT_EQ(r.material.name, m.material.name);
  EXPECT_EQ(r.material.youngs_modulus_pa, m.material.youngs_modulus_pa);
  EXPECT_EQ(r.material.poisson_ratio, m.material.poisson_ratio);
  EXPECT_EQ(r.material.density_kg_m3, m.material.density_kg_m3);
  EXPECT_EQ(r.mesh.nodes_m, m.mesh.nodes_m);
  EXPECT_EQ(r.mesh.tets, m.mesh.tets);
  ASSERT_EQ(r.shape_gradients_per_m.size(), m.shape_gradients_per_m.size());
  for (std::size_t e = 0; e < m.shape_gradients_per_m.size(); ++e) EXPECT_TRUE((r.shape_gradients_per_m[e].array() == m.shape_gradients_per_m[e].array()).all());
  EXPECT_EQ(r.rest_volume_m3, m.rest_volume_m3);
  EXPECT_EQ(r.node_mass_kg, m.node_mass_kg);
  EXPECT_EQ(r.critical_time_step_s, m.critical_time_step_s);
  EXPECT_EQ(r.time_step_safety, m.time_step_safety);
  EXPECT_EQ(r.time_step_s, m.time_step_s);
  ASSERT_EQ(r.node_sets.size(), 2u);
  EXPECT_EQ(r.node_sets[1].name, "tool");
  EXPECT_EQ(r.node_sets[0].nodes, m.node_sets[0].nodes);
  EXPECT_EQ(r.surface.triangles, m.surface.triangles);
  EXPECT_EQ(r.surface.nodes, m.surface.nodes);
  EXPECT_EQ(r.surface.node_normals, m.surface.node_normals);
  ASSERT_EQ(r.keypoints.size(), m.keypoints.size());
  for (std::size_t i = 0; i < m.keypoints.size(); ++i) {
    EXPECT_EQ(r.keypoints[i].node, m.keypoints[i].node);
    EXPECT_EQ(r.keypoints[i].normal, m.keypoints[i].normal);
  }
  EXPECT_EQ(r.obb.half_width_m, m.obb.half_width_m);
  EXPECT_EQ(r.obb.test1_half_height_m, m.obb.test1_half_height_m);
  EXPECT_EQ(r.obb.test2_depth_m, m.obb.test2_depth_m);
  EXPECT_EQ(r.bounds_m.min(), m.bounds_m.min());
  EXPECT_EQ(r.bounds_m.max(), m.bounds_m.max());
  save_model(d / "b.ttm", r);
  EXPECT_EQ(test::read_text(d / "a.ttm"), test::read_text(d / "b.ttm"));
}

TEST(ModelFileBadInput, EachDamageIsRefusedWithTheFileName) {
  const auto d = test::temp_dir();
  save_model(d / "good.ttm", small_model());
  const std::string good = test::read_text(d / "good.ttm");
  ASSERT_GT(good.size(), 1000u);

  std::string magic = good;
  magic[0] = 'X';
  test::write_text(d / "magic.ttm", magic);
  expect_refused(d / "magic.ttm", "wrong magic");

  std::string version = good;
  const std::uint32_t v2 = kModelFileVersion + 1;
  std::memcpy(version.data() + 8, &v2, 4);
  test::write_text(d / "version.ttm", version);
  expect_refused(d / "version.ttm", "version " + std::to_string(v2));

  test::write_text(d / "trunc.ttm", good.substr(0, good.size() - 100));
  expect_refused(d / "trunc.ttm", "truncated");
  test::write_text(d / "header.ttm", good.substr(0, 20));
  expect_refused(d / "header.ttm", "truncated");
  test::write_text(d / "empty.ttm", "");
  expect_refused(d / "empty.ttm", "truncated");

  std::string flipped = good;
  flipped[good.size() / 2] = static_cast<char>(flipped[good.size() / 2] ^ 0x10);
  test::write_text(d / "sum.ttm", flipped);
  expect_refused(d / "sum.ttm", "checksum");

  test::write_text(d / "long.ttm", good + "x");
  expect_refused(d / "long.ttm", "unexpected bytes");

  expect_refused(d / "missing.ttm", "cannot open");
}

TEST(ModelFileBadInput, UnwritableTargetIsAnError) {
  const auto d = test::temp_dir();
  EXPECT_THROW(save_model(d / "no" / "such" / "dir.ttm", small_model()), ModelError);
}

}  // namespace
}  // namespace tt::fem
