#include "tissuetrack/fem/stepper.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include "stepper_forces.hpp"
#include "tissuetrack/fem/reference_stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

const Material kKidney{"kidney", 1000.0, 1500.0, 0.45};

Model small_box(int n = 2, double size = 0.01) {
  return build_model("box", box_mesh({size, size, size}, n, n, n), kKidney, {});
}

std::vector<std::int32_t> nodes_where(const Model& m, auto pred) {
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    if (pred(m.mesh.nodes_m[i])) out.push_back(static_cast<std::int32_t>(i));
  }
  return out;
}

// A smooth, clearly nonlinear displacement field (20% strains).
Eigen::Vector3d test_field(const Eigen::Vector3d& x) {
  return Eigen::Vector3d(0.15 * x.x() + 0.1 * x.y() * x.z() / 0.01, -0.05 * x.y() + 0.08 * x.x(),
                         0.2 * x.z() * x.x() / 0.01 - 0.03 * x.y());
}

TEST(ReferenceElement, ForcesAreMinusEnergyGradient) {
  const Model m = small_box();
  ReferenceStepper<double> ref(m, m.time_step_s, 0.0);
  std::vector<Eigen::Vector3d> u(m.mesh.nodes_m.size());
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = test_field(m.mesh.nodes_m[i]);
  std::vector<Eigen::Vector3d> f;
  ref.internal_forces(u, f);
  const double h = 1e-7;
  double max_err = 0.0, max_f = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      auto up = u, dn = u;
      up[i][a] += h;
      dn[i][a] -= h;
      const double fd = -(ref.strain_energy(up) - ref.strain_energy(dn)) / (2 * h);
      max_err = std::max(max_err, std::fabs(fd - f[i][a]));
      max_f = std::max(max_f, std::fabs(f[i][a]));
    }
  }
  EXPECT_GT(max_f, 1e-3);
  EXPECT_LT(max_err, 1e-6 * max_f);
}

using test::stepper_forces;

TEST(Stepper, ForcesMatchReferenceImplementation) {
  const Model m = small_box();
  std::vector<Eigen::Vector3d> u(m.mesh.nodes_m.size());
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = test_field(m.mesh.nodes_m[i]);
  ReferenceStepper<double> ref(m, m.time_step_s, 0.0);
  std::vector<Eigen::Vector3d> fr;
  ref.internal_forces(u, fr);
  const auto fs = stepper_forces(m, u, 1);
  double max_f = 0.0, max_err = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    max_f = std::max(max_f, fr[i].cwiseAbs().maxCoeff());
    max_err = std::max(max_err, (fr[i] - fs[i]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(max_f, 1e-3);
  EXPECT_LT(max_err, 1e-5 * max_f);  // float32 against double
}

TEST(Stepper, RigidBodyMotionGivesNoForce) {
  const Model m = small_box();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(1.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> u(m.mesh.nodes_m.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    u[i] = r * m.mesh.nodes_m[i] + Eigen::Vector3d(0.004, -0.002, 0.001) - m.mesh.nodes_m[i];
  }
  // A 10% stretch gives the force scale rigid motion must stay far below.
  std::vector<Eigen::Vector3d> stretch(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) stretch[i] = Eigen::Vector3d(0.1 * m.mesh.nodes_m[i].x(), 0, 0);
  double scale = 0.0, rigid = 0.0;
  for (const auto& f : stepper_forces(m, stretch, 1)) scale = std::max(scale, f.norm());
  for (const auto& f : stepper_forces(m, u, 1)) rigid = std::max(rigid, f.norm());
  EXPECT_GT(scale, 1e-4);
  EXPECT_LT(rigid, 1e-4 * scale);
  ReferenceStepper<double> ref(m, m.time_step_s, 0.0);
  std::vector<Eigen::Vector3d> f;
  EXPECT_LT(std::fabs(ref.internal_forces(u, f)), 1e-15);
  for (const auto& fi : f) EXPECT_LT(fi.norm(), 1e-10 * scale);
}

struct Indent {
  Model model = small_box(6, 0.03);
  std::vector<std::int32_t> bottom, top;
  Indent() {
    bottom = nodes_where(model, [](const Eigen::Vector3d& x) { return x.z() < 1e-9; });
    top = nodes_where(model, [](const Eigen::Vector3d& x) {
      return x.z() > 0.03 - 1e-9 && std::fabs(x.x() - 0.015) < 0.006 && std::fabs(x.y() - 0.015) < 0.006;
    });
  }
  StepperConfig config(int threads, DampingKind kind = DampingKind::kMassProportional) const {
    StepperConfig cfg;
    cfg.threads = threads;
    cfg.ramp_steps = 20;
    cfg.damping.kind = kind;
    cfg.sets = {{"support", bottom.size()}, {"tool", top.size()}};
    return cfg;
  }
  void apply(Stepper& s, float depth_m) const {
    ASSERT_EQ(s.fix_at_rest(s.set_index("support"), bottom, kAllAxes), TargetStatus::kOk);
    std::vector<NodeTarget> t;
    for (auto n : top) t.push_back({n, (model.mesh.nodes_m[n] - Eigen::Vector3d(0, 0, depth_m)).cast<float>(), kAxisZ});
    ASSERT_EQ(s.set_targets(s.set_index("tool"), t), TargetStatus::kOk);
  }
};

TEST(Stepper, BitIdenticalForOneAndTwoThreads) {
  const Indent ind;
  ASSERT_GT(ind.model.mesh.tets.size(), 1000u);  // several element blocks, so the split matters
  std::vector<Eigen::Vector3f> pos[2];
  std::vector<float> vm[2];
  StepStats st[2];
  Eigen::Vector3d reaction[2];
  for (int t = 1; t <= 2; ++t) {
    for (auto kind : {DampingKind::kMassProportional}) {
      Stepper s;
      s.configure(ind.model, ind.config(t, kind));
      ind.apply(s, 0.003f);
      for (int i = 0; i < 30; ++i) ASSERT_TRUE(s.step_n(10));
      pos[t - 1].assign(s.positions_m().begin(), s.positions_m().end());
      vm[t - 1].assign(s.von_mises_pa().begin(), s.von_mises_pa().end());
      st[t - 1] = s.stats();
      reaction[t - 1] = s.reaction_n(s.set_index("tool"));
    }
  }
  ASSERT_EQ(pos[0].size(), pos[1].size());
  EXPECT_EQ(0, std::memcmp(pos[0].data(), pos[1].data(), pos[0].size() * sizeof(Eigen::Vector3f)));
  EXPECT_EQ(0, std::memcmp(vm[0].data(), vm[1].data(), vm[0].size() * sizeof(float)));
  EXPECT_EQ(st[0].strain_energy_j, st[1].strain_energy_j);
  EXPECT_EQ(st[0].kinetic_energy_j, st[1].kinetic_energy_j);
  EXPECT_EQ(st[0].residual, st[1].residual);
  EXPECT_EQ(reaction[0], reaction[1]);
  EXPECT_GT(st[0].strain_energy_j, 0.0);
  EXPECT_LT(reaction[0].z(), 0.0);  // the tool pushes down
}

TEST(Stepper, EachWorkerRunsTheStartHookInItsOwnThreadBeforeItSteps) {
  const Indent ind;
  auto cfg = ind.config(3);
  std::mutex m;
  std::vector<int> workers;
  std::vector<std::thread::id> ids;
  cfg.on_worker_start = [&](int worker) {
    const std::lock_guard<std::mutex> lock(m);
    workers.push_back(worker);
    ids.push_back(std::this_thread::get_id());
  };
  Stepper s;
  s.configure(ind.model, cfg);
  ind.apply(s, 0.001f);
  ASSERT_TRUE(s.step_n(4));  // needs every worker, so each has run the hook
  const std::lock_guard<std::mutex> lock(m);
  std::sort(workers.begin(), workers.end());
  EXPECT_EQ(workers, (std::vector<int>{1, 2}));
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_NE(ids[0], ids[1]);
  for (const auto& id : ids) EXPECT_NE(id, std::this_thread::get_id());
}

TEST(Stepper, RampBlendsTargetsInLinearly) {
  const Indent ind;
  Stepper s;
  auto cfg = ind.config(1);
  cfg.ramp_steps = 10;
  s.configure(ind.model, cfg);
  ind.apply(s, 0.002f);
  const auto n = ind.top.front();
  for (int k = 1; k <= 12; ++k) {
    ASSERT_TRUE(s.step());
    const float expected = -0.002f * static_cast<float>(std::min(k, 10)) / 10.0f;
    EXPECT_NEAR(s.displacements_m()[n].z(), expected, 1e-9f) << "step " << k;
  }
  EXPECT_FLOAT_EQ(s.displacements_m()[n].z(), -0.002f);
}

// With ramp_full_jump_m a set's ramp is as long as its largest jump needs at ramp_full_jump_m /
// ramp_steps per step: a small update of the targets blends in within a few steps, a large one
// over the whole ramp, and a set at rest at once.
TEST(Stepper, RampLengthFollowsTheLargestJump) {
  const Indent ind;
  auto cfg = ind.config(1);
  cfg.ramp_steps = 10;
  cfg.ramp_full_jump_m = 0.002;  // 0.2 mm per step at most
  Stepper s;
  s.configure(ind.model, cfg);
  ind.apply(s, 0.0006f);  // 0.6 mm: three steps
  const auto n = ind.top.front();
  for (int k = 1; k <= 5; ++k) {
    ASSERT_TRUE(s.step());
    EXPECT_NEAR(s.displacements_m()[n].z(), -0.0006f * static_cast<float>(std::min(k, 3)) / 3.0f, 1e-8f) << "step " << k;
    EXPECT_EQ(s.stats().ramping, k < 3) << "step " << k;
  }
  ind.apply(s, 0.0050f);  // 4.4 mm further: more than the full jump, so the whole ramp
  for (int k = 1; k <= 10; ++k) {
    ASSERT_TRUE(s.step());
    EXPECT_NEAR(s.displacements_m()[n].z(), -0.0006f - 0.0044f * static_cast<float>(k) / 10.0f, 1e-8f) << "step " << k;
    EXPECT_EQ(s.stats().ramping, k < 10) << "step " << k;
  }
  ASSERT_TRUE(s.step());
  EXPECT_FALSE(s.stats().ramping);  // the support, set again at rest, never ramped longer

  cfg.ramp_full_jump_m = -0.001;
  Stepper bad;
  EXPECT_THROW(bad.configure(ind.model, cfg), ModelError);
  cfg.ramp_full_jump_m = std::nan("");
  EXPECT_THROW(bad.configure(ind.model, cfg), ModelError);
}

TEST(Stepper, MasksPrescribeOnlyTheirAxesAndZeroIsPrescribed) {
  const Indent ind;
  Stepper s;
  s.configure(ind.model, ind.config(2));
  ind.apply(s, 0.004f);
  ASSERT_TRUE(s.step_n(400));
  for (auto n : ind.bottom) EXPECT_EQ(s.displacements_m()[n], Eigen::Vector3f::Zero());
  float lateral = 0.0f;
  for (auto n : ind.top) {
    EXPECT_FLOAT_EQ(s.displacements_m()[n].z(), -0.004f);
    lateral = std::max(lateral, std::fabs(s.displacements_m()[n].x()));
  }
  EXPECT_GT(lateral, 1e-6f);  // x and y of the tool nodes are free and move

  // Holding x only (prescribed value 0) keeps x at rest while y, z respond.
  const auto free_node = nodes_where(ind.model, [](const Eigen::Vector3d& x) {
    return x.z() > 0.03 - 1e-9 && x.x() > 0.024 && x.x() < 0.026 && x.y() > 0.009 && x.y() < 0.011;
  });
  ASSERT_EQ(free_node.size(), 1u);
  StepperConfig cfg = ind.config(1);
  cfg.sets.push_back({"hold", 1});
  Stepper h;
  h.configure(ind.model, cfg);
  ind.apply(h, 0.004f);
  const NodeTarget hold{free_node[0], ind.model.mesh.nodes_m[free_node[0]].cast<float>(), kAxisX};
  ASSERT_EQ(h.set_targets(h.set_index("hold"), std::span(&hold, 1)), TargetStatus::kOk);
  ASSERT_TRUE(h.step_n(400));
  EXPECT_EQ(h.displacements_m()[free_node[0]].x(), 0.0f);
  EXPECT_GT(std::fabs(h.displacements_m()[free_node[0]].z()), 1e-5f);
  EXPECT_NE(h.reaction_n(h.set_index("hold")).x(), 0.0);
  EXPECT_EQ(h.reaction_n(h.set_index("hold")).z(), 0.0);
}

TEST(Stepper, ReactionsBalanceAtEquilibrium) {
  const Indent ind;
  Stepper s;
  s.configure(ind.model, ind.config(2));
  ind.apply(s, 0.003f);
  for (int i = 0; i < 400 && (s.stats().step < 100 || s.stats().residual > 1e-5); ++i) {
    ASSERT_TRUE(s.step_n(25));
  }
  EXPECT_LT(s.stats().residual, 1e-5);
  const Eigen::Vector3d tool = s.reaction_n(s.set_index("tool"));
  const Eigen::Vector3d support = s.reaction_n(s.set_index("support"));
  EXPECT_LT(tool.z(), 0.0);
  EXPECT_GT(support.z(), 0.0);
  EXPECT_LT((tool + support).norm(), 1e-3 * std::fabs(tool.z()));
}

TEST(Stepper, TargetErrorsChangeNothing) {
  const Indent ind;
  StepperConfig cfg = ind.config(1);
  cfg.sets.push_back({"small", 1});
  Stepper s;
  s.configure(ind.model, cfg);
  ind.apply(s, 0.001f);
  const int small = s.set_index("small");
  EXPECT_EQ(s.set_index("nope"), -1);
  const NodeTarget ok{ind.top[0] + 1000000, Eigen::Vector3f::Zero(), kAllAxes};
  EXPECT_EQ(s.set_targets(99, std::span(&ok, 1)), TargetStatus::kBadSet);
  EXPECT_EQ(s.set_targets(-1, std::span(&ok, 1)), TargetStatus::kBadSet);
  EXPECT_EQ(s.set_targets(small, std::span(&ok, 1)), TargetStatus::kBadNode);
  const NodeTarget two[2] = {{1, {}, kAllAxes}, {2, {}, kAllAxes}};
  EXPECT_EQ(s.set_targets(small, two), TargetStatus::kTooMany);
  const NodeTarget nan{ind.top[1], Eigen::Vector3f(NAN, 0, 0), kAxisX};
  EXPECT_EQ(s.set_targets(small, std::span(&nan, 1)), TargetStatus::kNotFinite);
  const NodeTarget clash{ind.top[1], Eigen::Vector3f::Zero(), kAxisZ};  // z is the tool's
  EXPECT_EQ(s.set_targets(small, std::span(&clash, 1)), TargetStatus::kConflict);
  const NodeTarget other_axis{ind.top[1], ind.model.mesh.nodes_m[ind.top[1]].cast<float>(), kAxisX};
  EXPECT_EQ(s.set_targets(small, std::span(&other_axis, 1)), TargetStatus::kOk);  // x is free
  // The tool still drives its nodes.
  ASSERT_TRUE(s.step_n(30));
  EXPECT_FLOAT_EQ(s.displacements_m()[ind.top[1]].z(), -0.001f);
  EXPECT_EQ(s.displacements_m()[ind.top[1]].x(), 0.0f);
  EXPECT_EQ(std::string(to_string(TargetStatus::kConflict)), "component already prescribed by another set");
}

TEST(Stepper, ReleasedNodesBecomeFree) {
  const Indent ind;
  Stepper s;
  s.configure(ind.model, ind.config(1));
  ind.apply(s, 0.003f);
  ASSERT_TRUE(s.step_n(200));
  ASSERT_EQ(s.set_targets(s.set_index("tool"), {}), TargetStatus::kOk);
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(s.step_n(20));
  // With the tool gone the body springs back to rest.
  EXPECT_LT(s.stats().max_displacement_m, 1e-5);
  EXPECT_EQ(s.reaction_n(s.set_index("tool")), Eigen::Vector3d::Zero());
}

TEST(StepperValidity, NaNIsDetectedAndNeverHandedOut) {
  const Indent ind;
  Stepper s;
  s.configure(ind.model, ind.config(2));
  ind.apply(s, 0.002f);
  ASSERT_TRUE(s.step_n(20));
  s.add_velocity(ind.top[0] + 3, Eigen::Vector3f(NAN, 0, 0));
  EXPECT_FALSE(s.step_n(5));
  EXPECT_FALSE(s.stats().valid);
  EXPECT_EQ(s.stats().reason, InvalidReason::kNotFinite);
  EXPECT_TRUE(s.positions_m().empty());
  EXPECT_TRUE(s.displacements_m().empty());
  EXPECT_TRUE(s.von_mises_pa().empty());
  EXPECT_EQ(s.reaction_n(0), Eigen::Vector3d::Zero());
  EXPECT_NE(s.describe_invalid().find("NaN"), std::string::npos);
  const auto step = s.stats().step;
  EXPECT_FALSE(s.step_n(5));  // stays invalid: no silent recovery
  EXPECT_EQ(s.stats().step, step);
  s.reset();
  EXPECT_TRUE(s.stats().valid);
  EXPECT_TRUE(s.step_n(50));
  EXPECT_FALSE(s.positions_m().empty());
  EXPECT_EQ(s.describe_invalid(), "");
}

// After an invalid state the stepper resumes from a saved one: the same shape, forces and stresses,
// valid, and its strain energy counted as where the energy check starts (no false "energy growth").
TEST(StepperValidity, ResumesFromASavedStateAfterAnInvalidOne) {
  const Indent ind;
  Stepper s;
  s.configure(ind.model, ind.config(2));
  SavedState saved = s.make_saved_state();
  EXPECT_FALSE(s.restore_state(saved)) << "nothing saved yet";
  ind.apply(s, 0.003f);
  for (int i = 0; i < 400 && (s.stats().step < 100 || s.stats().residual > 1e-4); ++i) ASSERT_TRUE(s.step_n(25));
  s.save_state(saved);
  ASSERT_TRUE(saved.present);
  const std::vector<Eigen::Vector3f> shape(s.positions_m().begin(), s.positions_m().end());
  const Eigen::Vector3d force = s.reaction_n(s.set_index("tool"));
  const double energy = s.stats().strain_energy_j;
  ASSERT_GT(energy, 0.0);

  s.add_velocity(ind.top[0] + 3, Eigen::Vector3f(NAN, 0, 0));
  EXPECT_FALSE(s.step_n(5));
  s.save_state(saved);  // an invalid state is never saved over a good one ...
  EXPECT_FALSE(saved.present);
  s.reset();            // ... so save a good one again for the test
  ind.apply(s, 0.003f);
  for (int i = 0; i < 400 && (s.stats().step < 100 || s.stats().residual > 1e-4); ++i) ASSERT_TRUE(s.step_n(25));
  s.save_state(saved);
  ASSERT_TRUE(saved.present);
  s.add_velocity(ind.top[0] + 3, Eigen::Vector3f(NAN, 0, 0));
  EXPECT_FALSE(s.step_n(5));

  ASSERT_TRUE(s.restore_state(saved));
  EXPECT_TRUE(s.stats().valid);
  ASSERT_EQ(s.positions_m().size(), shape.size());
  double moved = 0.0;
  for (std::size_t i = 0; i < shape.size(); ++i) moved = std::max(moved, static_cast<double>((s.positions_m()[i] - shape[i]).norm()));
  EXPECT_LT(moved, 1e-6) << "resumed where it was, not at rest";
  EXPECT_NEAR(s.reaction_n(s.set_index("tool")).z(), force.z(), 1e-3 * std::fabs(force.z()));
  // Stepping on from the restored equilibrium stays valid and there.
  ASSERT_TRUE(s.step_n(200)) << s.describe_invalid();
  moved = 0.0;
  for (std::size_t i = 0; i < shape.size(); ++i) moved = std::max(moved, static_cast<double>((s.positions_m()[i] - shape[i]).norm()));
  EXPECT_LT(moved, 2e-5);
  EXPECT_NEAR(s.stats().strain_energy_j, energy, 0.02 * energy);

  // A state of another model's size is refused and changes nothing.
  const Model other = small_box(3);
  Stepper t;
  t.configure(other, StepperConfig{});
  SavedState foreign = t.make_saved_state();
  t.save_state(foreign);
  ASSERT_TRUE(foreign.present);
  EXPECT_FALSE(s.restore_state(foreign));
}

TEST(StepperValidity, InversionIsDetectedNamingTheElement) {
  const Indent ind;
  StepperConfig cfg = ind.config(1);
  cfg.ramp_steps = 0;
  Stepper s;
  s.configure(ind.model, cfg);
  ind.apply(s, 0.02f);  // pushes the tool nodes 4 element layers deep at once
  EXPECT_FALSE(s.step_n(3));
  EXPECT_EQ(s.stats().reason, InvalidReason::kInverted);
  EXPECT_GE(s.stats().reason_element, 0);
  EXPECT_NE(s.describe_invalid().find("element " + std::to_string(s.stats().reason_element)), std::string::npos);
}

TEST(StepperValidity, TwiceTheCriticalStepIsReportedUnstable) {
  const Indent ind;
  for (auto kind : {DampingKind::kKineticEnergyReset, DampingKind::kMassProportional}) {
    StepperConfig cfg = ind.config(1, kind);
    cfg.time_step_s = 2.0 * ind.model.critical_time_step_s;
    Stepper s;
    s.configure(ind.model, cfg);
    ind.apply(s, 0.002f);
    bool valid = true;
    for (int i = 0; i < 200 && valid; ++i) valid = s.step_n(10);
    EXPECT_FALSE(valid);
    EXPECT_NE(s.stats().reason, InvalidReason::kNone);
    EXPECT_TRUE(s.positions_m().empty());
    // The stable step runs the same loading through.
    cfg.time_step_s = 0.0;
    Stepper ok;
    ok.configure(ind.model, cfg);
    ind.apply(ok, 0.002f);
    EXPECT_TRUE(ok.step_n(2000)) << ok.describe_invalid();
  }
}

#if defined(__SSE__)
// Steps run with denormals flushed (a decaying motion would otherwise run at subnormal speed; only
// timing shows that, see fem_step_bench), but the caller's floating-point mode is left as it was.
TEST(Stepper, StepsRestoreTheCallersFloatingPointMode) {
  const Indent ind;
  for (int threads = 1; threads <= 2; ++threads) {
    Stepper s;
    s.configure(ind.model, ind.config(threads));
    ind.apply(s, 0.002f);
    const unsigned before = _mm_getcsr();
    ASSERT_TRUE(s.step_n(20));
    EXPECT_EQ(_mm_getcsr(), before);
    _mm_setcsr(before | 0x8040u);  // a caller that flushes itself keeps flushing
    ASSERT_TRUE(s.step_n(5));
    EXPECT_EQ(_mm_getcsr(), before | 0x8040u);
    _mm_setcsr(before);
  }
}
#endif

TEST(Stepper, ConfigureRejectsBadInput) {
  const Indent ind;
  Stepper s;
  StepperConfig cfg = ind.config(0);
  EXPECT_THROW(s.configure(ind.model, cfg), ModelError);
  cfg = ind.config(1);
  cfg.sets.push_back({"tool", 1});
  EXPECT_THROW(s.configure(ind.model, cfg), ModelError);
  Model unbuilt;
  EXPECT_THROW(s.configure(unbuilt, ind.config(1)), ModelError);
  EXPECT_FALSE(s.stats().valid);
}

}  // namespace
}  // namespace tt::fem
