// Quasi-static relaxation (decision 0204): the fictitious masses bound the spectrum, the relaxed
// state is the static equilibrium the physical dynamics settle to, the error bound does not
// undershoot, large stretch and compression stay stable, warm starts are cheap, bad set-ups are
// refused with the reason.
#include "tissuetrack/fem/relaxation.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "../src/stiffness.hpp"
#include "tissuetrack/fem/modes.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

const Material kKidney{"kidney", 1000.0, 1500.0, 0.45};

std::vector<std::int32_t> nodes_where(const Model& m, auto pred) {
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    if (pred(m.mesh.nodes_m[i])) out.push_back(static_cast<std::int32_t>(i));
  }
  return out;
}

// A 30 mm block, base held, a 12 mm square of the top pressed in z.
struct Block {
  Model model = build_model("block", box_mesh({0.03, 0.03, 0.03}, 6, 6, 6), kKidney, {});
  std::vector<std::int32_t> bottom, tool, top;
  Block() {
    bottom = nodes_where(model, [](const Eigen::Vector3d& x) { return x.z() < 1e-9; });
    top = nodes_where(model, [](const Eigen::Vector3d& x) { return x.z() > 0.03 - 1e-9; });
    tool = nodes_where(model, [](const Eigen::Vector3d& x) {
      return x.z() > 0.03 - 1e-9 && std::fabs(x.x() - 0.015) < 0.006 && std::fabs(x.y() - 0.015) < 0.006;
    });
  }
  StepperConfig config(Relaxation r, int threads, int ramp, const std::vector<std::int32_t>& driven) const {
    StepperConfig cfg;
    cfg.threads = threads;
    cfg.relaxation = r;
    cfg.ramp_steps = ramp;
    cfg.quasi_static.held_nodes = bottom;
    cfg.sets = {{"support", bottom.size()}, {"tool", driven.size()}};
    return cfg;
  }
  void drive(Stepper& s, const std::vector<std::int32_t>& nodes, double dz_m) const {
    ASSERT_EQ(s.fix_at_rest(0, bottom, kAllAxes), TargetStatus::kOk);
    std::vector<NodeTarget> t;
    for (auto n : nodes) t.push_back({n, (model.mesh.nodes_m[n] + Eigen::Vector3d(0, 0, dz_m)).cast<float>(), kAxisZ});
    ASSERT_EQ(s.set_targets(1, t), TargetStatus::kOk);
  }
};

// Steps in chunks until settled to `tolerance_m` (residual 1e-4), at most `cap` steps; the steps taken.
std::int64_t settle(Stepper& s, double tolerance_m, std::int64_t cap) {
  const std::int64_t start = s.stats().step;
  while (s.stats().step - start < cap) {
    if (!s.step_n(10)) return -1;
    if (s.stats().settled(tolerance_m, 1e-4, 1e-12)) return s.stats().step - start;
  }
  return -1;
}

float max_difference(std::span<const Eigen::Vector3f> a, std::span<const Eigen::Vector3f> b) {
  float d = 0.0f;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

TEST(GershgorinMasses, BoundTheSpectrumAtTheStabilityLimit) {
  const Model m = build_model("box", box_mesh({0.02, 0.01, 0.015}, 4, 3, 3), kKidney, {});
  const double dt = 1e-4;
  const std::vector<double> mass = gershgorin_masses(m, dt, 1.0);
  const std::size_t n = m.mesh.nodes_m.size();
  std::vector<std::int32_t> dof(3 * n);
  for (std::size_t i = 0; i < dof.size(); ++i) dof[i] = static_cast<std::int32_t>(i);
  const Eigen::MatrixXd K(detail::small_strain_stiffness(m, dof, static_cast<std::int32_t>(3 * n)));
  Eigen::VectorXd inv_sqrt_m(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) inv_sqrt_m[static_cast<Eigen::Index>(i)] = 1.0 / std::sqrt(mass[i / 3]);
  const Eigen::MatrixXd A = inv_sqrt_m.asDiagonal() * K * inv_sqrt_m.asDiagonal();
  const double lambda_max = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  // lambda_max dt^2 / 4 <= 1 is the bound; well below 1 would waste steps.
  EXPECT_LE(lambda_max * dt * dt / 4.0, 1.0 + 1e-9);
  EXPECT_GT(lambda_max * dt * dt / 4.0, 0.3);
  // The safety factor s scales the masses by s^2.
  const std::vector<double> safer = gershgorin_masses(m, dt, 1.5);
  EXPECT_NEAR(safer[7] / mass[7], 2.25, 1e-12);
}

TEST(GershgorinMasses, RefuseWhatCannotBeBounded) {
  Model m = build_model("box", box_mesh({0.01, 0.01, 0.01}, 2, 2, 2), kKidney, {});
  EXPECT_THROW((void)gershgorin_masses(m, 1e-4, 0.9), ModelError);  // s < 1 removes the margin
  EXPECT_THROW((void)gershgorin_masses(m, 0.0, 1.2), ModelError);
  // A node that belongs to no element has no stiffness to bound.
  m.mesh.nodes_m.emplace_back(0.5, 0.5, 0.5);
  m.node_mass_kg.push_back(1e-3);
  const auto lone = std::to_string(m.mesh.nodes_m.size() - 1);
  try {
    (void)gershgorin_masses(m, 1e-4, 1.2);
    FAIL() << "no error for a node in no element";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("node " + lone), std::string::npos) << e.what();
  }
}

TEST(TwoTermDamping, IsTheHeavyBallOptimum) {
  const TwoTermDamping d = optimal_two_term(500.0, 4e-5);  // k = 100
  EXPECT_NEAR(d.rate, 99.0 / 101.0, 1e-12);
  EXPECT_NEAR(d.keep, d.rate * d.rate, 1e-12);
  EXPECT_NEAR(d.gain, 1e4 / (101.0 * 101.0), 1e-12);
  EXPECT_EQ(optimal_two_term(0.0, 4e-5).rate, 0.0);  // no mode: nothing to damp for
}

TEST(QuasiStatic, ReachesTheEquilibriumOfThePhysicalDynamicsInFarFewerSteps) {
  const Block b;
  Stepper dyn, qs;
  dyn.configure(b.model, b.config(Relaxation::kDynamic, 2, 300, b.tool));
  StepperConfig cfg = b.config(Relaxation::kQuasiStatic, 2, 20, b.tool);
  qs.configure(b.model, cfg);
  b.drive(dyn, b.tool, -0.003);
  b.drive(qs, b.tool, -0.003);
  // Dynamic: the residual far down (the bound uses sqrt(keep), not a proven rate there).
  for (int i = 0; i < 4000 && (dyn.stats().step < 400 || dyn.stats().residual > 1e-6); ++i) ASSERT_TRUE(dyn.step_n(25));
  ASSERT_LT(dyn.stats().residual, 1e-6);
  const std::int64_t qs_steps = settle(qs, 1e-7, 20000);
  ASSERT_GT(qs_steps, 0) << qs.describe_invalid();
  EXPECT_LT(qs_steps * 2, dyn.stats().step) << "quasi-static " << qs_steps << " steps, dynamic " << dyn.stats().step;
  const float u_max = static_cast<float>(qs.stats().max_displacement_m);
  EXPECT_GT(u_max, 0.0029f);
  EXPECT_LT(max_difference(qs.displacements_m(), dyn.displacements_m()), 1e-3f * u_max);
  const double f_qs = qs.reaction_n(1).z(), f_dyn = dyn.reaction_n(1).z();
  EXPECT_LT(f_qs, 0.0);
  EXPECT_NEAR(f_qs, f_dyn, 2e-3 * std::fabs(f_dyn));
  EXPECT_EQ(qs.relaxation(), Relaxation::kQuasiStatic);
  EXPECT_GT(qs.slowest_mode_rad_s(), 0.0);
  EXPECT_GT(qs.predicted_rate(), 0.5);
  EXPECT_LT(qs.predicted_rate(), 1.0);
}

// The bound is an estimate from the observed convergence (Joldes et al.), with a factor 2 for the
// critically damped slowest mode: it may fall short of the true error now and then, never by much.
TEST(QuasiStatic, ErrorBoundHoldsTheTrueError) {
  const Block b;
  Stepper ref, s;
  ref.configure(b.model, b.config(Relaxation::kQuasiStatic, 1, 20, b.tool));
  b.drive(ref, b.tool, -0.004);
  ASSERT_GT(settle(ref, 1e-8, 40000), 0);
  ASSERT_TRUE(ref.step_n(500));
  const std::vector<Eigen::Vector3f> u_ref(ref.displacements_m().begin(), ref.displacements_m().end());
  s.configure(b.model, b.config(Relaxation::kQuasiStatic, 1, 20, b.tool));
  b.drive(s, b.tool, -0.004);
  int finite = 0, under = 0;
  double worst_ratio = 0.0;
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(s.step_n(5));
    const double bound = s.stats().error_bound_m;
    if (s.stats().ramping) {
      EXPECT_TRUE(std::isinf(bound));
      continue;
    }
    if (!std::isfinite(bound)) continue;
    ++finite;
    const double truth = max_difference(s.displacements_m(), u_ref);
    EXPECT_LE(truth, 1.25 * bound + 2e-8) << "step " << s.stats().step;
    under += truth > bound + 2e-8 ? 1 : 0;
    worst_ratio = std::max(worst_ratio, truth / bound);
  }
  EXPECT_GT(finite, 150);
  EXPECT_LE(under * 20, finite) << under << " of " << finite << " checks with the true error above the bound";
  EXPECT_GT(worst_ratio, 0.1);  // a bound, but not a useless one
  std::printf("error bound: true error at most %.2f of the bound\n", worst_ratio);
  EXPECT_LT(s.stats().error_bound_m, 1e-6);
  // New targets: the bound for the old ones no longer holds.
  b.drive(s, b.tool, -0.0045);
  EXPECT_TRUE(std::isinf(s.stats().error_bound_m));
  EXPECT_FALSE(s.stats().settled(1.0, 1.0, 0.0));
}

// steps_to_error_bound() says when the next bound comes: after the rest of the ramp and a whole
// block, then every block; stepping one step short of it leaves the bound as it was.
TEST(QuasiStatic, SaysHowManyStepsUntilTheNextErrorBound) {
  const Block b;
  Stepper s;
  StepperConfig cfg = b.config(Relaxation::kQuasiStatic, 1, 40, b.tool);
  cfg.ramp_full_jump_m = 0.004;  // a 0.95 mm jump ramps over ceil(9.5) = 10 steps
  s.configure(b.model, cfg);
  b.drive(s, b.tool, -0.00095);
  const int first = s.steps_to_error_bound();
  EXPECT_EQ(first, 10 - 1 + 16) << "nine ramping steps after the first, then a block";
  ASSERT_TRUE(s.step_n(first - 1));
  EXPECT_TRUE(std::isinf(s.stats().error_bound_m));
  EXPECT_EQ(s.steps_to_error_bound(), 1);
  ASSERT_TRUE(s.step());
  ASSERT_TRUE(std::isfinite(s.stats().error_bound_m)) << "the first bound on the new targets";
  for (int block = 0; block < 3; ++block) {
    const double bound = s.stats().error_bound_m;
    EXPECT_EQ(s.steps_to_error_bound(), 16);
    ASSERT_TRUE(s.step_n(15));
    EXPECT_EQ(s.stats().error_bound_m, bound) << "no new bound inside a block";
    ASSERT_TRUE(s.step());
    EXPECT_NE(s.stats().error_bound_m, bound) << "a new bound at the block's end";
  }
  // New targets start over: a 0.1 mm jump ramps over one step, which is no ramp at all.
  b.drive(s, b.tool, -0.00105);
  EXPECT_EQ(s.steps_to_error_bound(), 16);
}

TEST(QuasiStatic, StaysStableUnderLargeStretchAndStrongCompression) {
  const Block b;
  for (const double dz : {+0.009, -0.0075}) {  // the whole top face: 30% stretch, 25% compression
    Stepper s;
    s.configure(b.model, b.config(Relaxation::kQuasiStatic, 2, 100, b.top));
    b.drive(s, b.top, dz);
    const std::int64_t steps = settle(s, 1e-7, 40000);
    ASSERT_GT(steps, 0) << "dz " << dz << ": " << s.describe_invalid();
    EXPECT_TRUE(s.stats().valid);
    EXPECT_GT(s.stats().min_det_f, 0.0);
    // Equilibrium: what the top face takes, the base gives back.
    const Eigen::Vector3d top = s.reaction_n(1), base = s.reaction_n(0);
    EXPECT_GT(std::fabs(top.z()), 1e-3);
    EXPECT_LT((top + base).norm(), 2e-3 * std::fabs(top.z()));
  }
}

TEST(QuasiStatic, WarmStartSettlesASmallChangeQuickly) {
  const Block b;
  Stepper s;
  s.configure(b.model, b.config(Relaxation::kQuasiStatic, 1, 5, b.tool));
  b.drive(s, b.tool, -0.003);
  const std::int64_t cold = settle(s, 1e-6, 20000);
  ASSERT_GT(cold, 0);
  b.drive(s, b.tool, -0.0031);  // the next frame: 0.1 mm more
  const std::int64_t warm = settle(s, 1e-6, 20000);
  ASSERT_GT(warm, 0);
  // Convergence is linear: the 30x smaller starting error saves ln(30) / (1 - rate) steps.
  EXPECT_LT(warm * 10, cold * 7) << "warm " << warm << ", cold " << cold;
}

TEST(QuasiStatic, MassesMadeLighterNeverAddKineticEnergy) {
  const Block b;
  Stepper s;
  s.configure(b.model, b.config(Relaxation::kQuasiStatic, 1, 20, b.tool));
  b.drive(s, b.tool, -0.003);
  ASSERT_TRUE(s.step_n(10));
  // Every compressed element's nodes 64x heavier, then the press moving on with them.
  EXPECT_EQ(s.stiffen_masses(0.999, 60.0, 64.0), 64.0);
  ASSERT_TRUE(s.step_n(30));
  const double moving = s.stats().kinetic_energy_j;
  ASSERT_GT(moving, 0.0);
  // Back to the configured masses (the tissue decompressed): the nodes keep their velocity. Kept
  // momentum would be 64x the speed and energy, and the state reported unstable.
  EXPECT_EQ(s.stiffen_masses(0.999, 0.0, 64.0), 1.0);
  ASSERT_TRUE(s.step()) << to_string(s.stats().reason);
  EXPECT_LT(s.stats().kinetic_energy_j, moving);
  EXPECT_GT(settle(s, 1e-6, 20000), 0);
}

TEST(QuasiStatic, BitIdenticalForOneAndTwoThreads) {
  const Block b;
  std::vector<Eigen::Vector3f> pos[2];
  StepStats st[2];
  for (int t = 1; t <= 2; ++t) {
    Stepper s;
    s.configure(b.model, b.config(Relaxation::kQuasiStatic, t, 20, b.tool));
    b.drive(s, b.tool, -0.003);
    ASSERT_TRUE(s.step_n(333));
    pos[t - 1].assign(s.positions_m().begin(), s.positions_m().end());
    st[t - 1] = s.stats();
  }
  EXPECT_EQ(0, std::memcmp(pos[0].data(), pos[1].data(), pos[0].size() * sizeof(Eigen::Vector3f)));
  EXPECT_EQ(st[0].error_bound_m, st[1].error_bound_m);
  EXPECT_EQ(st[0].residual, st[1].residual);
}

TEST(QuasiStatic, ConfigureNamesWhatIsMissing) {
  const Block b;
  Stepper s;
  StepperConfig cfg = b.config(Relaxation::kQuasiStatic, 1, 20, b.tool);
  cfg.quasi_static.held_nodes.clear();  // nothing held: no slowest mode to damp for
  try {
    s.configure(b.model, cfg);
    FAIL() << "configured without a slowest mode";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("held_nodes"), std::string::npos) << e.what();
  }
  cfg.quasi_static.omega_min_rad_s = 300.0;  // given explicitly: fine
  EXPECT_NO_THROW(s.configure(b.model, cfg));
  cfg = b.config(Relaxation::kQuasiStatic, 1, 20, b.tool);
  cfg.quasi_static.held_axes = {kAxisZ};  // not one per held node
  EXPECT_THROW(s.configure(b.model, cfg), ModelError);
  cfg = b.config(Relaxation::kQuasiStatic, 1, 20, b.tool);
  cfg.quasi_static.mass_safety = 0.5;
  EXPECT_THROW(s.configure(b.model, cfg), ModelError);
}

}  // namespace
}  // namespace tt::fem
