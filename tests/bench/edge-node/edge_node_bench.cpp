// Edge-node benchmark: the kidney model at about 5k to 50k tetrahedra through the whole node on the
// simulated kidney recording: --fast throughput (frames/s) and live-mode figures at 30 fps.
// For each size the FEM budget is sized to the model as an integrator would: the TLED steps per
// tick that fit node.fem's share of the tick (measured on this machine, one FEM thread), and as many
// ticks per frame as the frame deadline leaves after vision. Prints the table and the largest model
// that keeps 30 Hz with a trusted force (live p99 <= 33 ms, misses <= 0.5 %, >= 99 % of frames with
// a trusted force); asserts nothing. Usage: edge_node_bench [recording_dir] [live_seconds]
//   (default recording: $TT_RECORDING, else <build>/recordings/kidney from the sim_recordings fixture)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/fem/material_library.hpp"
#include "tissuetrack/fem/model_file.hpp"
#include "tissuetrack/fem/prepare.hpp"
#include "tissuetrack/fem/stepper.hpp"

namespace fs = std::filesystem;
using namespace tt;

namespace {

constexpr double kTickS = 1.0 / 300.0;       // the fem_step task's period (config/tasks.yaml)
constexpr double kFemShareOfTick = 0.78;     // the shipped 24 steps of the 6k kidney: 2.6 ms of 3.33 ms
constexpr double kVisionAndHandoffS = 0.012; // capture to targets (pose ~4 ms), tick alignment and hand-off, p99
constexpr double kFrameS = 1.0 / 30.0;

// Median time of one single-threaded quasi-static step of `model` with its support held, s.
double step_time_s(const fem::Model& model) {
  fem::StepperConfig c;
  c.threads = 1;
  c.relaxation = fem::Relaxation::kQuasiStatic;
  if (const fem::NodeSet* support = model.find_set("fixed")) c.quasi_static.held_nodes = support->nodes;
  fem::Stepper s;
  s.configure(model, c);
  std::vector<double> t;
  for (int i = 0; i < 7; ++i) {
    const auto a = std::chrono::steady_clock::now();
    (void)s.step_n(50);
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count() / 50);
  }
  std::nth_element(t.begin(), t.begin() + 3, t.end());
  return t[3];
}

}  // namespace

int main(int argc, char** argv) {
  std::string rec = argc > 1 ? argv[1] : (std::getenv("TT_RECORDING") ? std::getenv("TT_RECORDING") : TT_DEFAULT_RECORDING);
  const double live_s = argc > 2 ? std::atof(argv[2]) : 10.0;
  if (!fs::exists(fs::path(rec) / "rgb.txt")) {
    std::printf("edge_node_bench: no kidney recording at %s (record one: tissuetrack record --source sim:kidney --out DIR)\n", rec.c_str());
    return 0;
  }
  const fs::path cfg = config::default_config_dir();
  const fs::path work = fs::temp_directory_path() / "tt_edge_node_bench";
  fs::create_directories(work);
  struct Row {
    std::size_t tets = 0;
    int steps_per_tick = 0, ticks = 0;
    double step_ms = 0, fast_fps = 0, p50 = 0, p99 = 0, max = 0, miss = 0, fem_p99 = 0, trusted = 0;
    edge_node::ForceTrust force;  // live run: why frames had no force
    std::uint64_t fem_resets = 0;
  };
  std::vector<Row> rows;
  // TetGen with the shipped quality bound gives 2.6 (coarse) to 1.55 (fine) elements per
  // (volume / max volume) on the kidney phantom; the divisors below aim at about 5k, 10k, 15k, 20k
  // and 50k.
  const double divisors[] = {1900.0, 4800.0, 8000.0, 11400.0, 32300.0};
  const int max_ticks = static_cast<int>((kFrameS - kVisionAndHandoffS) / kTickS);
  std::printf("FEM budget per model: steps per tick = %.0f %% of the %.2f ms tick / step time (1 thread); "
              "%d ticks per frame at most (%.0f ms frame - %.0f ms vision and hand-off)\n",
              100 * kFemShareOfTick, 1e3 * kTickS, max_ticks, 1e3 * kFrameS, 1e3 * kVisionAndHandoffS);
  for (const double divisor : divisors) {
    const fs::path model_file = work / ("kidney_v2_d" + std::to_string(static_cast<int>(divisor)) + ".ttm");
    // A model kept from an earlier run is used only while it is of the material configured now
    // (an SVK model of a tissue now tracked neo-Hookean goes invalid on the deep presses).
    const fem::Material material = fem::load_material("kidney", cfg);
    if (!fs::exists(model_file) || !fem::load_model(model_file).material.same_constants(material)) {
      fem::PrepareOptions po = fem::load_prepare_options(cfg);
      po.material = material;
      po.id = "kidney";
      po.auto_volume_divisor = divisor;
      fem::save_model(model_file, fem::prepare_model(cfg / "phantoms" / "kidney.off", po));
    }
    Row row{};
    const fem::Model model = fem::load_model(model_file);
    const double step_s = step_time_s(model);
    row.step_ms = 1e3 * step_s;
    row.steps_per_tick = std::max(1, static_cast<int>(kFemShareOfTick * kTickS / step_s));
    row.ticks = max_ticks;
    for (int live = 0; live < 2; ++live) {
      edge_node::RunOptions o;
      o.config = edge_node::load_node_config(edge_node::default_node_config_file(), cfg);
      o.config.model = model_file;
      o.config.tissue = "kidney";
      o.config.dds = false;
      o.config.fem.threads = 1;
      o.config.fem.steps_per_tick = row.steps_per_tick;
      o.config.fem.max_relax_ticks = row.ticks;
      o.source = "replay:" + rec;
      o.fast = live == 0;
      o.loop = live == 1;
      o.preload = true;  // raw frames from memory, as from a camera driver
      o.duration_s = live ? live_s : 0.0;
      o.log = nullptr;
      const edge_node::RunReport r = edge_node::run_node(o);
      row.tets = r.model_elements;
      if (!live) {
        row.fast_fps = r.fps;
      } else {
        row.p50 = r.latency_p50_ms;
        row.p99 = r.latency_p99_ms;
        row.max = r.latency_max_ms;
        row.miss = r.deadline_miss_fraction;
        row.trusted = r.frames_processed ? static_cast<double>(r.force.trusted) / static_cast<double>(r.frames_processed) : 0.0;
        row.force = r.force;
        row.fem_resets = r.fem_resets;
        for (const auto& t : r.tasks)
          if (t.name == "fem_step") row.fem_p99 = t.exec_p99_ms;
      }
    }
    rows.push_back(row);
    std::printf("kidney %6zu tets: step %.3f ms, %3d steps/tick x %d ticks | fast %6.1f frames/s | live p50 %6.2f  p99 %6.2f  "
                "max %7.2f ms  misses %6.2f %%  trusted force %6.2f %% (none: %llu SAFE, %llu unsettled; %llu FEM resets)  "
                "fem_step p99 %.3f ms\n",
                row.tets, row.step_ms, row.steps_per_tick, row.ticks, row.fast_fps, row.p50, row.p99, row.max, 100 * row.miss,
                100 * row.trusted, static_cast<unsigned long long>(row.force.safe), static_cast<unsigned long long>(row.force.unsettled),
                static_cast<unsigned long long>(row.fem_resets), row.fem_p99);
    std::fflush(stdout);
  }
  std::size_t largest = 0;
  for (const auto& r : rows)
    if (r.p99 <= 33.0 && r.miss <= 0.005 && r.trusted >= 0.99) largest = std::max(largest, r.tets);
  if (largest) {
    std::printf("largest model keeping 30 Hz with a trusted force (live p99 <= 33 ms, misses <= 0.5 %%, trusted >= 99 %%): %zu tetrahedra\n",
                largest);
  } else {
    std::printf("no model size kept 30 Hz with a trusted force on this machine\n");
  }
  std::printf("ratio: fast-mode throughput of the smallest vs the largest model %.2f\n",
              rows.back().fast_fps > 0 ? rows.front().fast_fps / rows.back().fast_fps : 0.0);
  return 0;
}
