#include "tissuetrack/fem/static_solve.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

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

StaticSolveResult solve_deck(const Deck& deck, const Model& model, const StaticSolveOptions& options) {
  // Nothing to solve is not a converged solution of zeros.
  if (!deck.has_step) throw DeckError(deck.file + ": the deck has no *STEP (cut off?): nothing to solve");
  if (std::none_of(deck.constraints.begin(), deck.constraints.end(), [](const DeckConstraint& c) { return c.prescribes_motion; })) {
    throw DeckError(deck.file + ": the *STEP prescribes no motion (no *BOUNDARY with a nonzero displacement): nothing to solve");
  }
  StaticSolveResult r;
  r.relaxation = options.relaxation;
  StepperConfig cfg;
  cfg.threads = options.threads;
  cfg.relaxation = options.relaxation;
  cfg.damping.kind = DampingKind::mass_proportional;
  for (const auto& c : deck.constraints) cfg.sets.push_back({c.name, c.nodes.size()});
  if (options.relaxation == Relaxation::quasi_static) {
    auto& q = cfg.quasi_static;
    for (const auto& c : deck.constraints) {
      q.held_nodes.insert(q.held_nodes.end(), c.nodes.begin(), c.nodes.end());
      q.held_axes.insert(q.held_axes.end(), c.axes.begin(), c.axes.end());
    }
    // Computed once here: the ramp follows from the rate, and the stepper takes both as given.
    q.node_mass_kg = gershgorin_masses(model, model.time_step_s, q.mass_safety);
    q.omega_min_rad_s = quasi_static_slowest_mode(model, q.held_nodes, q.held_axes, q.node_mass_kg);
    if (!(q.omega_min_rad_s > 0.0)) {
      throw DeckError(deck.file + ": nothing is held (no *BOUNDARY): the static problem has no solution");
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
  if (options.relaxation == Relaxation::dynamic) {
    Stepper probe;
    StepperConfig one = cfg;
    one.threads = 1;
    probe.configure(model, one);
    r.damping_per_s = probe.damping_per_s();
    r.time_step_s = probe.time_step_s();
  }
  cfg.ramp_steps = options.ramp_steps > 0 ? options.ramp_steps
                   : options.relaxation == Relaxation::quasi_static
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
    if (st != TargetStatus::ok) {
      throw DeckError(deck.file + ":" + std::to_string(c.line) + ": constraint '" + c.name +
                      "': " + to_string(st));
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int chunk = std::max(1, options.check_every);
  while (s.stats().step < options.max_steps) {
    if (!s.step_n(chunk)) break;
    const StepStats& st = s.stats();
    const bool bound_ok = options.relaxation == Relaxation::dynamic || st.error_bound_m <= options.tolerance_m;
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
    if (st.reason == InvalidReason::inverted && st.reason_element >= 0 && e < deck.element_ids.size() &&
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
