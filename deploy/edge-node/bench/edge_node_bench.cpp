// Edge-node benchmark: the kidney model at about 5k, 20k and 50k tetrahedra through the whole node
// on the simulated kidney recording: --fast throughput (frames/s) and live-mode latency at 30 fps.
// Prints figures and the largest model whose live p99 stays inside one frame (33 ms); asserts
// nothing. Usage: edge_node_bench [recording_dir] [live_seconds]
//   (default recording: $TT_RECORDING, else <build>/recordings/kidney from the sim_recordings fixture)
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

namespace fs = std::filesystem;
using namespace tt;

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
    std::size_t tets;
    double fast_fps, p50, p99, max, miss, fem_p99;
  };
  std::vector<Row> rows;
  // TetGen with the shipped quality bound gives 2.6 (coarse) to 1.55 (fine) elements per
  // (volume / max volume) on the kidney phantom; the divisors below aim at about 5k, 20k and 50k.
  const std::pair<double, double> sizes[] = {{5000.0, 1900.0}, {20000.0, 11400.0}, {50000.0, 32300.0}};
  for (const auto& [target, divisor] : sizes) {
    const fs::path model_file = work / ("kidney_d" + std::to_string(static_cast<int>(divisor)) + ".ttm");
    if (!fs::exists(model_file)) {
      fem::PrepareOptions po = fem::load_prepare_options(cfg);
      po.material = fem::load_material("kidney", cfg);
      po.id = "kidney";
      po.auto_volume_divisor = divisor;
      fem::save_model(model_file, fem::prepare_model(cfg / "phantoms" / "kidney.off", po));
    }
    Row row{};
    for (int live = 0; live < 2; ++live) {
      edge_node::RunOptions o;
      o.config = edge_node::load_node_config(edge_node::default_node_config_file(), cfg);
      o.config.model = model_file;
      o.config.tissue = "kidney";
      o.config.dds = false;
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
        for (const auto& t : r.tasks)
          if (t.name == "fem_step") row.fem_p99 = t.exec_p99_ms;
      }
    }
    rows.push_back(row);
    std::printf("kidney %6zu tets: fast %7.1f frames/s | live p50 %6.2f  p99 %6.2f  max %7.2f ms  misses %6.2f %%  fem_step p99 %.3f ms\n",
                row.tets, row.fast_fps, row.p50, row.p99, row.max, 100 * row.miss, row.fem_p99);
    std::fflush(stdout);
  }
  std::size_t largest = 0;
  for (const auto& r : rows)
    if (r.p99 <= 33.0 && r.miss <= 0.005) largest = std::max(largest, r.tets);
  if (largest) {
    std::printf("largest model keeping 30 Hz (live p99 <= 33 ms, misses <= 0.5 %%): %zu tetrahedra\n", largest);
  } else {
    std::printf("no model size kept 30 Hz on this machine\n");
  }
  std::printf("ratio: fast-mode throughput of the smallest vs the largest model %.2f\n",
              rows.back().fast_fps > 0 ? rows.front().fast_fps / rows.back().fast_fps : 0.0);
  return 0;
}
