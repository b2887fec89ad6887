// The whole node on a short synthetic recording, in fast mode (manual clock): every frame through,
// the report, identical digests, faults handled with the counts they must give.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fault_source.hpp"
#include "synthetic_recording.hpp"
#include "../../../components/labelling/tests/test_models.hpp"
#include "../../../platform/service/tests/manager_socket.hpp"
#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/edge_node/node.hpp"

namespace tt::edge_node {
namespace {

constexpr int kFrames = 45;

const testing::SyntheticRecording& recording() {
  static const testing::SyntheticRecording r =
      testing::make_synthetic_recording(std::filesystem::temp_directory_path() / ("tt_node_test_" + std::to_string(::getpid())), kFrames, false);
  return r;
}

RunOptions options(const std::filesystem::path& out) {
  RunOptions o;
  o.config = load_node_config(recording().node_yaml, tt::config::default_config_dir());
  o.source = "replay:" + recording().dir.string();
  o.fast = true;
  o.out_dir = out;
  o.log = nullptr;
  return o;
}

std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(EdgeNode, FastRunProcessesEveryFrameAndWritesTheReport) {
  const auto out = recording().dir.parent_path() / "run1";
  RunOptions o = options(out);
  const RunReport r = run_node(o);
  EXPECT_EQ(r.exit_code, 0) << r.stop_reason;
  EXPECT_EQ(r.stop_reason, "end of stream");
  EXPECT_EQ(r.frames_in, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(r.frames_processed, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(r.frames_dropped + r.frames_superseded, 0u);
  EXPECT_EQ(r.pose_valid, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(r.fem_resets, 0u);
  // No label model for the slab: every level UNKNOWN, said why.
  EXPECT_EQ(r.level_counts[4], static_cast<std::uint64_t>(kFrames));
  // Every frame is counted once: with a trusted force, or under the reason it had none.
  const ForceTrust& ft = r.force;
  EXPECT_EQ(ft.trusted + ft.safe + ft.fem_invalid + ft.no_targets + ft.unsettled + ft.refused, r.frames_processed);
  EXPECT_GT(ft.trusted, 0u);
  EXPECT_EQ(ft.safe + ft.fem_invalid, 0u);
  // Settled frames leave the FEM idle until the next targets (the slab settles well within a frame).
  EXPECT_GT(r.fem_idle_ticks, 0u);
  EXPECT_LT(r.fem_idle_ticks, r.fem_ticks);
  // On the manual clock a frame is handed off a whole number of ticks after capture, within its period.
  EXPECT_GT(r.latency_p50_ms, 0.0);
  EXPECT_LE(r.latency_max_ms, 33.4);
  EXPECT_EQ(r.deadline_miss_fraction, 0.0);
  for (const auto& t : r.tasks) EXPECT_GT(t.runs, 0u) << t.name;
  const tt::json::Json json = tt::json::read_file(out / "report.json");
  for (const char* key : {"p50", "p99", "max"}) EXPECT_TRUE(json["end_to_end_latency_ms"][key].is_number()) << key;
  EXPECT_EQ(json["deadline_miss_fraction"].get<double>(), r.deadline_miss_fraction);
  EXPECT_EQ(json["frames"]["processed"].get<std::uint64_t>(), r.frames_processed);
  EXPECT_EQ(json["force"]["trusted"].get<std::uint64_t>(), r.force.trusted);
  EXPECT_EQ(json["fem"]["idle_ticks"].get<std::uint64_t>(), r.fem_idle_ticks);
  EXPECT_EQ(json["digest"].get<std::string>().size(), 16u);
  bool fem_step_listed = false;
  for (const auto& t : json["tasks"]) fem_step_listed |= t["name"] == "fem_step";
  EXPECT_TRUE(fem_step_listed) << json.dump(2);
  EXPECT_TRUE(json["output_errors"].empty()) << json.dump(2);
  bool timeline_listed = false;
  for (const auto& o : json["outputs"]) timeline_listed |= o.get<std::string>().ends_with("timeline.csv");
  EXPECT_TRUE(timeline_listed) << "outputs not listed in\n" << json.dump(2);
  EXPECT_TRUE(std::filesystem::exists(out / "plot.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "timeline.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "overlays" / "overlay_000000.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "overlays" / "overlay_000040.png"));
}

TEST(EdgeNode, TheDimpleIsSeenAsDisplacementAndForce) {
  RunOptions o = options({});
  const RunReport r = run_node(o);
  ASSERT_EQ(r.frames_processed, static_cast<std::uint64_t>(kFrames));
  // The timeline is not written without --out; the published force must not be all zero though:
  // the digest covers it, and a run with the tissue at rest gives a different digest.
  EXPECT_NE(r.digest, 0u);
  EXPECT_GT(r.published_outputs, 0u);
}

TEST(EdgeNode, TwoFastRunsAndOneOrTwoFemThreadsGiveTheSameDigest) {
  RunOptions a = options({});
  a.fem_threads = 1;
  const RunReport ra = run_node(a);
  RunOptions b = options({});
  b.fem_threads = 1;
  const RunReport rb = run_node(b);
  RunOptions c = options({});
  c.fem_threads = 2;
  const RunReport rc = run_node(c);
  ASSERT_EQ(ra.frames_processed, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(ra.digest, rb.digest);
  EXPECT_EQ(ra.published_outputs, rb.published_outputs);
  EXPECT_EQ(rc.fem_threads, 2);
  EXPECT_EQ(ra.digest, rc.digest) << "the FEM stepper is not bit-identical across thread counts";
}

TEST(EdgeNode, FaultsDegradeAndRecoverWithTheirCounts) {
  RunOptions o = options({});
  std::shared_ptr<const testing::FaultCounts> faults;
  testing::FaultPlan plan;
  plan.late_every = 9;              // frames 8, 17, 26, ... arrive 20 ms late
  plan.late_by_ns = 20'000'000;
  plan.corrupt_first = 12;          // a burst of 4 corrupt frames
  plan.corrupt_count = 4;
  plan.stall_after = 20;            // then the camera stops for 1 s (30 frames lost)
  plan.stall_ns = 1'000'000'000;
  const auto dir = recording().dir;
  o.loop = true;                    // the stall eats most of the recording; keep frames coming after it
  o.duration_s = 3.0;
  o.make_source = [&](const rt::Clock& clock, bool fast, bool loop) -> std::unique_ptr<frame::FrameSource> {
    auto s = std::make_unique<testing::FaultSource>(make_replay_source(dir, clock, fast, loop), clock, plan);
    faults = s->counts();
    return s;
  };
  const RunReport r = run_node(o);
  ASSERT_NE(faults, nullptr);
  EXPECT_EQ(faults->corrupt, 4u);
  EXPECT_EQ(r.source_dropped, 4u);
  EXPECT_GE(faults->stalled, 29u);
  EXPECT_EQ(r.camera_lost_events, 1u);        // one stall, one camera-lost event
  EXPECT_GE(r.safe_entries, 1u);              // SAFE while the camera was gone
  EXPECT_GE(r.safe_unknown_published, 10u);   // UNKNOWN kept being published in SAFE
  EXPECT_GE(r.safe_exits, 1u);                // labels computed again once the camera is back
  EXPECT_GE(r.recoveries, 1u);                // and back to RUNNING afterwards
  // A held-back frame either misses its deadline or is replaced by the next one (dropped, never
  // queued); nothing else is late or dropped.
  EXPECT_GT(r.frames_late + r.frames_dropped, 0u);
  EXPECT_LE(r.frames_late + r.frames_dropped, faults->late);
  EXPECT_GT(r.deadline_miss_fraction, 0.0);
  EXPECT_EQ(r.frames_in, r.frames_processed + r.frames_dropped + r.frames_superseded);
  EXPECT_EQ(r.exit_code, 0);
}

TEST(EdgeNode, ADivergingFemIsReportedResetAndTheLabelIsUnknownMeanwhile) {
  RunOptions o = options(recording().dir.parent_path() / "diverging");
  o.config.model = recording().dir.parent_path() / "slab_unstable.ttm";
  // Quasi-static relaxation sizes its masses for any step, so the model's too-large step diverges
  // only with the physical masses of dynamic relaxation.
  std::string vision = slurp(o.config.vision);
  ASSERT_EQ(vision.find("tracking:"), std::string::npos) << o.config.vision;
  vision += "tracking:\n  relaxation: dynamic\n";
  o.config.vision = recording().dir.parent_path() / "vision_dynamic.yaml";
  std::ofstream(o.config.vision) << vision;
  const RunReport r = run_node(o);
  EXPECT_EQ(r.exit_code, 0) << r.stop_reason;         // reported, the node keeps running
  EXPECT_GT(r.fem_invalid, 0u);
  EXPECT_GT(r.fem_resets, 0u);                        // back to rest after each invalid step
  EXPECT_GE(r.safe_entries, 1u);
  EXPECT_EQ(r.frames_processed, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(r.level_counts[4], static_cast<std::uint64_t>(kFrames));
  const std::string timeline = slurp(recording().dir.parent_path() / "diverging" / "timeline.csv");
  EXPECT_NE(timeline.find("SAFE,unknown"), std::string::npos);
  EXPECT_NE(timeline.find("FEM invalid"), std::string::npos);
}

// Stands in for SIGINT/SIGTERM: the handler of `tissuetrack run` calls request_stop(), which is
// async-signal-safe; here a task calls it on tick 400 of an endless (looped) replay.
class StopAtTick final : public TaskProbe {
 public:
  void before(std::uint32_t, std::uint64_t tick) noexcept override {
    if (tick == 400) request_stop();
  }
  void after(std::uint32_t, std::uint64_t) noexcept override {}
};

TEST(EdgeNode, AStopRequestEndsTheRunCleanlyWithTheReport) {
  const auto out = recording().dir.parent_path() / "stopped";
  RunOptions o = options(out);
  o.loop = true;  // never ends by itself
  StopAtTick probe;
  o.probe = &probe;
  clear_stop_request();
  const RunReport r = run_node(o);
  clear_stop_request();
  EXPECT_EQ(r.stop_reason, "signal");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_GE(r.frames_processed, 38u);  // 400 ticks = 40 frame periods
  EXPECT_TRUE(std::filesystem::exists(out / "report.json"));
  EXPECT_EQ(tt::json::read_file(out / "report.json")["stop_reason"], "signal");
}

TEST(EdgeNode, ABadConfigurationNamesTheFileAndKey) {
  const auto f = recording().dir.parent_path() / "bad_node.yaml";
  std::ofstream(f) << "node:\n  fem:\n    steps_per_tik: 3\n";
  try {
    (void)load_node_config(f, tt::config::default_config_dir());
    FAIL() << "an unknown key was accepted";
  } catch (const tt::config::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad_node.yaml:3"), std::string::npos) << m;
    EXPECT_NE(m.find("steps_per_tik"), std::string::npos) << m;
  }
}

// Pose hands its frame to correspondence through the vision stage's own members: a task table that
// runs them apart (other threads, or correspondence first) is refused before anything starts.
TEST(EdgeNode, ATaskTableThatSplitsTheVisionStageIsRefused) {
  std::string table = slurp(tt::config::default_config_dir() / "tasks.yaml");
  const std::size_t pose = table.find("  - name: pose\n"), corr = table.find("  - name: correspondence\n");
  ASSERT_NE(pose, std::string::npos);
  ASSERT_NE(corr, std::string::npos);
  ASSERT_LT(pose, corr);
  const std::size_t corr_end = table.find("\n\n", corr);
  ASSERT_NE(corr_end, std::string::npos);
  const std::string pose_block = table.substr(pose, corr - pose);
  const std::string corr_block = table.substr(corr, corr_end + 1 - corr);
  table.replace(pose, corr_end + 1 - pose, corr_block + pose_block);  // correspondence first
  const auto f = recording().dir.parent_path() / "swapped_tasks.yaml";
  std::ofstream(f) << table;
  RunOptions o = options({});
  o.config.tasks = f;
  try {
    (void)run_node(o);
    FAIL() << "correspondence before pose was accepted";
  } catch (const tt::config::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("swapped_tasks.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("'pose' and 'correspondence'"), std::string::npos) << m;
  }
}

// A task the node has no code for is a configuration error raised before any thread starts (it
// used to be thrown after the source's reader thread had started: std::terminate, exit 134).
TEST(EdgeNode, ATaskTableWithATaskTheNodeDoesNotRunIsRefusedBeforeAnyThreadStarts) {
  const std::string table = slurp(tt::config::default_config_dir() / "tasks.yaml") +
                            "\n  - name: espresso\n    group: health\n    rate_hz: 1\n    budget_ns: 1000\n";
  const auto f = recording().dir.parent_path() / "extra_task.yaml";
  std::ofstream(f) << table;
  for (const bool fast : {true, false}) {
    RunOptions o = options({});
    o.config.tasks = f;
    o.fast = fast;
    o.realtime_setup = false;
    o.duration_s = 1.0;
    try {
      (void)run_node(o);
      FAIL() << "a task the node does not run was accepted (fast " << fast << ")";
    } catch (const tt::config::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("extra_task.yaml"), std::string::npos) << m;
      EXPECT_NE(m.find("espresso"), std::string::npos) << m;
    }
  }
}

// The other way round: a table without a task the node runs (health, renamed here) is a
// configuration error naming the table too, not a scheduler error.
TEST(EdgeNode, ATaskTableWithoutATaskTheNodeRunsIsAConfigurationError) {
  std::string table = slurp(tt::config::default_config_dir() / "tasks.yaml");
  const std::size_t health = table.find("  - name: health\n");
  ASSERT_NE(health, std::string::npos);
  table.replace(health, std::string("  - name: health\n").size(), "  - name: status\n");  // renamed
  const auto f = recording().dir.parent_path() / "no_health_task.yaml";
  std::ofstream(f) << table;
  RunOptions o = options({});
  o.config.tasks = f;
  o.realtime_setup = false;
  try {
    (void)run_node(o);
    FAIL() << "a table without the health task was accepted";
  } catch (const tt::config::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no_health_task.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("cannot bind 'health'"), std::string::npos) << m;
  }
}

// Errors in the DDS configuration stop the node with a configuration error (the console refuses
// the same files); they used to turn DDS off silently, the node carrying on and exiting 0.
TEST(EdgeNode, ABrokenDdsConfigurationIsAConfigurationError) {
  const std::string shipped = slurp(tt::config::default_config_dir() / "publish.yaml");
  const auto dir = recording().dir.parent_path() / "bad_dds";
  std::filesystem::create_directories(dir);
  struct Case {
    std::string name, publish_yaml, xml, expect;
  };
  std::string misspelt = shipped;
  misspelt.replace(misspelt.find("  domain_id:"), 12, "  domian_id:");
  const std::vector<Case> cases = {
      {"misspelt key", misspelt, "", "domian_id"},
      {"domain out of range", std::regex_replace(shipped, std::regex("domain_id: 0"), "domain_id: 250"), "", "domain_id"},
      {"XML garbage", shipped, "garbage<<", "DDS could not start"},
  };
  for (const Case& c : cases) {
    const auto f = dir / (std::to_string(&c - cases.data()) + "_publish.yaml");
    std::ofstream(f) << c.publish_yaml;
    if (!c.xml.empty()) std::ofstream(dir / "cyclonedds.xml") << c.xml;
    RunOptions o = options({});
    o.config.dds = true;
    o.config.publish = f;
    try {
      (void)run_node(o);
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const tt::config::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(f.filename().string()), std::string::npos) << c.name << ": " << m;
      EXPECT_NE(m.find(c.expect), std::string::npos) << c.name << ": " << m;
    }
  }
}

// A source that fails when it is started (after the node's observer thread is up) is an error the
// caller sees, not std::terminate from a joinable thread.
TEST(EdgeNode, ASourceThatFailsToStartIsReportedNotACrash) {
  const auto dir = recording().dir;
  for (const bool fast : {true, false}) {
    RunOptions o = options({});
    o.fast = fast;
    o.realtime_setup = false;
    o.duration_s = 1.0;
    testing::FaultPlan plan;
    plan.fail_start = true;
    o.make_source = [&](const rt::Clock& clock, bool f, bool loop) -> std::unique_ptr<frame::FrameSource> {
      return std::make_unique<testing::FaultSource>(make_replay_source(dir, clock, f, loop), clock, plan);
    };
    try {
      (void)run_node(o);
      FAIL() << "a source that cannot start was accepted (fast " << fast << ")";
    } catch (const frame::SourceError& e) {
      EXPECT_NE(std::string(e.what()).find("refused to start"), std::string::npos) << e.what();
    }
  }
}

// A live run that processes nothing (a one-frame recording: its frame came before the node's first
// tick) says so and fails, instead of `frames: 0 in` and exit 0.
TEST(EdgeNode, ALiveRunThatProcessesNoFrameSaysWhyAndFails) {
  const auto one = testing::make_synthetic_recording(recording().dir.parent_path() / "one_frame", 1, false);
  const auto out = recording().dir.parent_path() / "one_frame_run";
  RunOptions o = options(out);
  o.source = "replay:" + one.dir.string();
  o.fast = false;
  o.realtime_setup = false;
  o.config.dds = false;
  const RunReport r = run_node(o);
  EXPECT_EQ(r.frames_processed, 0u);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stop_reason.find("no frame was processed"), std::string::npos) << r.stop_reason;
  EXPECT_NE(r.stop_reason.find("before the node's first tick"), std::string::npos) << r.stop_reason;
  EXPECT_NE(slurp(out / "report.json").find("no frame was processed"), std::string::npos);
}

// Images without the marker board (as all-black ones): without a label model the level's reason is
// the missing camera pose, which explains more than the missing model.
TEST(EdgeNode, FramesWithoutACameraPoseSaySoBeforeTheMissingLabelModel) {
  const auto dir = recording().dir.parent_path();
  std::ofstream(dir / "vision_markers.yaml") << "pose:\n  source: markers\ncorrespondence:\n  crop_margin_m: 0.010\n";
  const auto out = dir / "no_pose_run";
  RunOptions o = options(out);
  o.config.vision = dir / "vision_markers.yaml";
  const RunReport r = run_node(o);
  EXPECT_EQ(r.exit_code, 0) << r.stop_reason;
  EXPECT_EQ(r.pose_valid, 0u);
  const std::string timeline = slurp(out / "timeline.csv");
  EXPECT_NE(timeline.find("no camera pose"), std::string::npos);
  EXPECT_EQ(timeline.find("no label model"), std::string::npos);
}

// A label model trained with another FEM model (here a finer mesh of the same tissue) is refused:
// its calibration is in another model's force. The levels say why, the report names the file and
// the difference, and the force is still published, as the raw reaction.
TEST(EdgeNode, ALabelModelOfAnotherFemModelIsRefusedAndSaysWhy) {
  const auto dir = recording().dir.parent_path();
  labelling::LabelModel lm = labelling::testing::two_feature_model();
  lm.fem_model = {"kidney", 20714, 4388, "neo_hookean", 1500.0, 0.45, 1000.0};
  labelling::save_label_model(lm, dir / "other_fem_model.yaml");
  const auto out = dir / "other_fem_model_run";
  RunOptions o = options(out);
  o.config.label_model = dir / "other_fem_model.yaml";
  const RunReport r = run_node(o);
  EXPECT_EQ(r.exit_code, 0) << r.stop_reason;
  EXPECT_TRUE(r.label_model.empty());
  EXPECT_NE(r.label_model_refused.find("other_fem_model.yaml"), std::string::npos) << r.label_model_refused;
  EXPECT_NE(r.label_model_refused.find("elements 20714 (this model: " + std::to_string(r.model_elements) + ")"), std::string::npos)
      << r.label_model_refused;
  EXPECT_EQ(r.level_counts[4], r.frames_processed) << "every level UNKNOWN";
  EXPECT_GT(r.force.trusted, 0u) << "the raw force is still shown";
  const std::string timeline = slurp(out / "timeline.csv");
  EXPECT_NE(timeline.find("label model for another FEM model"), std::string::npos);
  EXPECT_NE(slurp(out / "report.json").find("model_refused"), std::string::npos);
}

// A full disk under --out (a 16 KiB tmpfs in a child's private mount namespace): the report is
// written whole or not at all, the summary names what could not be written, and the run fails.
TEST(EdgeNode, AFullDiskUnderTheOutputIsReportedAndFailsTheRun) {
  constexpr int kOk = 0, kNoMount = 77, kWrong = 10;
  const auto out = recording().dir.parent_path() / "full_disk";
  std::filesystem::create_directories(out);
  RunOptions o = options(out);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::unshare(CLONE_NEWNS) != 0 && ::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) ::_exit(kNoMount);
    if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) ::_exit(kNoMount);
    if (::mount("tmpfs", out.c_str(), "tmpfs", 0, "size=16k") != 0) ::_exit(kNoMount);
    try {
      const RunReport r = run_node(o);
      print_summary(r, stderr);
      bool overlays_named = false;
      for (const auto& e : r.output_errors) overlays_named = overlays_named || e.find("overlay images could not be written") != std::string::npos;
      const std::string report = slurp(out / "report.json");
      // A report that made it lists what was not written (the overlays at least).
      const tt::json::Json parsed = tt::json::Json::parse(report, nullptr, false);
      const bool report_whole = report.empty() || (!parsed.is_discarded() && parsed["exit_code"] == 1 &&
                                                   !parsed["output_errors"].empty());
      const bool no_partial = !std::filesystem::exists(out / "report.json.partial");
      ::_exit(r.exit_code == 1 && overlays_named && report_whole && no_partial ? kOk : kWrong);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
      ::_exit(kWrong);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == kNoMount) GTEST_SKIP() << "cannot mount a private tmpfs here (needs CAP_SYS_ADMIN or user namespaces)";
  EXPECT_EQ(WEXITSTATUS(status), kOk) << "the full disk was not reported, did not fail the run, or left a cut report";
}

// A stop request during the start-up delay (before the first tick) ends the run at once with no
// negative run time.
TEST(EdgeNode, AStopBeforeTheFirstTickReportsNoNegativeRunTime) {
  const auto out = recording().dir.parent_path() / "stopped_early";
  RunOptions o = options(out);
  o.fast = false;
  o.realtime_setup = false;
  o.config.dds = false;
  o.loop = true;
  clear_stop_request();
  request_stop();
  const RunReport r = run_node(o);
  clear_stop_request();
  EXPECT_EQ(r.stop_reason, "signal");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_GE(r.run_s, 0.0);
}

// Under a service manager (Type=notify): READY once the first frame is out, the watchdog fed while
// frames keep being handed off, STOPPING on the way out. The manager is a bound datagram socket.
TEST(EdgeNode, TellsTheServiceManagerItIsReadyAliveAndStopping) {
  service::testing::ManagerSocket manager;
  ::setenv("NOTIFY_SOCKET", manager.address().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  ::unsetenv("WATCHDOG_PID");
  RunOptions o = options({});
  o.fast = false;
  o.realtime_setup = false;
  o.config.dds = false;
  o.loop = true;
  o.duration_s = 3.0;
  const RunReport r = run_node(o);
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ASSERT_EQ(r.exit_code, 0) << r.stop_reason;
  ASSERT_GT(r.frames_processed, 0u);
  std::vector<std::string> got;
  while (const auto m = manager.receive(200)) got.push_back(*m);
  const auto at = [&](const std::string& m) { return std::find(got.begin(), got.end(), m) - got.begin(); };
  const auto n = static_cast<std::ptrdiff_t>(got.size());
  ASSERT_LT(at("READY=1"), n) << "no READY";
  ASSERT_LT(at("WATCHDOG=1"), n) << "the watchdog was never fed";
  EXPECT_GT(at("WATCHDOG=1"), at("READY=1")) << "fed before ready";
  EXPECT_EQ(got.back(), "STOPPING=1");
  EXPECT_TRUE(std::any_of(got.begin(), got.end(), [](const std::string& m) { return m.rfind("STATUS=", 0) == 0; }))
      << "no status line";
}

// Cached products (models, the demo's recording) are made again once an input is newer.
TEST(EdgeNode, ACacheOlderThanAnInputIsNotCurrent) {
  namespace fs = std::filesystem;
  const fs::path dir = recording().dir.parent_path() / "cache_rule";
  fs::create_directories(dir);
  const fs::path cached = dir / "product", input = dir / "input";
  std::ofstream(cached) << "x";
  std::ofstream(input) << "y";
  const auto now = fs::last_write_time(cached);
  fs::last_write_time(input, now - std::chrono::hours(1));
  EXPECT_TRUE(cache_is_current(cached, {input, dir / "no_such_input"}));
  fs::last_write_time(input, now + std::chrono::hours(1));
  EXPECT_FALSE(cache_is_current(cached, {input})) << "the input changed after the product was made";
  EXPECT_FALSE(cache_is_current(dir / "never_made", {input}));
}

TEST(EdgeNode, ShippedConfigurationLoads) {
  const NodeConfig c = load_node_config(default_node_config_file(), tt::config::default_config_dir());
  EXPECT_EQ(c.demo_scene, "kidney");
  EXPECT_GT(c.fem.steps_per_tick, 0);
}

}  // namespace
}  // namespace tt::edge_node
