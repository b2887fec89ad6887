// fem_step_bench MODEL.ttm [threads] [steps]: ns per element-step of the stepper on one model file
// (best of 2 ms batches and the median), for profiling with perf. Prints figures, asserts nothing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <time.h>

#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/stepper.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fem_step_bench MODEL.ttm [threads] [steps]\n");
    return 2;
  }
  try {
    const tt::fem::Model m = tt::fem::load_model(argv[1]);
    const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
    const int steps = argc > 3 ? std::atoi(argv[3]) : 5000;
    const auto* fixed = m.find_set("fixed");
    tt::fem::StepperConfig cfg;
    cfg.threads = threads;
    cfg.sets = {{"support", fixed ? fixed->nodes.size() : 0}};
    tt::fem::Stepper s;
    s.configure(m, cfg);
    if (fixed) (void)s.fix_at_rest(0, fixed->nodes, tt::fem::kAllAxes);
    s.add_velocity(static_cast<std::int32_t>(m.mesh.nodes_m.size() / 2), Eigen::Vector3f(0.01f, 0, 0));
    (void)s.step_n(20);
    auto cpu_s = [] {
      timespec t{};
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
      return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
    };
    const double c0 = cpu_s();
    std::vector<double> batch;
    const int k = 20;
    for (int done = 0; done < steps; done += k) {
      const auto t0 = std::chrono::steady_clock::now();
      (void)s.step_n(k);
      batch.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / k);
    }
    const double cpu = cpu_s() - c0;
    std::sort(batch.begin(), batch.end());
    const double ne = static_cast<double>(m.mesh.tets.size());
    std::printf("%zu elements, %d threads: best %.2f ns, median %.2f ns, process CPU %.2f ns per "
                "element-step (%s)\n",
                m.mesh.tets.size(), threads, 1e9 * batch.front() / ne, 1e9 * batch[batch.size() / 2] / ne,
                1e9 * cpu / (static_cast<double>(batch.size()) * k * ne),
                s.stats().valid ? "valid" : "INVALID");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fem_step_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
