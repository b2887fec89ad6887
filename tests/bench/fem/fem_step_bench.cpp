// fem_step_bench MODEL [threads] [steps] [max_tet_volume_m3]: ns per element-step of the stepper on
// one model (best of 2 ms batches and the median), for profiling with perf. Prints figures, asserts
// nothing. MODEL is a model file (.ttm) or a surface (.off), prepared with the shipped kidney material
// and config/prepare.yaml (max_tet_volume_m3 0 or absent: the default mesh size).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <time.h>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/stepper.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fem_step_bench MODEL.ttm|SURFACE.off [threads] [steps] [max_tet_volume_m3]\n");
    return 2;
  }
  try {
    const std::filesystem::path file = argv[1];
    tt::fem::Model m;
    if (file.extension() == ".off") {
      const auto config_dir = tt::config::default_config_dir();
      tt::fem::PrepareOptions o = tt::fem::load_prepare_options(config_dir);
      o.material = tt::fem::load_material("kidney", config_dir);
      o.meshing.max_tet_volume_m3 = argc > 4 ? std::atof(argv[4]) : 0.0;
      m = tt::fem::prepare_model(file, o);
    } else {
      m = tt::fem::load_model(file);
    }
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
