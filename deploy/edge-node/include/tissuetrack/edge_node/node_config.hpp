#pragma once
// The edge node's own configuration (config/node.yaml, section `node:`): which model, label model,
// board and task table to use, the FEM budget per tick, health thresholds and outputs. Read at
// configure time only; unknown keys are errors naming file:line.
#include <cstdint>
#include <filesystem>
#include <string>

#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/labelling/labeller.hpp"

namespace tt::edge_node {

// The FEM task's budget. What it relaxes and when a frame counts as settled (relaxation, ramp,
// support set, settle rule) is the tracker's configuration, the `tracking` section of vision.yaml,
// shared with `tissuetrack track`.
struct FemTaskConfig {
  int threads = 1;                        // stepper threads incl. the fem_step thread (1..8); overrides tracking.fem_threads
  int steps_per_tick = 24;                // TLED steps per fem_step run (the budget)
  int max_relax_ticks = 6;                // label a frame at the latest this many ticks after its targets
  // Where the stepper's other threads run (live, with real-time setup); the fem_step thread has its
  // group's CPU and priority. The workers step in lockstep with it, so a worker left at the default
  // policy stalls every step whenever a real-time task holds its CPU.
  int worker_cpu = -1;                    // -1: any CPU
  int worker_priority = 0;                // SCHED_FIFO 1..99; 0: the default policy
};

struct HealthConfig {
  double camera_lost_s = 0.5;        // no frame for this long: camera lost (SAFE)
  double camera_lost_stop_s = 0.0;   // stop with a failure after this long without frames (0: never)
  double degraded_window_s = 1.0;    // misses / no pose / unsettled within this window: DEGRADED
  double frame_deadline_s = 0.0333333;  // end-to-end: capture to hand-off for publishing
};

struct OutputConfig {
  int overlay_every_n_frames = 30;   // overlay PNG every N processed frames (0: none)
  bool plot = true;                  // plot.png of force, level and latency
  bool timeline = true;              // timeline.csv, one line per published frame
};

struct NodeConfig {
  std::filesystem::path file;        // where it was read from ("" for defaults)
  std::filesystem::path config_dir;  // shipped configuration the relative paths refer to
  std::string tissue = "auto";       // auto: the recording's scene (truth/truth.yaml), else kidney
  std::filesystem::path model;       // .ttm; empty: config/phantoms/<tissue>.off prepared into the cache
  std::filesystem::path label_model; // empty: labels/<tissue>.yaml; absent file: labels UNKNOWN
  std::filesystem::path board;       // empty: the recording's board.yaml, else config/board.yaml
  std::filesystem::path tasks;       // task table (tasks.yaml)
  std::filesystem::path vision;      // vision.yaml (pose and correspondence)
  std::filesystem::path publish;     // publish.yaml (DDS)
  bool dds = true;                   // publish over DDS
  std::string demo_scene = "kidney"; // built-in demo: this simulated scene, recorded once and cached
  double demo_duration_s = 20.0;
  FemTaskConfig fem;
  HealthConfig health;
  OutputConfig output;
  labelling::LabellerOptions labeller;
};

// Reads `file` (section `node:`); relative paths are taken relative to config_dir. Throws
// tt::config::ConfigError naming file:line and key.
NodeConfig load_node_config(const std::filesystem::path& file, const std::filesystem::path& config_dir);
// The shipped config/node.yaml.
std::filesystem::path default_node_config_file();

}  // namespace tt::edge_node
