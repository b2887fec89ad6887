// Edge-node benchmark: the kidney model at about 5k to 50k tetrahedra through the whole node on the
// simulated kidney recording: --fast throughput (frames/s) and live-mode figures at 30 fps.
// For each size the FEM budget is sized to the model as an integrator would: the shipped node's
// FEM threads and frame budget (node.yaml: fem.threads, max_relax_ticks), and as many TLED steps
// per tick as fit node.fem's share of the tick (measured on this machine with those threads).
// The label models belong to the shipped meshes, so every size runs without one: the force shown
// is the raw reaction. Prints the table and the largest model that keeps the node's targets at
// 30 Hz (live p99 <= 33 ms, misses <= 0.5 %, >= 99 % of frames with a trusted force, force RMS
// <= 10 % of the peak, vertex error mean <= 0.5 mm and max <= 3 mm); asserts nothing.
// A size counts only when it meets them on every recording given.
// Usage: edge_node_bench [recording_dir[,recording_dir...]] [live_seconds] [volume divisors, e.g. 12500,32300]
//   (default: $TT_RECORDING, else <build>/recordings/kidney and kidney_heldout from the
//   sim_recordings fixture)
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
constexpr double kFemShareOfTick = 0.78;     // the shipped 32 steps of the 6k kidney on 2 threads: 2.3-2.4 ms of 3.33 ms in the node

// Median time of one quasi-static step of `model` on `threads` threads with its support held, s.
double step_time_s(const fem::Model& model, int threads) {
  fem::StepperConfig c;
  c.threads = threads;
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

// "a,b,c" -> {"a", "b", "c"}.
std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> out;
  for (std::string rest = list; !rest.empty();) {
    const std::size_t comma = rest.find(',');
    out.push_back(rest.substr(0, comma));
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
  }
  return out;
}

int main(int argc, char** argv) {
  std::vector<std::string> recordings;
  if (argc > 1) {
    recordings = split_list(argv[1]);
  } else if (const char* env = std::getenv("TT_RECORDING")) {
    recordings = {env};
  } else {
    recordings = {TT_DEFAULT_RECORDING, std::string(TT_DEFAULT_RECORDING) + "_heldout"};
  }
  const double live_s = argc > 2 ? std::atof(argv[2]) : 10.0;
  for (const auto& rec : recordings) {
    if (!fs::exists(fs::path(rec) / "rgb.txt")) {
      std::printf("edge_node_bench: no kidney recording at %s (record one: tissuetrack record --source sim:kidney --out DIR)\n",
                  rec.c_str());
      return 0;
    }
  }
  const fs::path cfg = config::default_config_dir();
  const fs::path work = fs::temp_directory_path() / "tt_edge_node_bench";
  fs::create_directories(work);
  struct Row {
    std::string recording;
    std::size_t tets = 0;
    int steps_per_tick = 0, ticks = 0;
    double step_ms = 0, fast_fps = 0, p50 = 0, p99 = 0, max = 0, miss = 0, fem_p99 = 0, trusted = 0;
    bool accuracy = false;  // the recording has truth: the errors below were measured
    double force_rms = 0, vertex_mean_mm = 0, vertex_max_mm = 0;  // force RMS as a share of the peak true force
    edge_node::ForceTrust force;  // live run: why frames had no force
    std::uint64_t fem_resets = 0;
  };
  std::vector<Row> rows;
  // TetGen with the shipped quality bound gives 2.6 (coarse) to 1.55 (fine) elements per
  // (volume / max volume) on the kidney phantom; the divisors below give the shipped model
  // (config/prepare.yaml: 2500, about 6k) and about 10k, 15k, 21k and 50k.
  std::vector<double> divisors = {2500.0, 4800.0, 8000.0, 12500.0, 32300.0};
  if (argc > 3) {  // a subset, e.g. "12500,32300"
    divisors.clear();
    for (const auto& d : split_list(argv[3])) divisors.push_back(std::atof(d.c_str()));
  }
  const edge_node::NodeConfig shipped = edge_node::load_node_config(edge_node::default_node_config_file(), cfg);
  std::printf("FEM budget per model: %d threads (node.fem.threads), steps per tick = %.0f %% of the %.2f ms tick / step "
              "time on them; %d ticks per frame at most (node.fem.max_relax_ticks); no label model (raw reaction)\n",
              shipped.fem.threads, 100 * kFemShareOfTick, 1e3 * kTickS, shipped.fem.max_relax_ticks);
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
    const fem::Model model = fem::load_model(model_file);
    const double step_s = step_time_s(model, shipped.fem.threads);
    for (const auto& rec : recordings) {
      Row row{};
      row.recording = fs::path(rec).filename().string();
      row.step_ms = 1e3 * step_s;
      row.steps_per_tick = std::max(1, static_cast<int>(kFemShareOfTick * kTickS / step_s));
      row.ticks = shipped.fem.max_relax_ticks;
      for (int live = 0; live < 2; ++live) {
        edge_node::RunOptions o;
        o.config = shipped;
        o.config.model = model_file;
        o.config.label_model = work / "no-label-model.yaml";  // absent: labels UNKNOWN, the raw force shown
        o.config.tissue = "kidney";
        o.config.dds = false;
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
          if (r.accuracy.present && r.accuracy.peak_true_force_n > 0) {
            row.accuracy = true;
            row.force_rms = r.accuracy.force_rms_n / r.accuracy.peak_true_force_n;
            row.vertex_mean_mm = r.accuracy.mean_vertex_error_mm;
            row.vertex_max_mm = r.accuracy.max_vertex_error_mm;
          }
        }
      }
      rows.push_back(row);
      std::printf("%-14s kidney model %6zu tets: step %.3f ms, %3d steps/tick x %d ticks | fast %6.1f frames/s | live p50 %6.2f  p99 %6.2f  "
                  "max %7.2f ms  misses %6.2f %%  trusted force %6.2f %% (none: %llu SAFE, %llu unsettled; %llu FEM resets)  "
                  "force RMS %.1f %% of peak  vertex mean %.2f max %.2f mm  fem_step p99 %.3f ms\n",
                  row.recording.c_str(), row.tets, row.step_ms, row.steps_per_tick, row.ticks, row.fast_fps, row.p50, row.p99,
                  row.max, 100 * row.miss,
                  100 * row.trusted, static_cast<unsigned long long>(row.force.safe), static_cast<unsigned long long>(row.force.unsettled),
                  static_cast<unsigned long long>(row.fem_resets), 100 * row.force_rms, row.vertex_mean_mm, row.vertex_max_mm,
                  row.fem_p99);
      std::fflush(stdout);
    }
  }
  const auto meets = [](const Row& r) {
    return r.p99 <= 33.0 && r.miss <= 0.005 && r.trusted >= 0.99 && r.accuracy && r.force_rms <= 0.10 &&
           r.vertex_mean_mm <= 0.5 && r.vertex_max_mm <= 3.0;
  };
  std::size_t largest = 0;
  for (const auto& r : rows) {
    bool everywhere = true;  // this size on every recording
    for (const auto& o : rows) everywhere = everywhere && (o.tets != r.tets || meets(o));
    if (everywhere) largest = std::max(largest, r.tets);
  }
  if (largest) {
    std::printf("largest model keeping 30 Hz with a trusted force on all %zu recordings (live p99 <= 33 ms, misses <= 0.5 %%, "
                "trusted >= 99 %%, force RMS <= 10 %%, vertex error mean <= 0.5 mm, max <= 3 mm): %zu tetrahedra\n",
                recordings.size(), largest);
  } else if (!rows.empty() && !rows.front().accuracy) {
    std::printf("the recording has no truth (truth/ with a tool force): force and vertex errors not measured, no size judged\n");
  } else {
    std::printf("no model size kept 30 Hz with a trusted force on this machine\n");
  }
  const Row* last = rows.empty() ? nullptr : &rows.front();  // the largest size on the first recording
  for (const auto& r : rows)
    if (r.recording == rows.front().recording) last = &r;
  std::printf("ratio: fast-mode throughput of the smallest vs the largest model %.2f\n",
              last != nullptr && last->fast_fps > 0 ? rows.front().fast_fps / last->fast_fps : 0.0);
  return 0;
}
