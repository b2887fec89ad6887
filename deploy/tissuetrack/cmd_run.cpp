// tissuetrack run: the real-time edge node. Without arguments: the built-in demo (the simulated
// kidney scene, recorded once into the cache, replayed live for about 20 s).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/edge_node/node.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/sim/scene.hpp"

namespace tt::app {
namespace {

struct RunArgs {
  std::string config;
  std::string source;
  double duration_s = -1.0;
  bool fast = false;
  bool loop = false;
  bool preload = false;
  std::string out;
  int fem_threads = 0;
  int domain = -1;
  bool no_dds = false;
  bool no_rt = false;
};

void on_signal(int) { edge_node::request_stop(); }

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

constexpr std::size_t kMinDemoFrames = 30;

// Frames the recorder had written (0 when it wrote no index at all).
std::size_t recorded_frames(const std::filesystem::path& dir) {
  try {
    return tt::recording::read_index(dir / "rgb.txt").entries.size();
  } catch (const std::exception&) {
    return 0;
  }
}

// The demo recording: made once from the simulated scene with `tissuetrack record`, then reused
// while it is newer than the scene, the materials and the meshing it was made from (a recording of
// an earlier scene would show presses that scene no longer makes).
std::string demo_recording(const std::string& scene, const std::filesystem::path& config_dir) {
  const std::filesystem::path dir = edge_node::cache_dir() / "recordings" / scene;
  const tt::sim::Scene sc = tt::sim::load_scene(scene, config_dir);  // names a scene that does not exist
  if (std::filesystem::exists(dir / "rgb.txt") && std::filesystem::exists(dir / "camera.yaml")) {
    if (edge_node::cache_is_current(dir / "rgb.txt", {sc.file, sc.surface_file, config_dir / "materials.yaml",
                                                      config_dir / "prepare.yaml"})) {
      return dir.string();
    }
    std::printf("demo: the cached recording %s is older than its scene %s; recording it again\n", dir.string().c_str(),
                sc.file.string().c_str());
  }
  const std::filesystem::path tmp = dir.string() + ".partial";
  std::filesystem::remove_all(tmp);
  std::filesystem::create_directories(dir.parent_path());
  std::printf("demo: recording the simulated '%s' scene once into %s (later runs reuse it) ...\n", scene.c_str(),
              dir.string().c_str());
  std::fflush(stdout);
  char self[4096];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) throw std::runtime_error("demo: cannot find the tissuetrack executable to record the scene");
  self[n] = '\0';
  const std::string cmd = shell_quote(self) + " record --source " + shell_quote("sim:" + scene) + " --out " + shell_quote(tmp.string());
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    // The simulator stops rather than write truth it does not trust (an inverted truth element);
    // what it wrote before is a valid, shorter recording. One second of it is enough to loop.
    const std::size_t frames = recorded_frames(tmp);
    if (frames < kMinDemoFrames) {
      throw std::runtime_error("demo: recording the simulated scene failed after " + std::to_string(frames) +
                               " frames (" + cmd + "); run `tissuetrack run --source replay:DIR` on an existing recording instead");
    }
    std::printf("demo: WARNING: the simulator stopped after %zu frames (reason above); the demo loops those\n", frames);
  }
  std::filesystem::remove_all(dir);
  std::filesystem::rename(tmp, dir);
  return dir.string();
}

int run(const RunArgs& a) {
  const std::filesystem::path config_dir = tt::config::default_config_dir();
  const std::filesystem::path file = a.config.empty() ? edge_node::default_node_config_file() : std::filesystem::path(a.config);
  edge_node::RunOptions o;
  o.config = edge_node::load_node_config(file, config_dir);
  if (a.no_dds) o.config.dds = false;
  o.fast = a.fast;
  o.loop = a.loop;
  o.preload = a.preload;
  o.fem_threads = a.fem_threads;
  o.domain_id = a.domain;
  o.realtime_setup = !a.no_rt;
  o.source = a.source;
  o.duration_s = a.duration_s >= 0 ? a.duration_s : 0.0;
  if (o.source.empty()) {
    o.source = "replay:" + demo_recording(o.config.demo_scene, config_dir);
    if (a.duration_s < 0) o.duration_s = o.config.demo_duration_s;
    // The recorded scene (a few seconds) is shorter than the run asked for: it loops for the whole
    // duration (--duration 0: played once, until it ends).
    if (o.duration_s > 0) o.loop = true;
    o.preload = true;  // the recording stands in for the camera: raw frames, no PNG decoding on the way
  }
  o.out_dir = a.out.empty() ? std::filesystem::path("tissuetrack-run") : std::filesystem::path(a.out);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  edge_node::clear_stop_request();
  const edge_node::RunReport r = edge_node::run_node(o);
  edge_node::print_summary(r, stdout);
  return r.exit_code == 0 ? kExitOk : kExitFailure;
}

}  // namespace

void register_run(CLI::App& root, Action& action) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = root.add_subcommand("run", "the real-time edge node (no arguments: the built-in demo on the simulated kidney)");
  cmd->add_option("--config", args->config, "node configuration (default: config/node.yaml)");
  cmd->add_option("--source", args->source, "replay:DIR | sim:SCENE | v4l2:DEV | libcamera:ID (default: the demo recording)");
  cmd->add_option("--duration", args->duration_s, "seconds to run (default: until the source ends; the demo: node.demo.duration_s, its recording looped)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--fast", args->fast, "manual clock, as fast as the machine allows; bit-identical outputs (digest)");
  cmd->add_flag("--loop", args->loop, "replay: start again at the end");
  cmd->add_flag("--preload", args->preload, "replay: decode the recording into memory first (raw frames like a camera driver)");
  cmd->add_option("--out", args->out, "directory for report.json, timeline.csv, overlays/ and plot.png (default: tissuetrack-run)");
  cmd->add_option("--fem-threads", args->fem_threads, "FEM stepper threads (default: node.fem.threads)")->check(CLI::Range(1, 8));
  cmd->add_option("--domain", args->domain, "DDS domain id (default: publish.domain_id)")->check(CLI::Range(0, 230));
  cmd->add_flag("--no-dds", args->no_dds, "do not publish over DDS");
  cmd->add_flag("--no-rt", args->no_rt, "do not try mlockall, SCHED_FIFO or CPU affinity");
  cmd->callback([&action, args] { action = [args] { return run(*args); }; });
}

}  // namespace tt::app
