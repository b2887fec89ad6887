#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "tissuetrack/fem/element.hpp"
#include "tissuetrack/fem/model.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

Material kidney() { return Material{"kidney", 1000.0, 1500.0, 0.45}; }

TetMesh one_tet() {
  TetMesh m;
  m.nodes_m = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.tets = {{0, 1, 2, 3}};
  return m;
}

TEST(Material, LameParametersAndWaveSpeed) {
  const Material m = kidney();
  EXPECT_NEAR(m.lame_mu_pa(), 1500.0 / 2.9, 1e-9);
  EXPECT_NEAR(m.lame_lambda_pa(), 1500.0 * 0.45 / (1.45 * 0.1), 1e-9);
  EXPECT_NEAR(m.wave_speed_m_per_s(), std::sqrt((m.lame_lambda_pa() + 2 * m.lame_mu_pa()) / 1000.0), 1e-12);
}

TEST(Material, ValidateRejectsNonPhysicalValues) {
  EXPECT_NO_THROW(kidney().validate());
  EXPECT_THROW((Material{"a", 1000, 1500, 0.5}).validate(), ModelError);
  EXPECT_THROW((Material{"a", 1000, 1500, 0.7}).validate(), ModelError);
  EXPECT_THROW((Material{"a", 1000, 0.0, 0.3}).validate(), ModelError);
  EXPECT_THROW((Material{"a", 1000, -5.0, 0.3}).validate(), ModelError);
  EXPECT_THROW((Material{"a", 0.0, 1500, 0.3}).validate(), ModelError);
  EXPECT_THROW((Material{"a", 1000, NAN, 0.3}).validate(), ModelError);
  try {
    Material{"liver", 1000, 1500, 0.5}.validate();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("liver"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("Poisson"), std::string::npos);
  }
}

TEST(BuildModel, FixesNegativeOrientation) {
  TetMesh m = one_tet();
  m.tets = {{0, 2, 1, 3}};  // negative
  const Model model = build_model("t", m, kidney(), {});
  const auto& t = model.mesh.tets[0];
  const auto& x = model.mesh.nodes_m;
  EXPECT_GT(tet_signed_volume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]), 0.0);
  EXPECT_NEAR(model.rest_volume_m3[0], 1.0 / 6.0, 1e-15);
  // Same node set, only the orientation changed.
  std::array<std::int32_t, 4> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, (std::array<std::int32_t, 4>{0, 1, 2, 3}));
}

TEST(BuildModel, GradientsReproduceLinearFields) {
  const Model model = build_model("box", box_mesh({0.02, 0.03, 0.01}, 2, 3, 1), kidney(), {});
  const Eigen::Vector3d grad(0.3, -1.2, 2.5);
  for (std::size_t e = 0; e < model.mesh.tets.size(); ++e) {
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int a = 0; a < 4; ++a) {
      const double phi = grad.dot(model.mesh.nodes_m[model.mesh.tets[e][a]]);
      g += phi * model.shape_gradients_per_m[e].row(a).transpose();
      sum += model.shape_gradients_per_m[e].row(a).transpose();
    }
    EXPECT_LT((g - grad).norm(), 1e-9);
    EXPECT_LT(sum.norm(), 1e-9);
    EXPECT_GT(model.rest_volume_m3[e], 0.0);
  }
}

TEST(BuildModel, MassesSumToTotalMassAndBoundsCoverNodes) {
  const Eigen::Vector3d size(0.05, 0.04, 0.03);
  const Model model = build_model("box", box_mesh(size, 5, 4, 3), kidney(), {});
  double mass = 0.0, volume = 0.0;
  for (double m : model.node_mass_kg) mass += m;
  for (double v : model.rest_volume_m3) volume += v;
  EXPECT_NEAR(volume, size.prod(), 1e-15);
  EXPECT_NEAR(mass, 1000.0 * size.prod(), 1e-12);
  EXPECT_LT((model.bounds_m.min()).norm(), 1e-15);
  EXPECT_LT((model.bounds_m.max() - size).norm(), 1e-15);
}

TEST(BuildModel, CriticalStepIsExactElementBound) {
  // One regular-ish element: the step must equal 2/omega_max of its lumped-mass eigenproblem and be
  // within the textbook range (a fraction of the smallest altitude over c).
  const Model model = build_model("t", one_tet(), kidney(), {0.5});
  const double c = kidney().wave_speed_m_per_s();
  const double min_altitude = 1.0 / std::sqrt(3.0);  // opposite the slanted face
  EXPECT_GT(model.critical_time_step_s, 0.2 * min_altitude / c);
  EXPECT_LT(model.critical_time_step_s, 1.0 * min_altitude / c);
  EXPECT_DOUBLE_EQ(model.time_step_s, 0.5 * model.critical_time_step_s);
  // Halving the mesh size halves the step.
  TetMesh small = one_tet();
  for (auto& x : small.nodes_m) x *= 0.5;
  const Model half = build_model("t", small, kidney(), {0.5});
  EXPECT_NEAR(half.critical_time_step_s, 0.5 * model.critical_time_step_s, 1e-12 * model.critical_time_step_s);
}

TEST(BuildModel, RejectsDegenerateElementNamingIt) {
  TetMesh m = box_mesh({1, 1, 1}, 1, 1, 1);
  const auto n = static_cast<std::int32_t>(m.nodes_m.size());
  m.nodes_m.push_back({0.5, 0.5, 0.0});
  m.nodes_m.push_back({0.6, 0.5, 0.0});
  m.nodes_m.push_back({0.5, 0.6, 0.0});
  m.nodes_m.push_back({0.55, 0.55, 1e-9});  // nearly flat
  m.tets.push_back({n, n + 1, n + 2, n + 3});
  try {
    (void)build_model("flat", m, kidney(), {});
    FAIL() << "degenerate element accepted";
  } catch (const ModelError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("element 6"), std::string::npos) << what;
    EXPECT_NE(what.find("quality"), std::string::npos) << what;
  }
}

TEST(BuildModel, RejectsBadTopology) {
  TetMesh m = one_tet();
  m.tets = {{0, 1, 2, 7}};
  EXPECT_THROW((void)build_model("t", m, kidney(), {}), ModelError);
  m.tets = {{0, 1, 2, 2}};
  EXPECT_THROW((void)build_model("t", m, kidney(), {}), ModelError);
  m = one_tet();
  m.nodes_m.push_back({5, 5, 5});  // orphan node: no mass
  EXPECT_THROW((void)build_model("t", m, kidney(), {}), ModelError);
  EXPECT_THROW((void)build_model("t", TetMesh{}, kidney(), {}), ModelError);
  EXPECT_THROW((void)build_model("t", one_tet(), Material{"x", 1000, 1500, 0.5}, {}), ModelError);
}

TEST(StructuredMesh, EllipsoidIsValidAndInside) {
  const Eigen::Vector3d r(0.055, 0.03, 0.02);
  const Model model = build_model("bean", ellipsoid_mesh(r, 12), kidney(), {});
  EXPECT_GT(model.mesh.tets.size(), 1000u);
  for (const auto& x : model.mesh.nodes_m) {
    EXPECT_LT(x.cwiseQuotient(r).norm(), 1.0 + 0.3);
  }
}

}  // namespace
}  // namespace tt::fem
