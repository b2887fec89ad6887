#include "tissuetrack/fem/benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <functional>
#include <iomanip>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/modes.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/reference_stepper.hpp"
#include "tissuetrack/fem/static_solve.hpp"
#include "tissuetrack/fem/stepper.hpp"
#include "tissuetrack/fem/structured_mesh.hpp"

namespace tt::fem {
namespace {

const Material kKidney{"kidney", 1000.0, 1500.0, 0.45};

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Timing {
  double best_ns = 0.0;    // per element-step, fastest batch (least disturbed by other load)
  double median_ns = 0.0;  // per element-step, median batch
  double cpu_ns = 0.0;     // per element-step, CPU time of all threads over all batches
};

// Times `run(k)` in batches of about 2 ms until `seconds` of wall time have passed. On a shared
// machine the fastest batch is the figure that describes the code; the median shows the load.
template <class Run>
Timing time_steps(Run&& run, std::size_t elements, double seconds) {
  run(5);  // warm caches and threads
  const double t0 = now_s();
  run(5);
  const double per_step = std::max(1e-7, (now_s() - t0) / 5.0);
  const int k = static_cast<int>(std::clamp(2e-3 / per_step, 1.0, 1000.0));
  std::vector<double> batches;
  const double w0 = now_s(), c0 = process_cpu_s();
  std::int64_t steps = 0;
  while (now_s() - w0 < seconds || batches.size() < 5) {
    const double b0 = now_s();
    run(k);
    batches.push_back((now_s() - b0) / k);
    steps += k;
  }
  const double c = process_cpu_s() - c0;
  std::sort(batches.begin(), batches.end());
  const double ne = static_cast<double>(elements);
  return {1e9 * batches.front() / ne, 1e9 * batches[batches.size() / 2] / ne,
          1e9 * c / (static_cast<double>(steps) * ne)};
}

// The 1, 5 and 15 minute load averages (Linux), so figures from a shared machine can be judged.
std::string load_average() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  if (!(in >> a >> b >> c)) return "unknown";
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << a << " " << b << " " << c << " on "
     << std::thread::hardware_concurrency() << " CPUs";
  return os.str();
}

std::vector<std::int32_t> lowest_nodes(const Model& m) {
  if (const NodeSet* f = m.find_set("fixed"); f != nullptr && !f->nodes.empty()) return f->nodes;
  std::vector<std::int32_t> bottom;
  const double z0 = m.bounds_m.min().z();
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    if (m.mesh.nodes_m[i].z() < z0 + 1e-9) bottom.push_back(static_cast<std::int32_t>(i));
  }
  return bottom;
}

struct Case {
  std::string name;
  Model model;
};

// Kidney phantom meshes when the shipped phantom is there, structured boxes otherwise.
std::vector<Case> benchmark_meshes(const BenchmarkOptions& options, std::ostream& out) {
  std::vector<Case> cases;
  const auto phantom = options.config_dir / "phantoms" / "kidney.off";
  if (!options.config_dir.empty() && std::filesystem::exists(phantom)) {
    PrepareOptions o = load_prepare_options(options.config_dir);
    o.material = load_material("kidney", options.config_dir);
    // Surface kept (the shipped default); max tet volume in m^3 (0: the default ~6k elements), giving
    // about 6k, 20k, 52k and 110k elements.
    std::vector<std::pair<const char*, double>> sizes = {{"kidney default", 0.0}, {"kidney 1.2e-8", 1.2e-8},
                                                         {"kidney 4e-9", 4e-9}};
    if (options.large) sizes.push_back({"kidney 1.8e-9", 1.8e-9});
    for (const auto& [name, volume] : sizes) {
      o.meshing.max_tet_volume_m3 = volume;
      try {
        cases.push_back({name, prepare_model(phantom, o)});
      } catch (const std::exception& e) {
        out << "  (" << name << ": preparation failed: " << e.what() << ")\n";
      }
    }
    return cases;
  }
  std::vector<int> sizes = {9, 15, 20};
  if (options.large) sizes.push_back(26);
  for (const int n : sizes) {
    cases.push_back({"box " + std::to_string(n) + "^3",
                     build_model("box", box_mesh({0.05, 0.05, 0.05}, n, n, n), kKidney, {})});
  }
  return cases;
}

// The stepper's speed on a free vibration: support held, one node kicked.
Timing time_free_vibration(const Model& m, const std::vector<std::int32_t>& bottom, int threads, double seconds) {
  StepperConfig cfg;
  cfg.threads = threads;
  cfg.sets = {{"support", bottom.size()}};
  Stepper s;
  s.configure(m, cfg);
  (void)s.fix_at_rest(0, bottom, kAllAxes);
  s.add_velocity(static_cast<std::int32_t>(m.mesh.nodes_m.size() / 2), Eigen::Vector3f(0.01f, 0, 0));
  return time_steps([&](int k) { (void)s.step_n(k); }, m.mesh.tets.size(), seconds);
}

void print_speed(std::ostream& out, const std::vector<Case>& cases, double seconds) {
  out << "ns per element-step: best batch (median batch), 2 ms batches; cpu = CPU time of all threads\n";
  out << std::setw(14) << "mesh" << std::setw(9) << "elements" << std::setw(17) << "1 thread"
      << std::setw(17) << "2 threads" << std::setw(17) << "scalar AoS" << std::setw(10) << "AoS/2thr"
      << std::setw(10) << "AoS/1thr" << std::setw(10) << "cpu 1thr" << std::setw(10) << "cpu 2thr" << "\n";
  for (const auto& c : cases) {
    const Model& m = c.model;
    const std::size_t ne = m.mesh.tets.size();
    const auto bottom = lowest_nodes(m);
    Timing t[2];
    for (int threads = 1; threads <= 2; ++threads) t[threads - 1] = time_free_vibration(m, bottom, threads, seconds);
    ReferenceStepper<float> ref(m, m.time_step_s, 0.0);
    for (auto n : bottom) ref.prescribe(n, kAllAxes, Eigen::Vector3f::Zero());
    const Timing r = time_steps(
        [&](int k) {
          for (int i = 0; i < k; ++i) ref.step();
        },
        ne, seconds);
    auto cell = [&](const Timing& x) {
      std::ostringstream os;
      os << std::fixed << std::setprecision(2) << x.best_ns << " (" << x.median_ns << ")";
      return os.str();
    };
    out << std::setw(14) << c.name << std::setw(9) << ne << std::setw(17) << cell(t[0]) << std::setw(17)
        << cell(t[1]) << std::setw(17) << cell(r) << std::setprecision(2) << std::setw(9)
        << r.best_ns / t[1].best_ns << "x" << std::setw(9) << r.best_ns / t[0].best_ns << "x"
        << std::setw(10) << t[0].cpu_ns << std::setw(10) << t[1].cpu_ns << "\n";
    out.flush();
  }
  out << "load average after the runs: " << load_average() << "\n";
}

// Both laws on the same meshes in one run, alternating per mesh and thread count, so the load of a
// shared machine falls on both alike. Only the kernel differs (the model's law); the state is the
// free vibration of print_speed.
void print_law_speed(std::ostream& out, const std::vector<Case>& cases, double seconds) {
  out << "\nlaws: ns per element-step, best batch (median batch); same meshes, same run\n";
  out << std::setw(14) << "mesh" << std::setw(9) << "elements" << std::setw(9) << "threads" << std::setw(17)
      << "svk" << std::setw(17) << "neo_hookean" << std::setw(10) << "nh/svk" << "\n";
  for (const auto& c : cases) {
    const std::size_t ne = c.model.mesh.tets.size();
    const auto bottom = lowest_nodes(c.model);
    for (int threads = 1; threads <= 2; ++threads) {
      Timing t[2];
      for (int law = 0; law < 2; ++law) {
        Model m = c.model;
        m.material.law = law == 0 ? Law::kSvk : Law::kNeoHookean;
        t[law] = time_free_vibration(m, bottom, threads, seconds);
      }
      auto cell = [](const Timing& x) {
        std::ostringstream os;
        os << std::fixed << std::setprecision(2) << x.best_ns << " (" << x.median_ns << ")";
        return os.str();
      };
      out << std::setw(14) << c.name << std::setw(9) << ne << std::setw(9) << threads << std::setw(17) << cell(t[0])
          << std::setw(17) << cell(t[1]) << std::setw(9) << std::setprecision(2) << t[1].best_ns / t[0].best_ns
          << "x\n";
      out.flush();
    }
  }
  out << "load average after the runs: " << load_average() << "\n";
}

// A round indenter of radius 15 mm pressed 4 mm into the top of the body: the surface nodes of the
// top cap within the radius follow its paraboloid profile, depth (1 - (r/R)^2), in z.
struct Tool {
  std::vector<std::int32_t> nodes;
  std::vector<double> depth_m;
};

Tool indenter(const Model& m, double depth_m) {
  const double radius_m = 0.015;
  const auto& X = m.mesh.nodes_m;
  std::vector<std::int32_t> cand = m.surface.nodes;
  std::vector<Eigen::Vector3d> normal = m.surface.node_normals;
  if (cand.empty()) {
    for (std::size_t i = 0; i < X.size(); ++i) cand.push_back(static_cast<std::int32_t>(i));
    normal.assign(cand.size(), Eigen::Vector3d::UnitZ());
  }
  std::size_t top = 0;
  for (std::size_t i = 0; i < cand.size(); ++i) {
    if (X[cand[i]].z() > X[cand[top]].z()) top = i;
  }
  Tool t;
  for (std::size_t i = 0; i < cand.size(); ++i) {
    const double r = (X[cand[i]] - X[cand[top]]).head<2>().norm();
    if (r < radius_m && normal[i].z() > 0.3) {
      t.nodes.push_back(cand[i]);
      t.depth_m.push_back(depth_m * (1.0 - (r / radius_m) * (r / radius_m)));
    }
  }
  return t;
}

// The problem of print_settle and print_press: support held, the indenter's nodes driven in z.
struct Press {
  std::vector<std::int32_t> bottom;
  Tool tool;
  std::vector<std::int32_t> held;  // support (all axes) and tool (z): for the slowest mode
  std::vector<std::uint8_t> axes;
};

Press make_press(const Model& k, double depth_m) {
  Press p;
  p.bottom = lowest_nodes(k);
  p.tool = indenter(k, depth_m);
  p.held = p.bottom;
  p.axes.assign(p.bottom.size(), kAllAxes);
  p.held.insert(p.held.end(), p.tool.nodes.begin(), p.tool.nodes.end());
  p.axes.insert(p.axes.end(), p.tool.nodes.size(), kAxisZ);
  return p;
}

// Quasi-static relaxation as the tracker and fem solve configure it: the slowest mode with the
// given components held.
StepperConfig quasi_static_config(const Press& p, int threads, int ramp, bool hold_tool) {
  StepperConfig cfg;
  cfg.threads = threads;
  cfg.ramp_steps = ramp;
  cfg.relaxation = Relaxation::kQuasiStatic;
  cfg.quasi_static.held_nodes = hold_tool ? p.held : p.bottom;
  cfg.quasi_static.held_axes = hold_tool ? p.axes : std::vector<std::uint8_t>(p.bottom.size(), kAllAxes);
  cfg.sets = {{"support", p.bottom.size()}, {"tool", p.tool.nodes.size()}};
  return cfg;
}

void press_to(Stepper& s, const Model& k, const Press& p, double scale) {
  std::vector<NodeTarget> t;
  for (std::size_t i = 0; i < p.tool.nodes.size(); ++i) {
    const auto n = p.tool.nodes[i];
    t.push_back({n, (k.mesh.nodes_m[n] - Eigen::Vector3d(0, 0, scale * p.tool.depth_m[i])).cast<float>(), kAxisZ});
  }
  (void)s.set_targets(1, t);
}

// Steps until the state is far below every threshold reported, at the float32 floor (error bound
// 3e-7 m, which is the floor of max|du| ~1e-10 m at the largest observed rate, and residual 3e-6),
// then 500 steps more; false when that fails within `cap` steps.
bool settle_tightly(Stepper& s, std::int64_t cap) {
  const std::int64_t end = s.stats().step + cap;
  while (s.stats().step < end) {
    if (!s.step_n(50)) return false;
    const auto& st = s.stats();
    if (!st.ramping && st.error_bound_m <= 3e-7 && st.residual <= 3e-6) return s.step_n(500);
  }
  return false;
}

float max_error(std::span<const Eigen::Vector3f> d, const std::vector<Eigen::Vector3f>& ref) {
  float err = 0.0f;
  for (std::size_t i = 0; i < d.size() && i < ref.size(); ++i) err = std::max(err, (d[i] - ref[i]).norm());
  return err;
}

void print_settle(std::ostream& out, const Model& k, const std::string& what) {
  const double depth_m = 0.004;
  const Press p = make_press(k, depth_m);
  auto make_dynamic = [&](Stepper& s, int ramp, double damping_per_s) {
    StepperConfig cfg;
    cfg.threads = 2;
    cfg.ramp_steps = ramp;
    cfg.damping.mass_coefficient_per_s = damping_per_s;
    cfg.sets = {{"support", p.bottom.size()}, {"tool", p.tool.nodes.size()}};
    s.configure(k, cfg);
    (void)s.fix_at_rest(0, p.bottom, kAllAxes);
    press_to(s, k, p, 1.0);
  };
  auto make_quasi_static = [&](Stepper& s, int ramp, bool hold_tool) {
    s.configure(k, quasi_static_config(p, 2, ramp, hold_tool));
    (void)s.fix_at_rest(0, p.bottom, kAllAxes);
    press_to(s, k, p, 1.0);
  };
  // The slowest mode with the support held and the tool holding z (as fem solve estimates it).
  const ModeEstimate mode = lowest_mode(k, p.held, p.axes);
  Stepper probe;
  make_dynamic(probe, 1, 0.0);
  const double dt = probe.time_step_s();
  out << "\nsettle: " << what << ", " << k.mesh.tets.size() << " elements, " << k.mesh.nodes_m.size()
      << " nodes; round indenter (R 15 mm, " << p.tool.nodes.size()
      << " surface nodes) pressed 4 mm into the top, base fixed, 2 threads\n";
  out << std::setprecision(4) << "  time step " << dt * 1e6 << " us; physical slowest mode (Rayleigh, static "
      << "deflection) " << mode.omega_rad_s << " rad/s = " << mode.omega_rad_s / (2 * M_PI) << " Hz\n";

  // Reference: the same problem settled far below the thresholds reported.
  Stepper ref;
  make_quasi_static(ref, 20, true);
  if (!settle_tightly(ref, 400000)) {
    out << "  reference run did not settle: " << (ref.stats().valid ? "step cap" : ref.describe_invalid()) << "\n";
    return;
  }
  const std::vector<Eigen::Vector3f> u_ref(ref.displacements_m().begin(), ref.displacements_m().end());
  float u_max = 0.0f;
  for (const auto& u : u_ref) u_max = std::max(u_max, u.norm());
  out << std::scientific << std::setprecision(2) << "  reference: residual " << ref.stats().residual
      << ", error bound " << ref.stats().error_bound_m << " m" << std::fixed << " after " << ref.stats().step
      << " steps, largest displacement " << u_max * 1e3 << " mm, tool force " << std::setprecision(4)
      << ref.reaction_n(1).z() * 1e3 << " mN\n";

  const double damping_slowest = critical_damping_per_s(mode);
  struct Choice {
    std::string label;
    std::function<void(Stepper&, int)> make;
    int ramp;
  };
  const int ramp_dynamic = default_ramp_steps(damping_slowest > 0 ? damping_slowest : probe.damping_per_s(), dt);
  std::vector<Choice> choices;
  choices.push_back({"dynamic: critical damping of the slowest mode (before)",
                     [&](Stepper& s, int r) { make_dynamic(s, r, damping_slowest); }, ramp_dynamic});
  // From rest the 4 mm press is ramped in over 20 steps (5 inverted elements under the rim).
  choices.push_back({"quasi-static, mode with support + tool held (fem solve)",
                     [&](Stepper& s, int r) { make_quasi_static(s, r, true); }, 20});
  choices.push_back({"quasi-static, mode with the support held (tracker)",
                     [&](Stepper& s, int r) { make_quasi_static(s, r, false); }, 20});
  const std::int64_t cap = 200000;
  for (const auto& c : choices) {
    // Timed run: wall time of stepping only (the error check against the reference is not timed).
    Stepper s;
    c.make(s, c.ramp);
    out << "  " << c.label << ": ramp " << c.ramp << " steps";
    if (s.relaxation() == Relaxation::kQuasiStatic) {
      out << std::setprecision(4) << ", slowest mode with fictitious masses " << s.slowest_mode_rad_s()
          << " rad/s, predicted rate " << std::setprecision(5) << s.predicted_rate() << " per step";
    } else {
      out << std::setprecision(2) << ", damping " << s.damping_per_s() << " 1/s";
    }
    out << "\n";
    const double thresholds[] = {1e-3, 1e-4, 1e-5};
    std::optional<std::pair<std::int64_t, double>> at_residual[3], at_error, at_settled;
    double stepping_s = 0.0, bound_at_error = 0.0;
    const int chunk = 5;
    while (s.stats().step < cap && !(at_error && at_residual[2] && at_settled)) {
      const double w0 = now_s();
      const bool ok = s.step_n(chunk);
      stepping_s += now_s() - w0;
      if (!ok) break;
      if (s.stats().ramping) continue;
      for (int i = 0; i < 3; ++i) {
        if (!at_residual[i] && s.stats().residual <= thresholds[i]) at_residual[i] = {{s.stats().step, stepping_s}};
      }
      if (!at_error && max_error(s.displacements_m(), u_ref) <= 1e-3f * u_max) {
        at_error = {{s.stats().step, stepping_s}};
        bound_at_error = s.stats().error_bound_m;
      }
      if (!at_settled && s.stats().settled(1e-3 * u_max, 1e-3, 1e-9)) at_settled = {{s.stats().step, stepping_s}};
    }
    auto line = [&](const std::string& name, const auto& r) {
      out << "    " << std::left << std::setw(52) << name << std::right;
      if (!r) {
        out << (s.stats().valid ? "not reached in " : "invalid after ") << s.stats().step << " steps\n";
      } else {
        out << std::setw(7) << r->first << " steps, " << std::setprecision(1) << std::setw(7) << r->second * 1e3
            << " ms wall\n";
      }
    };
    line("within 0.1% of the largest displacement:", at_error);
    if (at_error) {
      out << "      (the stepper's error bound then: " << std::setprecision(4) << bound_at_error * 1e3
          << " mm against a true error of at most " << 1e-3 * u_max * 1e3 << " mm)\n";
    }
    line("settled by its own bound (0.1%, residual 1e-3):", at_settled);
    line("settle residual 1e-3:", at_residual[0]);
    line("settle residual 1e-4:", at_residual[1]);
    line("settle residual 1e-5 (fem solve default):", at_residual[2]);
  }
}

// A scripted press: 4 mm over 1 s at 30 fps, each frame warm-started from the last with the tool's
// new depth applied at once, a fixed budget of steps per frame. Each frame's state is compared with
// that frame's static solution (settled tightly in a second stepper).
void print_press(std::ostream& out, const Model& k, const std::string& what, int threads) {
  // The settle rule the tracker and the node ship (config/vision.yaml, section tracking).
  constexpr double kNodeTolerance_m = 2e-4, kNodeResidual = 0.1, kNodeRest_m = 1e-4;
  const Press p = make_press(k, 0.004);
  const int frames = 30;
  Stepper ref;
  ref.configure(k, quasi_static_config(p, threads, 0, false));
  (void)ref.fix_at_rest(0, p.bottom, kAllAxes);
  out << "\nscripted press: " << what << ", " << k.mesh.tets.size() << " elements; 4 mm over 1 s at 30 fps, "
      << threads << " thread(s), quasi-static, warm start, new depth at once each frame\n";
  out << "  max nodal error against each frame's static solution, mm (worst frame; frames over 0.05 mm)\n";
  const std::pair<int, int> runs[] = {{20, 0}, {40, 0}, {80, 0}, {80, 10}, {80, 20}, {80, 40}, {160, 0}};
  std::vector<std::vector<Eigen::Vector3f>> truth;
  std::vector<double> truth_force;
  for (int f = 1; f <= frames; ++f) {
    press_to(ref, k, p, static_cast<double>(f) / frames);
    if (!settle_tightly(ref, 100000)) {
      out << "  reference did not settle at frame " << f << ": "
          << (ref.stats().valid ? "step cap" : ref.describe_invalid()) << "\n";
      return;
    }
    truth.emplace_back(ref.displacements_m().begin(), ref.displacements_m().end());
    truth_force.push_back(ref.reaction_n(1).z());
  }
  for (const auto& [budget, ramp] : runs) {
    Stepper s;
    s.configure(k, quasi_static_config(p, threads, ramp, false));
    (void)s.fix_at_rest(0, p.bottom, kAllAxes);
    float worst = 0.0f;
    int over = 0, settled = 0;
    double wall = 0.0, bound = 0.0, residual = 0.0, force_error = 0.0;
    for (int f = 1; f <= frames; ++f) {
      press_to(s, k, p, static_cast<double>(f) / frames);
      const double w0 = now_s();
      const bool ok = s.step_n(budget);
      wall += now_s() - w0;
      if (!ok) {
        out << "  " << budget << " steps per frame: invalid at frame " << f << ": " << s.describe_invalid() << "\n";
        break;
      }
      const float e = max_error(s.displacements_m(), truth[static_cast<std::size_t>(f - 1)]);
      worst = std::max(worst, e);
      over += e > 5e-5f ? 1 : 0;
      settled += s.stats().settled(kNodeTolerance_m, kNodeResidual, kNodeRest_m) ? 1 : 0;
      bound = std::max(bound, s.stats().error_bound_m);
      force_error = std::max(force_error, std::fabs(s.reaction_n(1).z() - truth_force[static_cast<std::size_t>(f - 1)]) /
                                              std::fabs(truth_force.back()));
      residual = std::max(residual, s.stats().residual);
    }
    out << "  " << std::setw(4) << budget << " steps per frame, ramp " << std::setw(2) << ramp << ": worst " << std::setprecision(4) << worst * 1e3
        << " mm, " << over << " of " << frames << " frames over 0.05 mm, " << settled
        << " settled by the shipped rule (bound 0.2 mm, residual 0.1; largest bound " << std::setprecision(3)
        << bound * 1e3 << " mm, residual " << residual << "); tool force error at most " << std::setprecision(2)
        << 100.0 * force_error << "% of the peak; " << wall / frames * 1e3
        << " ms stepping per frame\n";
  }
}

}  // namespace

void run_benchmark(std::ostream& out, const BenchmarkOptions& options) {
  out << std::fixed;
  out << "tissuetrack fem bench: TLED Saint-Venant-Kirchhoff (and neo-Hooke in the laws table), kidney material "
         "(E 1500 Pa, nu 0.45)\n";
  out << "load average before the runs: " << load_average() << "\n";
  const auto cases = benchmark_meshes(options, out);
  print_speed(out, cases, options.seconds_per_case);
  print_law_speed(out, cases, options.seconds_per_case);
  if (options.speed_only) return;
  if (!cases.empty() && cases.front().name.rfind("kidney", 0) == 0) {
    // The tracker-sized default mesh of the phantom, as `tissuetrack prepare` makes it.
    PrepareOptions o = load_prepare_options(options.config_dir);
    o.material = load_material("kidney", options.config_dir);
    const Model kidney = prepare_model(options.config_dir / "phantoms" / "kidney.off", o);
    print_settle(out, kidney, "kidney phantom (default prepare)");
    print_press(out, kidney, "kidney phantom (default prepare)", 1);
    for (const auto& c : cases) {
      if (c.name == "kidney 1.2e-8") print_press(out, c.model, "kidney phantom (" + c.name + " m^3)", 2);
    }
  } else {
    print_settle(out, build_model("kidney", ellipsoid_mesh({0.055, 0.03, 0.02}, 14), kKidney, {}),
                 "kidney-sized ellipsoid 110x60x40 mm");
  }
}

}  // namespace tt::fem
