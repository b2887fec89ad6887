// ToolContact's node reactions use the truth model's own law: they equal the negated internal
// forces of the reference stepper for SVK and for neo-Hookean, and differ between the laws at a
// large compression.
#include <gtest/gtest.h>

#include <vector>

#include "tissuetrack/fem/boundary.hpp"
#include "tissuetrack/fem/reference_stepper.hpp"
#include "tissuetrack/sim/tool_contact.hpp"

using namespace tt;

namespace {

fem::Model two_tets(fem::Law law) {
  fem::TetMesh mesh;
  mesh.nodes_m = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}, {0.01, 0.01, 0.01}};
  mesh.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  fem::Material mat;
  mat.name = "test";
  mat.youngs_modulus_pa = 1500.0;
  mat.poisson_ratio = 0.45;
  mat.law = law;
  fem::Model m = fem::build_model("two", std::move(mesh), mat, {});
  m.surface = fem::extract_surface(m.mesh);
  return m;
}

// Reactions of all surface nodes with the nodes at rest + u.
std::vector<Eigen::Vector3d> reactions(const fem::Model& m, const std::vector<Eigen::Vector3d>& u) {
  sim::ToolSpec tool;
  sim::ToolContact contact(m, tool);
  std::vector<Eigen::Vector3f> pos;
  for (std::size_t i = 0; i < u.size(); ++i) pos.push_back((m.mesh.nodes_m[i] + u[i]).cast<float>());
  std::vector<Eigen::Vector3d> out(m.mesh.nodes_m.size(), Eigen::Vector3d::Zero());
  const auto nodes = contact.surface_nodes();
  for (std::size_t i = 0; i < nodes.size(); ++i) out[static_cast<std::size_t>(nodes[i])] = contact.reaction_n(i, pos);
  return out;
}

}  // namespace

TEST(ToolContact, ReactionsFollowTheModelsLaw) {
  // Top node pressed down by 40 % of the height, a little sideways.
  std::vector<Eigen::Vector3d> u(5, Eigen::Vector3d::Zero());
  u[3] = {0.0005, 0.0, -0.004};
  u[4] = {0.0, 0.0, -0.004};
  std::vector<Eigen::Vector3d> by_law[2];
  for (const fem::Law law : {fem::Law::kSvk, fem::Law::kNeoHookean}) {
    const fem::Model m = two_tets(law);
    ASSERT_EQ(m.surface.nodes.size(), 5u);
    fem::ReferenceStepper<double> ref(m, m.time_step_s, 0.0);
    std::vector<Eigen::Vector3d> f;
    ref.internal_forces(u, f);
    const auto r = reactions(m, u);
    double scale = 0.0;
    for (const auto& v : f) scale = std::max(scale, v.norm());
    ASSERT_GT(scale, 0.0);
    for (std::size_t n = 0; n < 5; ++n) {
      // Positions are float in the contact: agreement to float precision of the strain.
      EXPECT_LT((r[n] + f[n]).norm(), 1e-4 * scale) << fem::to_string(law) << " node " << n;
    }
    by_law[law == fem::Law::kSvk ? 0 : 1] = r;
  }
  EXPECT_GT((by_law[0][3] - by_law[1][3]).norm(), 0.05 * by_law[1][3].norm()) << "the laws differ at 40 % compression";
}
