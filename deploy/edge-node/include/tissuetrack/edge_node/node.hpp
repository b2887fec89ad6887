#pragma once
// The real-time edge node: capture, pose + correspondences, the FEM stepper, labelling and health as
// tasks of the rt scheduler (config/tasks.yaml), DDS publishing and everything a person looks at
// (report.json, summary table, overlays, plot) on non-real-time threads.
//
//   capture (every tick)   source.read() into a frame pool; a frame vision has not taken yet is
//                          replaced by the newer one and counted dropped (never queued)
//   pose, correspondence   newest frame -> camera pose -> FEM targets -> latest-value hand-off
//   fem_step (every tick)  takes the newest targets if any, then a fixed budget of TLED steps; never
//                          waits for vision; snapshots its outputs for labelling
//   labelling (every tick) labels a frame once the FEM has settled on its targets (or after
//                          max_relax_ticks), health state, hand-off to the publisher and the observer
//   health (1 Hz)          NodeHealth with per-task statistics
//
// Each task is a stage object of its own (src/*_stage.hpp); run_node is the composition root that
// wires them. configure/run allocate; the task bodies are noexcept and allocation-free after
// warm-up (tests: allocation test over a whole replay).
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "tissuetrack/edge_node/health_rule.hpp"
#include "tissuetrack/edge_node/node_config.hpp"
#include "tissuetrack/frame/frame_source.hpp"

namespace tt::rt { class Clock; }

namespace tt::edge_node {

// Called around every run of a task, on the thread that runs it; must be noexcept and cheap.
class TaskProbe {
 public:
  virtual ~TaskProbe() = default;
  virtual void before(std::uint32_t task_index, std::uint64_t tick) noexcept = 0;
  virtual void after(std::uint32_t task_index, std::uint64_t tick) noexcept = 0;
};

struct RunOptions {
  NodeConfig config;
  std::string source;              // "replay:DIR", "sim:SCENE", ... or a recording directory
  double duration_s = 0.0;         // 0: until the source ends
  bool fast = false;               // manual clock, stepped, as fast as possible, bit-identical
  bool loop = false;               // replay: start again at the end (timestamps keep increasing)
  bool preload = false;            // replay: decode the recording into memory first (PreloadedSource)
  std::filesystem::path out_dir;   // report.json, timeline.csv, overlays/, plot.png ("" : none)
  int fem_threads = 0;             // > 0 overrides config.fem.threads
  int domain_id = -1;              // >= 0 overrides the DDS domain of publish.yaml
  bool realtime_setup = true;      // try mlockall / SCHED_FIFO / affinity (live mode)
  // Tests: builds the source (not opened) on the node's clock instead of `source` (e.g. a replay
  // with faults injected); the recording directory (board, truth, scene) is still taken from `source`.
  std::function<std::unique_ptr<frame::FrameSource>(const rt::Clock& clock, bool fast, bool loop)> make_source;
  // Test hook: called around every task run, on the task's thread (allocation tests).
  class TaskProbe* probe = nullptr;
  std::FILE* log = stdout;         // progress and the summary table (nullptr: silent)
};

struct TaskFigures {
  std::string name;
  std::uint64_t runs = 0, overruns = 0, deadline_misses = 0, skipped = 0;
  double exec_p50_ms = 0, exec_p99_ms = 0, exec_max_ms = 0;
};

struct Accuracy {
  bool present = false;
  std::uint64_t frames = 0;              // frames compared with the truth
  double mean_vertex_error_mm = 0.0;     // over surface vertices and frames
  double max_vertex_error_mm = 0.0;
  double rest_mapping_mm = 0.0;          // mean distance of the vertex pairing at rest (floor of the error)
  std::uint64_t labelled_frames = 0;     // frames with a known level and a true force
  double labelling_error = 0.0;          // fraction of those whose level differs from the true level
  double force_rms_n = 0.0;              // published force vs |true tool force|
  std::uint64_t force_frames = 0;
  double peak_true_force_n = 0.0;        // largest |true tool force| of the frames compared
};

// How many processed frames carried a trusted force, and why the others did not (each frame
// counted once, under the first reason that applies in this order).
struct ForceTrust {
  std::uint64_t trusted = 0;
  std::uint64_t safe = 0;         // SAFE state (camera lost or failed): no force, label UNKNOWN
  std::uint64_t fem_invalid = 0;  // the FEM state was invalid (inverted, diverging, ...)
  std::uint64_t no_targets = 0;   // no usable correspondences or tool targets: the shape was held
  std::uint64_t unsettled = 0;    // the FEM had not settled within the frame's budget
  std::uint64_t refused = 0;      // the label model refused the frame (its features out of range, ...)
};

struct RunReport {
  std::string source;
  std::string mode;                      // "live" or "fast"
  std::string model_id;
  std::size_t model_elements = 0, model_nodes = 0, surface_vertices = 0;
  int fem_threads = 1;
  int steps_per_tick = 0;
  bool tool_kinematics = false;    // the robot's tool pose drives the surface under the tool (decision 0459)
  // The robot's tool pose as the depth camera corrected it (decision 0462), at the end of the run:
  // on, the instrument's place relative to its kinematic pose (tool frame, mm), and whether it is
  // applied (within tool_registration.max_offset_m).
  bool tool_registration = false;
  std::array<double, 3> tool_offset_mm{0.0, 0.0, 0.0};
  bool tool_offset_applied = false;
  double wall_s = 0.0, run_s = 0.0;      // wall time; node time (manual clock in fast mode)
  std::int64_t start_ns = 0;             // the run's start on the node's clock (CLOCK_MONOTONIC live); timeline.csv's run_s counts from it
  std::uint64_t frames_in = 0;           // delivered by the source
  std::uint64_t frames_processed = 0;    // labelled and handed off for publishing
  std::uint64_t frames_dropped = 0;      // replaced before vision took them (not queued)
  std::uint64_t frames_superseded = 0;   // targets replaced before the FEM took them
  std::uint64_t startup_skipped = 0;     // captured before the node's first tick (not counted in)
  std::uint64_t source_dropped = 0;      // lost or corrupt frames the source reported
  std::uint64_t source_late = 0;
  std::uint64_t frames_late = 0;         // handed off after capture + frame deadline
  double deadline_miss_fraction = 0.0;   // (late + dropped) / frames in
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  double fps = 0.0;                      // processed frames per wall second
  std::vector<TaskFigures> tasks;
  std::uint64_t pose_valid = 0, pose_invalid = 0, held_frames = 0, unsettled = 0;
  std::uint64_t fem_invalid = 0, fem_resets = 0;
  std::uint64_t fem_ticks = 0, fem_idle_ticks = 0;  // fem_step runs, and those that did not step (settled)
  std::uint64_t camera_lost_events = 0, safe_entries = 0, degraded_entries = 0, recoveries = 0;
  std::uint64_t safe_exits = 0;  // SAFE left for DEGRADED or RUNNING: labels computed again (recoveries: back to RUNNING)
  std::uint64_t unknown_labels = 0, safe_unknown_published = 0;
  std::array<std::uint64_t, 5> level_counts{};  // risk-free .. risk, unknown
  ForceTrust force;
  std::string label_model;                      // file, or "" when labels are UNKNOWN("no label model")
  std::string label_model_refused;              // file and why, when the one found was trained with another FEM model
  std::uint64_t digest = 0;                     // FNV-1a 64 over every published output
  std::uint64_t published_outputs = 0;
  bool dds = false;
  std::uint64_t dds_written = 0, dds_dropped = 0;
  // CameraImage (publish.camera_image): JPEGs sent, their size as sent, mean bytes, encode time.
  struct CameraImages {
    std::uint64_t sent = 0;
    std::uint32_t width = 0, height = 0;
    double mean_bytes = 0.0, encode_mean_ms = 0.0, encode_max_ms = 0.0;
    int encoder_nice = 0;
  } camera_images;
  Accuracy accuracy;
  std::vector<std::string> rt_setup;            // what the OS allowed and refused
  std::string stop_reason;                      // "end of stream", "duration", "signal", ...
  int exit_code = 0;
  std::vector<std::string> outputs;             // files written
  std::vector<std::string> output_errors;       // outputs that could not be written, and why (exit code 1)
};

// Runs the node to completion (source end, duration, request_stop() or a fatal fault) and writes
// the outputs. Throws tt::config::ConfigError / std::runtime_error for configuration problems
// found before the run starts; faults during the run are in the report (exit_code != 0).
RunReport run_node(RunOptions& options);

// Where prepared models and the demo recording are cached: $XDG_CACHE_HOME/tissuetrack, else
// ~/.cache/tissuetrack, else a directory under the system's temporary directory.
std::filesystem::path cache_dir();
// A cached product (a prepared model, the demo's recording) is current while it exists and is at
// least as new as every input it was made from (an input that cannot be read does not count).
bool cache_is_current(const std::filesystem::path& cached, std::initializer_list<std::filesystem::path> inputs);

// Async-signal-safe: asks a running node to stop cleanly (report and outputs are written).
void request_stop() noexcept;
// Clears a previous request (tests running several nodes in one process).
void clear_stop_request() noexcept;

// The replay source the node uses for a recording (from the source factory): paced at its
// timestamps on `clock`; in fast mode read() waits for the decoder so a run repeats exactly; with
// `preload` decoded into memory first (replay::PreloadedSource). For tests that wrap it.
std::unique_ptr<frame::FrameSource> make_replay_source(const std::filesystem::path& dir, const rt::Clock& clock,
                                                       bool fast, bool loop, bool preload = false);

// Writes report.json; prints the summary table.
void write_report_json(const RunReport& r, const std::filesystem::path& file);
void print_summary(const RunReport& r, std::FILE* out);

}  // namespace tt::edge_node
