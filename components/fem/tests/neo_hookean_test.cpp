// The compressible neo-Hookean law (decision 0205): the reference stress against its energy and
// against Saint-Venant-Kirchhoff at small strain, and the stepper's float kernel against the
// reference, including deep compression and inversion.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "homogeneous_cube.hpp"
#include "stepper_forces.hpp"
#include "tissuetrack/fem/reference_stepper.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

using Mat3 = Eigen::Matrix3d;
using Ref = ReferenceStepper<double>;

const Material kKidneyNh{"kidney", 1000.0, 1500.0, 0.45, Law::kNeoHookean};

// W(C) written from the CalculiX/Abaqus form, independently of the stress code:
// C10 (J^-2/3 I1 - 3) + (J - 1)^2 / D1 with J = sqrt(det C).
double energy_of_c(const Material& m, const Mat3& C) {
  const double j = std::sqrt(C.determinant());
  return m.neo_hooke_c10_pa() * (std::pow(j, -2.0 / 3.0) * C.trace() - 3.0) +
         (j - 1.0) * (j - 1.0) / m.neo_hooke_d1_per_pa();
}

Mat3 nh_stress(const Mat3& F, double* w = nullptr) {
  return Ref::second_piola_kirchhoff(Law::kNeoHookean, kKidneyNh.lame_lambda_pa(), kKidneyNh.lame_mu_pa(), F, w);
}

Mat3 svk_stress(const Mat3& F) {
  return Ref::second_piola_kirchhoff(Law::kSvk, kKidneyNh.lame_lambda_pa(), kKidneyNh.lame_mu_pa(), F, nullptr);
}

Mat3 random_matrix(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> d(-scale, scale);
  Mat3 h;
  for (int i = 0; i < 9; ++i) h(i) = d(rng);
  return h;
}

TEST(NeoHookean, StressAndEnergyVanishAtIdentityAndUnderRotation) {
  double w = 1.0;
  EXPECT_LT(nh_stress(Mat3::Identity(), &w).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(std::fabs(w), 1e-12);
  const Mat3 r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_LT(nh_stress(r, &w).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(std::fabs(w), 1e-9);
}

TEST(NeoHookean, MatchesSaintVenantKirchhoffToFirstOrder) {
  // Both laws have the same small-strain constants: S_nh - S_svk = O(|H|^2), so the relative
  // difference falls by 10x when the strain does.
  std::mt19937 rng(7);
  const Mat3 dir = random_matrix(rng, 1.0);
  double previous = 0.0;
  for (const double eps : {1e-2, 1e-3, 1e-4}) {
    const Mat3 F = Mat3::Identity() + eps * dir;
    const Mat3 a = nh_stress(F), b = svk_stress(F);
    const double rel = (a - b).norm() / b.norm();
    EXPECT_LT(rel, 5.0 * eps) << eps;
    if (previous > 0.0) {
      EXPECT_NEAR(previous / rel, 10.0, 2.0) << eps;
    }
    previous = rel;
  }
}

TEST(NeoHookean, StressIsTwiceTheEnergyDerivative) {
  // S_ij = 2 dW/dC_ij on random deformations with stretch, shear and volume change (J 0.5 .. 1.7).
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Mat3 F = Mat3::Identity() + random_matrix(rng, 0.35);
    if (F.determinant() < 0.2) continue;
    double w = 0.0;
    const Mat3 S = nh_stress(F, &w);
    const Mat3 C = F.transpose() * F;
    EXPECT_NEAR(w, energy_of_c(kKidneyNh, C), 1e-9 * std::max(1.0, std::fabs(w)));
    const double h = 1e-6;
    Mat3 fd;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        // A symmetric perturbation of C: e_ij + e_ji off the diagonal (dW = S_ij h), e_ii on it
        // (dW = S_ii h / 2).
        Mat3 d = Mat3::Zero();
        d(i, j) += h;
        if (i != j) d(j, i) += h;
        const double dw = energy_of_c(kKidneyNh, C + d) - energy_of_c(kKidneyNh, C - d);
        fd(i, j) = (i == j ? 2.0 : 1.0) * dw / (2.0 * h);
      }
    }
    EXPECT_LT((fd - S).cwiseAbs().maxCoeff(), 1e-6 * S.cwiseAbs().maxCoeff() + 1e-9) << "trial " << trial << "\n"
                                                                                       << fd << "\n" << S;
  }
}

TEST(NeoHookean, InvertedDeformationGivesNaNInTheReference) {
  Mat3 F = Mat3::Identity();
  F(2, 2) = -0.1;
  double w = 0.0;
  EXPECT_TRUE(std::isnan(nh_stress(F, &w)(0, 0)));
  EXPECT_TRUE(std::isnan(w));
}

Model nh_box(int n = 2, double size = 0.01) {
  return build_model("box", box_mesh({size, size, size}, n, n, n), kKidneyNh, {});
}

void expect_kernel_matches_reference(const Model& m, std::vector<Eigen::Vector3d> u, double tolerance) {
  // The stepper takes targets as float positions and stores u = target - rest in float: give the
  // reference the same displacements, so that only the kernel is compared (at 1e-5 strain the
  // rounding of a 10 mm position is 1% of u).
  for (std::size_t i = 0; i < u.size(); ++i) {
    u[i] = (m.mesh.nodes_m[i] + u[i]).cast<float>().cast<double>() - m.mesh.nodes_m[i].cast<float>().cast<double>();
  }
  const Ref ref(m, m.time_step_s, 0.0);
  std::vector<Eigen::Vector3d> fr;
  const double wr = ref.internal_forces(u, fr);
  double ws = 0.0;
  const auto fs = test::stepper_forces(m, u, 1, &ws);
  double max_f = 0.0, max_err = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    max_f = std::max(max_f, fr[i].cwiseAbs().maxCoeff());
    max_err = std::max(max_err, (fr[i] - fs[i]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(max_f, 1e-6);
  EXPECT_LT(max_err, tolerance * max_f) << "largest force " << max_f << " N";
  EXPECT_NEAR(ws, wr, 1e-3 * wr);
}

TEST(NeoHookeanKernel, ForcesMatchTheReferenceUnderLargeStrain) {
  const Model m = nh_box();
  ASSERT_EQ(m.material.law, Law::kNeoHookean);
  std::vector<Eigen::Vector3d> u(m.mesh.nodes_m.size());
  // A smooth nonlinear field with 20% strains, and a 35% compression with lateral bulge.
  for (std::size_t i = 0; i < u.size(); ++i) {
    const Eigen::Vector3d& x = m.mesh.nodes_m[i];
    u[i] = Eigen::Vector3d(0.15 * x.x() + 0.1 * x.y() * x.z() / 0.01, -0.05 * x.y() + 0.08 * x.x(),
                           0.2 * x.z() * x.x() / 0.01 - 0.03 * x.y());
  }
  expect_kernel_matches_reference(m, u, 1e-5);
  for (std::size_t i = 0; i < u.size(); ++i) {
    const Eigen::Vector3d& x = m.mesh.nodes_m[i];
    u[i] = Eigen::Vector3d(0.12 * x.x() * (1.0 + x.z() / 0.01), 0.1 * x.y(), -0.35 * x.z());
  }
  expect_kernel_matches_reference(m, u, 1e-5);
}

TEST(NeoHookeanKernel, SmallStrainForcesAreAccurateInFloat) {
  // 1e-5 strain: J - 1 and dev(E) are formed without cancelling O(1) terms, so float keeps the
  // same relative accuracy as at large strain.
  const Model m = nh_box();
  std::vector<Eigen::Vector3d> u(m.mesh.nodes_m.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    const Eigen::Vector3d& x = m.mesh.nodes_m[i];
    u[i] = 1e-5 * Eigen::Vector3d(x.x() + 0.3 * x.y(), -0.4 * x.y() + 0.2 * x.z(), 0.5 * x.z() - x.x() * x.y() / 0.01);
  }
  expect_kernel_matches_reference(m, u, 1e-4);
}

TEST(NeoHookeanKernel, RigidRotationGivesNoForce) {
  const Model m = nh_box();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> u(m.mesh.nodes_m.size());
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = r * m.mesh.nodes_m[i] - m.mesh.nodes_m[i] + Eigen::Vector3d(0.01, 0, 0);
  double w = 0.0;
  const auto f = test::stepper_forces(m, u, 1, &w);
  // Scale: the force of a 1% strain on these elements.
  const double scale = kKidneyNh.youngs_modulus_pa * 0.01 * 0.005 * 0.005;
  for (const auto& v : f) EXPECT_LT(v.norm(), 1e-3 * scale);
}

TEST(NeoHookeanKernel, EnergyIsExactlyZeroAtRest) {
  // The energy check has no slack at rest (no work done): float noise in W would trip it.
  const Model m = nh_box();
  StepperConfig cfg;
  cfg.sets = {{"all", m.mesh.nodes_m.size()}};
  Stepper s;
  s.configure(m, cfg);
  std::vector<std::int32_t> all(m.mesh.nodes_m.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int32_t>(i);
  (void)s.fix_at_rest(0, all, kAllAxes);
  ASSERT_TRUE(s.step_n(20)) << s.describe_invalid();
  EXPECT_EQ(s.stats().strain_energy_j, 0.0);
}

TEST(NeoHookeanKernel, InversionIsReportedNotNaN) {
  // One element pushed through its opposite face at once: det F < 0. The stepper must stop with
  // `inverted` naming the element, as with Saint-Venant-Kirchhoff, and publish nothing.
  TetMesh mesh;
  mesh.nodes_m = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}};
  mesh.tets = {{0, 1, 2, 3}};
  for (const Law law : {Law::kSvk, Law::kNeoHookean}) {
    Material mat = kKidneyNh;
    mat.law = law;
    const Model m = build_model("tet", mesh, mat, {});
    StepperConfig cfg;
    cfg.ramp_steps = 0;
    cfg.sets = {{"all", 4}};
    Stepper s;
    s.configure(m, cfg);
    std::vector<NodeTarget> t;
    for (std::int32_t n = 0; n < 4; ++n) {
      Eigen::Vector3f p = m.mesh.nodes_m[n].cast<float>();
      if (n == 3) p.z() = -0.005f;
      t.push_back({n, p, kAllAxes});
    }
    ASSERT_EQ(s.set_targets(0, t), TargetStatus::kOk);
    EXPECT_FALSE(s.step_n(3)) << to_string(law);
    EXPECT_EQ(s.stats().reason, InvalidReason::kInverted) << to_string(law) << ": " << s.describe_invalid();
    EXPECT_EQ(s.stats().reason_element, 0);
    EXPECT_TRUE(s.positions_m().empty());
  }
}

TEST(NeoHookeanKernel, FortyPercentCompressionMatchesTheHomogeneousSolution) {
  // A 10 mm cube on symmetry supports pressed 40% by a frictionless lid, free sides: homogeneous
  // uniaxial stress, so the lid force is P_33 L^2 of the analytic state.
  const double L = 0.01, squeeze = 0.4;
  const Model m = build_model("cube", box_mesh({L, L, L}, 3, 3, 3), kKidneyNh, {});
  Stepper s;
  test::relax_uniaxial_cube(s, m, L, 2, (1.0 - squeeze) * L);
  if (HasFatalFailure()) return;
  // Lateral stretch from S_11 = 0 (bisection), then P_33 = (F S)_33.
  const double l3 = 1.0 - squeeze;
  double lo = 1.0, hi = 2.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    const Mat3 F = Eigen::Vector3d(mid, mid, l3).asDiagonal();
    (nh_stress(F)(0, 0) > 0.0 ? hi : lo) = mid;
  }
  const double lat = 0.5 * (lo + hi);
  const Mat3 F = Eigen::Vector3d(lat, lat, l3).asDiagonal();
  const double expected = (F * nh_stress(F))(2, 2) * L * L;
  const double got = s.reaction_n(1).z();
  std::printf("[ figures  ] neo-Hooke 40%% compression: lid force %.6g N, analytic %.6g N (lateral stretch %.5f), "
              "error %.4f%%\n", got, expected, lat, 100.0 * std::fabs(got / expected - 1.0));
  EXPECT_LT(expected, 0.0);
  EXPECT_NEAR(got, expected, 2e-3 * std::fabs(expected));
  // The stress output of the last step: uniaxial Cauchy stress, so von Mises = |sigma_33| everywhere.
  const Mat3 sigma = F * nh_stress(F) * F.transpose() / F.determinant();
  for (const float vm : s.von_mises_pa()) EXPECT_NEAR(vm, std::fabs(sigma(2, 2)), 2e-3 * std::fabs(sigma(2, 2)));
}

}  // namespace
}  // namespace tt::fem
