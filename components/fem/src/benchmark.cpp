#include "tissuetrack/fem/benchmark.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <iomanip>

#include "tissuetrack/fem/reference_stepper.hpp"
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
  double wall_ns = 0.0;  // per element-step
  double cpu_ns = 0.0;   // per element-step, all threads' CPU time
};

// Times `run(k)` (k steps) until `seconds` of wall time have passed.
template <class Run>
Timing time_steps(Run&& run, std::size_t elements, double seconds) {
  run(5);  // warm caches and threads
  int k = 1;
  double w0 = now_s(), c0 = process_cpu_s();
  std::int64_t steps = 0;
  while (now_s() - w0 < seconds) {
    run(k);
    steps += k;
    if (k < 64) k *= 2;
  }
  const double w = now_s() - w0, c = process_cpu_s() - c0;
  const double denom = static_cast<double>(steps) * static_cast<double>(elements);
  return {1e9 * w / denom, 1e9 * c / denom};
}

void fix_bottom(const Model& m, Stepper& s, int set) {
  std::vector<std::int32_t> bottom;
  const double z0 = m.bounds_m.min().z();
  for (std::size_t i = 0; i < m.mesh.nodes_m.size(); ++i) {
    if (m.mesh.nodes_m[i].z() < z0 + 1e-9) bottom.push_back(static_cast<std::int32_t>(i));
  }
  (void)s.fix_at_rest(set, bottom, kAllAxes);
}

}  // namespace

void run_benchmark(std::ostream& out, const BenchmarkOptions& options) {
  out << std::fixed;
  out << "tissuetrack fem bench: TLED Saint-Venant-Kirchhoff, kidney material, structured box meshes\n";
  out << "ns per element-step (wall; cpu = CPU time of all threads per element-step)\n";
  out << std::setw(9) << "elements" << std::setw(12) << "1 thread" << std::setw(12) << "2 threads"
      << std::setw(12) << "scalar AoS" << std::setw(14) << "AoS/2thr" << std::setw(12) << "cpu 1thr"
      << std::setw(12) << "cpu 2thr" << "\n";
  std::vector<int> sizes = {9, 15};
  if (options.large) sizes.push_back(26);
  for (const int n : sizes) {
    const Model m = build_model("box", box_mesh({0.05, 0.05, 0.05}, n, n, n), kKidney, {});
    const std::size_t ne = m.mesh.tets.size();
    Timing t[2];
    for (int threads = 1; threads <= 2; ++threads) {
      StepperConfig cfg;
      cfg.threads = threads;
      cfg.sets = {{"support", m.mesh.nodes_m.size()}};
      Stepper s;
      s.configure(m, cfg);
      fix_bottom(m, s, 0);
      s.add_velocity(static_cast<std::int32_t>(m.mesh.nodes_m.size() - 1), Eigen::Vector3f(0.01f, 0, 0));
      t[threads - 1] = time_steps([&](int k) { (void)s.step_n(k); }, ne, options.seconds_per_case);
    }
    ReferenceStepper<float> ref(m, m.time_step_s, 0.0);
    ref.prescribe(0, kAllAxes, Eigen::Vector3f::Zero());
    const Timing r = time_steps(
        [&](int k) {
          for (int i = 0; i < k; ++i) ref.step();
        },
        ne, options.seconds_per_case);
    out << std::setw(9) << ne << std::setprecision(2) << std::setw(12) << t[0].wall_ns
        << std::setw(12) << t[1].wall_ns << std::setw(12) << r.wall_ns << std::setw(13)
        << r.wall_ns / t[1].wall_ns << "x" << std::setw(12) << t[0].cpu_ns << std::setw(12)
        << t[1].cpu_ns << "\n";
    out.flush();
  }

  // Settling: a kidney-sized ellipsoid (110 x 60 x 40 mm) on its flattened bottom, indented 4 mm.
  const Model k = build_model("kidney", ellipsoid_mesh({0.055, 0.03, 0.02}, 14), kKidney, {});
  std::vector<std::int32_t> bottom, tool;
  const double z0 = k.bounds_m.min().z(), z1 = k.bounds_m.max().z();
  for (std::size_t i = 0; i < k.mesh.nodes_m.size(); ++i) {
    const auto& x = k.mesh.nodes_m[i];
    if (x.z() < z0 + 1e-9) bottom.push_back(static_cast<std::int32_t>(i));
    if (x.z() > z1 - 1e-9 && std::hypot(x.x(), x.y()) < 0.008) tool.push_back(static_cast<std::int32_t>(i));
  }
  auto make = [&](Stepper& s, int ramp) {
    StepperConfig cfg;
    cfg.threads = 2;
    cfg.ramp_steps = ramp;
    cfg.sets = {{"support", bottom.size()}, {"tool", tool.size()}};
    s.configure(k, cfg);
    (void)s.fix_at_rest(0, bottom, kAllAxes);
    std::vector<NodeTarget> t;
    for (auto n : tool) t.push_back({n, (k.mesh.nodes_m[n] - Eigen::Vector3d(0, 0, 0.004)).cast<float>(), kAxisZ});
    (void)s.set_targets(1, t);
  };
  Stepper probe;
  make(probe, 1);
  const double dt = probe.time_step_s();
  const int ramp = static_cast<int>(std::max(50.0, 4.0 * M_PI / probe.damping_per_s() / dt));
  Stepper ref;
  make(ref, ramp);
  while (ref.stats().step < 400000 && (ref.stats().step < ramp || ref.stats().residual > 2e-6)) {
    if (!ref.step_n(100)) break;
  }
  std::vector<Eigen::Vector3f> u_ref(ref.displacements_m().begin(), ref.displacements_m().end());
  float u_max = 0.0f;
  for (const auto& u : u_ref) u_max = std::max(u_max, u.norm());
  Stepper s;
  make(s, ramp);
  const double w0 = now_s();
  std::int64_t settled_at = -1;
  while (s.stats().step < ref.stats().step) {
    if (!s.step_n(10)) break;
    float err = 0.0f;
    const auto d = s.displacements_m();
    for (std::size_t i = 0; i < d.size(); ++i) err = std::max(err, (d[i] - u_ref[i]).norm());
    if (err <= 1e-3f * u_max) {
      settled_at = s.stats().step;
      break;
    }
  }
  const double wall = now_s() - w0;
  out << "\nsettle: kidney-sized ellipsoid 110x60x40 mm, " << k.mesh.tets.size() << " elements, "
      << k.mesh.nodes_m.size() << " nodes, 4 mm indentation, 2 threads\n";
  out << std::setprecision(3) << "  time step " << dt * 1e3 << " ms, damping " << s.damping_per_s()
      << " 1/s, ramp " << ramp << " steps; reference settled to residual " << std::scientific
      << ref.stats().residual << std::fixed << " after " << ref.stats().step << " steps\n";
  if (settled_at < 0) {
    out << "  did not reach 0.1% of the largest displacement (" << u_max * 1e3 << " mm)\n";
  } else {
    out << "  within 0.1% of the largest displacement (" << u_max * 1e3 << " mm) after " << settled_at
        << " steps = " << static_cast<double>(settled_at) * dt << " s simulated, " << wall * 1e3
        << " ms wall (including the per-10-step error check), tool force "
        << s.reaction_n(1).z() * 1e3 << " mN\n";
  }
}

}  // namespace tt::fem
