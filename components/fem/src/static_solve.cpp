#include "tissuetrack/fem/static_solve.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "tissuetrack/fem/modes.hpp"
#include "tissuetrack/fem/relaxation.hpp"

namespace tt::fem {

int default_ramp_steps(double damping_per_s, double time_step_s) {
  // Critical damping a = 2 omega_1, so one period is 4 pi / a.
  if (!(damping_per_s > 0.0) || !(time_step_s > 0.0)) return 50;
  const double steps = 4.0 * M_PI / damping_per_s / time_step_s;
  return static_cast<int>(std::clamp(steps, 50.0, 1e6));
}

int default_quasi_static_ramp_steps(double rate) {
  if (!(rate > 0.0) || !(rate < 1.0)) return 50;
  return static_cast<int>(std::clamp(1.0 / (1.0 - rate), 20.0, 1e6));
}

namespace {

// The six rigid-body motions of the model (translations along and rotations about x, y, z through
// its centroid, scaled by its size) that the deck's constraints leave free, as the eigenvectors of
// the constraint Gram matrix with a negligible eigenvalue. A deck that leaves one free has no static
// solution: explicit relaxation would drift for its whole step budget instead of converging.
std::string free_rigid_motion(const Deck& deck, const Model& model) {
  const auto& x = model.mesh.nodes_m;
  if (x.empty()) return "";
  Eigen::Vector3d lo = x.front(), hi = x.front(), c = Eigen::Vector3d::Zero();
  for (const auto& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    c += p;
  }
  c /= static_cast<double>(x.size());
  const double size = std::max((hi - lo).maxCoeff(), 1e-12);
  Eigen::Matrix<double, 6, 6> gram = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& k : deck.constraints) {
    for (std::size_t i = 0; i < k.nodes.size(); ++i) {
      const Eigen::Vector3d d = (x[static_cast<std::size_t>(k.nodes[i])] - c) / size;
      for (int a = 0; a < 3; ++a) {
        if (!(k.axes[i] & (1u << a))) continue;
        // Component a of each rigid motion at this node: e_a for translations, (e_j x d)_a for rotations.
        Eigen::Matrix<double, 6, 1> row = Eigen::Matrix<double, 6, 1>::Zero();
        row(a) = 1.0;
        for (int j = 0; j < 3; ++j) row(3 + j) = Eigen::Vector3d::Unit(j).cross(d)(a);
        gram += row * row.transpose();
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(gram);
  const double largest = std::max(eig.eigenvalues().maxCoeff(), 1e-300);
  if (eig.eigenvalues()(0) > 1e-9 * largest) return "";
  const Eigen::Matrix<double, 6, 1> v = eig.eigenvectors().col(0);
  const bool translation = v.head<3>().squaredNorm() >= v.tail<3>().squaredNorm();
  Eigen::Vector3d dir = (translation ? v.head<3>() : v.tail<3>()).normalized();
  Eigen::Index largest_axis = 0;
  (void)dir.cwiseAbs().maxCoeff(&largest_axis);
  if (dir(largest_axis) < 0.0) dir = -dir;          // the sign of an eigenvector is arbitrary
  dir = dir.unaryExpr([](double e) { return std::abs(e) < 5e-3 ? 0.0 : e; });  // no "-0.00"
  std::ostringstream os;
  os.precision(2);
  os << std::fixed << (translation ? "a translation along (" : "a rotation about (") << dir.x() << ", " << dir.y() << ", "
     << dir.z() << ")";
  return os.str();
}

}  // namespace

StaticSolveResult solve_deck(const Deck& deck, const Model& model, const StaticSolveOptions& options) {
  // Nothing to solve is not a converged solution of zeros.
  if (!deck.has_step) throw DeckError(deck.file + ": the deck has no *STEP (cut off?): nothing to solve");
  if (std::none_of(deck.constraints.begin(), deck.constraints.end(), [](const DeckConstraint& c) { return c.prescribes_motion; })) {
    throw DeckError(deck.file + ": the *STEP prescribes no motion (no *BOUNDARY with a nonzero displacement): nothing to solve");
  }
  if (const std::string free = free_rigid_motion(deck, model); !free.empty()) {
    throw DeckError(deck.file + ": the *BOUNDARY conditions leave the model free to move as a rigid body (" + free +
                    "): the static problem has no unique solution; hold a support in all three directions");
  }
  StaticSolveResult r;
  r.relaxation = options.relaxation;
  StepperConfig cfg;
  cfg.threads = options.threads;
  cfg.relaxation = options.relaxation;
  cfg.damping.kind = DampingKind::kMassProportional;
  for (const auto& c : deck.constraints) cfg.sets.push_back({c.name, c.nodes.size()});
  if (options.relaxation == Relaxation::kQuasiStatic) {
    auto& q = cfg.quasi_static;
    for (const auto& c : deck.constraints) {
      q.held_nodes.insert(q.held_nodes.end(), c.nodes.begin(), c.nodes.end());
      q.held_axes.insert(q.held_axes.end(), c.axes.begin(), c.axes.end());
    }
    // Computed once here: the ramp follows from the rate, and the stepper takes both as given.
    q.node_mass_kg = gershgorin_masses(model, model.time_step_s, q.mass_safety);
    q.omega_min_rad_s = quasi_static_slowest_mode(model, q.held_nodes, q.held_axes, q.node_mass_kg);
    // The rigid-motion test above refuses decks that hold too little; this catches a free mode it
    // cannot see (a mechanism inside the mesh, a part held by no node).
    if (!(q.omega_min_rad_s > 0.0)) {
      throw DeckError(deck.file + ": the model has a deformation mode no *BOUNDARY holds (a loose part or mechanism): "
                      "the static problem has no unique solution");
    }
    r.slowest_mode_rad_s = q.omega_min_rad_s;
    r.time_step_s = model.time_step_s;
    r.convergence_rate = optimal_two_term(q.omega_min_rad_s, model.time_step_s).rate;
  } else if (options.damping_per_s > 0.0) {
    cfg.damping.mass_coefficient_per_s = options.damping_per_s;
  } else {
    std::vector<std::int32_t> held;
    std::vector<std::uint8_t> axes;
    for (const auto& c : deck.constraints) {
      held.insert(held.end(), c.nodes.begin(), c.nodes.end());
      axes.insert(axes.end(), c.axes.begin(), c.axes.end());
    }
    const ModeEstimate mode = lowest_mode(model, held, axes);
    r.slowest_mode_rad_s = mode.omega_rad_s;
    cfg.damping.mass_coefficient_per_s = critical_damping_per_s(mode);  // 0: the stepper's own estimate
  }
  // Dynamic: probe the damping the stepper picks to size the ramp, then configure for real.
  if (options.relaxation == Relaxation::kDynamic) {
    Stepper probe;
    StepperConfig one = cfg;
    one.threads = 1;
    probe.configure(model, one);
    r.damping_per_s = probe.damping_per_s();
    r.time_step_s = probe.time_step_s();
  }
  cfg.ramp_steps = options.ramp_steps > 0 ? options.ramp_steps
                   : options.relaxation == Relaxation::kQuasiStatic
                       ? default_quasi_static_ramp_steps(r.convergence_rate)
                       : default_ramp_steps(r.damping_per_s, r.time_step_s);
  r.ramp_steps = cfg.ramp_steps;
  Stepper s;
  s.configure(model, cfg);
  std::vector<NodeTarget> targets;
  for (std::size_t i = 0; i < deck.constraints.size(); ++i) {
    const auto& c = deck.constraints[i];
    targets.clear();
    for (std::size_t j = 0; j < c.nodes.size(); ++j) {
      const Eigen::Vector3d p = model.mesh.nodes_m[c.nodes[j]] + c.values_m[j];
      targets.push_back({c.nodes[j], p.cast<float>(), c.axes[j]});
    }
    const auto st = s.set_targets(static_cast<int>(i), targets);
    if (st != TargetStatus::kOk) {
      throw DeckError(deck.file + ":" + std::to_string(c.line) + ": constraint '" + c.name +
                      "': " + to_string(st));
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int chunk = std::max(1, options.check_every);
  while (s.stats().step < options.max_steps) {
    if (!s.step_n(chunk)) break;
    const StepStats& st = s.stats();
    const bool bound_ok = options.relaxation == Relaxation::kDynamic || st.error_bound_m <= options.tolerance_m;
    if (st.step > cfg.ramp_steps && !st.ramping && st.residual <= options.tolerance && bound_ok) {
      r.converged = true;
      break;
    }
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.steps = s.stats().step;
  r.residual = s.stats().residual;
  r.error_bound_m = s.stats().error_bound_m;
  r.convergence_rate = s.stats().convergence_rate;
  r.min_det_f = s.stats().min_det_f;
  if (!s.stats().valid) {
    r.converged = false;
    r.failure = s.describe_invalid();
    const StepStats& st = s.stats();
    const auto e = static_cast<std::size_t>(st.reason_element);
    // The deck's own element id, line and nodes, not the solver's index (the model keeps the deck's
    // element order).
    if (st.reason == InvalidReason::kInverted && st.reason_element >= 0 && e < deck.element_ids.size() &&
        e < deck.mesh.tets.size()) {
      std::ostringstream os;
      os << deck.file << ":" << deck.element_lines[e] << ": element " << deck.element_ids[e] << " (nodes";
      for (const auto n : deck.mesh.tets[e]) os << " " << deck.node_ids[static_cast<std::size_t>(n)];
      os << ") inverted at step " << st.step << " (det F " << st.min_det_f << ")";
      r.failure = os.str();
    }
    return r;
  }
  if (!r.converged) {
    r.failure = "not settled after " + std::to_string(r.steps) + " steps (residual " +
                std::to_string(r.residual) + ", tolerance " + std::to_string(options.tolerance) +
                "; error bound " + std::to_string(r.error_bound_m) + " m, tolerance " +
                std::to_string(options.tolerance_m) + " m)";
  }
  for (std::size_t i = 0; i < deck.constraints.size(); ++i) {
    r.reactions.push_back({deck.constraints[i].name, s.reaction_n(static_cast<int>(i)),
                           deck.constraints[i].prescribes_motion});
  }
  const auto d = s.displacements_m();
  r.displacements_m.reserve(d.size());
  for (const auto& v : d) r.displacements_m.push_back(v.cast<double>());
  const auto vm = s.von_mises_pa();
  r.von_mises_pa.assign(vm.begin(), vm.end());
  return r;
}

}  // namespace tt::fem
