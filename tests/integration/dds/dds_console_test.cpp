// Node and console in two processes over loopback DDS: contents, late joining, silence made
// visible (SIGSTOP, stalled FEM), recovery after a restart, refusal of another topic version.
// Every test uses a domain of its own so they may run in parallel.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "console_output.hpp"
#include "sim_scene.hpp"
#include "two_process.hpp"

namespace fs = std::filesystem;
using tt::dds_test::find_event;
using tt::dds_test::json_number;
using tt::dds_test::json_text;
using tt::dds_test::last_freshness;
using tt::dds_test::mono_ns;
using tt::dds_test::Process;
using tt::dds_test::slurp;
using tt::dds_test::wait_until;

namespace {

constexpr double kDeadlineS = 0.2;
// Longer than the deadline: Cyclone stops deadline monitoring of an instance whose writer lost
// liveliness, so a lease shorter than the deadline would hide the missed deadline.
constexpr double kLeaseS = 0.4;

class DdsConsole : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv("CYCLONEDDS_URI");
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("tt_dds_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // A configuration of this test: its own domain, the shipped loopback Cyclone XML, short periods.
  fs::path write_config(int domain, bool camera_image = false) {
    const fs::path f = dir_ / "publish.yaml";
    std::ofstream(f) << "publish:\n"
                     << "  domain_id: " << domain << "\n"
                     << "  cyclonedds_config: " << TT_CYCLONE_XML << "\n"
                     << "  frame_period_s: 0.02\n"
                     << "  deadline_s: " << kDeadlineS << "\n"
                     << "  liveliness_lease_s: " << kLeaseS << "\n"
                     << "  fem_fresh_s: 0.1\n"
                     << "  camera_image:\n    enabled: " << (camera_image ? "true" : "false") << "\n";
    return f;
  }
  std::unique_ptr<Process> start_node(const fs::path& config, const std::string& tag,
                                      std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {TT_TEST_NODE, "--config", config.string(), "--vertices", "900",
                                     "--rate", "50", "--duration", "30", "--ready-file",
                                     (dir_ / (tag + ".ready")).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(args, dir_ / (tag + ".log"));
  }
  bool node_ready(const std::string& tag) {
    return wait_until([&] { return fs::exists(dir_ / (tag + ".ready")); }, 10.0);
  }
  std::unique_ptr<Process> start_console(const fs::path& config) {
    return std::make_unique<Process>(
        std::vector<std::string>{TT_CONSOLE_EXE, "console", "--config", config.string(), "--duration", "40",
                                 "--out", (dir_ / "out").string(), "--no-window"},
        dir_ / "console.log");
  }
  fs::path events() const { return dir_ / "out" / "events.tsv"; }
  std::string summary() const { return slurp(dir_ / "out" / "summary.json"); }

  fs::path dir_;
};

TEST_F(DdsConsole, AllTopicsArriveWithTheirContents) {
  const auto cfg = write_config(121, true);
  auto node = start_node(cfg, "node");
  ASSERT_TRUE(node_ready("node")) << slurp(dir_ / "node.log");
  auto console = start_console(cfg);
  for (const char* t : {"SurfaceModel", "DeformedSurface", "ForceLevel", "CameraPose", "NodeHealth", "CameraImage", "ToolPose"}) {
    EXPECT_TRUE(wait_until([&] { return find_event(events(), "first_sample", t).has_value(); }, 10.0))
        << "no " << t << " reached the console\n" << slurp(dir_ / "console.log");
  }
  // NodeHealth (1 Hz) carries the publisher's writer status: this console is a matched reader.
  EXPECT_TRUE(wait_until([&] { return find_event(events(), "health", "ForceLevel:1r").has_value(); }, 5.0))
      << slurp(events());
  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0) << slurp(dir_ / "console.log");
  const std::string s = summary();
  const auto scene = tt::dds_test::make_scene(900);
  const double nv = static_cast<double>(scene.rest_m.size() / 3);
  EXPECT_EQ(json_number(s, "model", "id"), 7);
  EXPECT_EQ(json_text(s, "model", "name"), "grid patch");
  EXPECT_EQ(json_number(s, "model", "vertices"), nv);
  EXPECT_EQ(json_number(s, "model", "triangles"), static_cast<double>(scene.triangles.size() / 3));

  // The surface of the frame the console saw last is exactly what the node computed for it.
  const auto k = static_cast<std::uint64_t>(json_number(s, "surface", "frame_seq"));
  std::vector<float> pos, disp;
  tt::dds_test::deform(scene, k, pos, disp);
  double sum = 0.0, dmax = 0.0;
  for (const float v : pos) sum += static_cast<double>(v);
  for (const float v : disp) dmax = std::max(dmax, static_cast<double>(v));
  EXPECT_EQ(json_number(s, "surface", "vertices"), nv);
  EXPECT_EQ(json_number(s, "surface", "model_id"), 7);
  EXPECT_NEAR(json_number(s, "surface", "positions_sum"), sum, 1e-9 * (1.0 + std::abs(sum)));
  EXPECT_NEAR(json_number(s, "surface", "displacement_max_m"), dmax, 1e-12);
  EXPECT_GT(dmax, 0.0);

  const auto fk = static_cast<std::uint64_t>(json_number(s, "force", "seq"));
  const float f = tt::dds_test::force_n(fk);
  EXPECT_EQ(json_number(s, "force", "frame_seq"), static_cast<double>(fk));
  EXPECT_NEAR(json_number(s, "force", "force_n"), f, 1e-6);
  EXPECT_EQ(json_number(s, "force", "level"), tt::dds_test::level_of(f));
  EXPECT_NEAR(json_number(s, "force", "p" + std::to_string(tt::dds_test::level_of(f) - 1)), 0.1 * tt::dds_test::level_of(f) + 0.5, 1e-6);
  EXPECT_NEAR(json_number(s, "force", "confidence"), 0.9, 1e-6);
  EXPECT_EQ(json_text(s, "force", "reason"), tt::dds_test::reason_of(fk));

  EXPECT_TRUE(json_text(s, "pose", "valid").empty());  // a boolean, not text
  EXPECT_NEAR(json_number(s, "pose", "tz"), 0.35, 1e-12);
  EXPECT_EQ(json_number(s, "pose", "markers"), 12);
  // The tool pose of the last frame the console saw: the scene's indenter, in the model frame.
  const auto tk = static_cast<std::uint64_t>(json_number(s, "tool", "frame_seq"));
  EXPECT_EQ(json_number(s, "tool", "model_id"), 7);
  EXPECT_NEAR(json_number(s, "tool", "tx"), tt::dds_test::press_x_m(tk), 1e-7);
  EXPECT_NEAR(json_number(s, "tool", "tz"), -tt::dds_test::depth_m(tk), 1e-7);
  EXPECT_NEAR(json_number(s, "tool", "tip_radius_m"), tt::dds_test::kToolTipRadiusM, 1e-7);
  EXPECT_EQ(json_text(s, "health", "state"), "RUNNING");
  EXPECT_EQ(json_text(s, "health", "node"), "tissuetrack-node");
  EXPECT_EQ(json_number(s, "health", "tasks"), 2);
  EXPECT_NE(json_text(s, "health", "writers").find("ForceLevel:1r"), std::string::npos) << s;
  EXPECT_GT(json_number(s, "samples", "CameraImage"), 0);
  EXPECT_GE(json_number(s, "", "video_frames"), 1);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "console.avi"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "frame_00000.png"));
}

TEST_F(DdsConsole, LateConsoleReceivesTheSurfaceModel) {
  const auto cfg = write_config(122);
  auto node = start_node(cfg, "node");
  ASSERT_TRUE(node_ready("node"));  // the model was written before the console exists
  auto console = start_console(cfg);
  EXPECT_TRUE(wait_until([&] { return find_event(events(), "model_received", "").has_value(); }, 10.0))
      << slurp(dir_ / "console.log");
  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0);
  EXPECT_EQ(json_number(summary(), "model", "vertices"), 900);
  EXPECT_EQ(json_number(summary(), "samples", "SurfaceModel"), 1);
}

TEST_F(DdsConsole, StoppedNodeIsStaleWithinOneAndAHalfDeadlinesAndRecovers) {
  const auto cfg = write_config(123);
  auto node = start_node(cfg, "node");
  ASSERT_TRUE(node_ready("node"));
  auto console = start_console(cfg);
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "fresh", "").has_value(); }, 10.0))
      << slurp(dir_ / "console.log");

  const std::int64_t t_stop = mono_ns();
  node->signal(SIGSTOP);
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "deadline_missed", "ForceLevel", t_stop).has_value(); }, 5.0));
  const auto missed = find_event(events(), "deadline_missed", "ForceLevel", t_stop);
  const auto stale = find_event(events(), "stale", "", t_stop);
  ASSERT_TRUE(stale.has_value());
  EXPECT_LE(stale->t_ns, missed->t_ns + 50'000'000);  // shown STALE at once (liveliness may be first)
  const double delay_s = static_cast<double>(missed->t_ns - t_stop) * 1e-9;
  std::printf("deadline %.3f s: missed deadline reported %.3f s after SIGSTOP\n", kDeadlineS, delay_s);
  EXPECT_LE(delay_s, 1.5 * kDeadlineS);

  // The same node resumes: fresh again by itself.
  const std::int64_t t_cont = mono_ns();
  node->signal(SIGCONT);
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "fresh", "", t_cont).has_value(); }, 5.0));

  // The node dies and a new one starts: stale, then fresh again.
  const std::int64_t t_kill = mono_ns();
  node->signal(SIGKILL);
  (void)node->wait_exit();
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "stale", "", t_kill).has_value(); }, 5.0));
  const std::int64_t t_restart = mono_ns();
  auto node2 = start_node(cfg, "node2");
  ASSERT_TRUE(node_ready("node2"));
  EXPECT_TRUE(wait_until([&] { return find_event(events(), "fresh", "", t_restart).has_value(); }, 10.0))
      << slurp(dir_ / "console.log");
  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0);
  EXPECT_GE(json_number(summary(), "", "deadline_missed"), 2);
}

TEST_F(DdsConsole, StalledFemMakesLivelinessLapse) {
  const auto cfg = write_config(124);
  auto console = start_console(cfg);
  const std::int64_t t_start = mono_ns();
  // The FEM stalls 3 s after the node starts: long enough for discovery and the first ForceLevel
  // samples on a loaded machine (1.5 s was not always).
  auto node = start_node(cfg, "node", {"--stall-fem-after", "3.0"});
  ASSERT_TRUE(node_ready("node"));
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "fresh", "").has_value(); }, 10.0))
      << slurp(dir_ / "console.log");
  const auto lost = [&] { return find_event(events(), "liveliness_lost", "ForceLevel"); };
  ASSERT_TRUE(wait_until([&] { return lost().has_value(); }, 8.0)) << slurp(events());
  EXPECT_GE(lost()->t_ns - t_start, 3'000'000'000);  // not before the FEM stalled
  // The console shows the force STALE and it stays so. On a loaded machine a ForceLevel sample
  // written just before the node withheld them can arrive after the lapse and make it fresh for a
  // moment; the final state is what counts, so wait for the last freshness event to be "stale".
  const std::int64_t t_stall = t_start + 3'000'000'000;
  EXPECT_TRUE(wait_until([&] { return last_freshness(events(), t_stall) == "stale"; }, 5.0)) << slurp(events());
  // The node keeps publishing everything else: health says SAFE, the surface still flows.
  EXPECT_TRUE(wait_until([&] { return find_event(events(), "health", "SAFE").has_value(); }, 5.0)) << slurp(events());
  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0);
  EXPECT_EQ(last_freshness(events(), t_stall), "stale") << slurp(events());  // a late sample may flash fresh, never last
  const std::string s = summary();
  EXPECT_GT(json_number(s, "samples", "DeformedSurface"), json_number(s, "samples", "ForceLevel"));
  EXPECT_EQ(json_text(s, "health", "state"), "SAFE");
  EXPECT_NE(s.find("\"stale_at_end\": true"), std::string::npos);
}

TEST_F(DdsConsole, ConsoleRefusesAnotherTopicVersion) {
  const auto cfg = write_config(125);
  setenv("CYCLONEDDS_URI", (std::string("file://") + TT_CYCLONE_XML).c_str(), 1);  // the v2 node reads it
  Process node({TT_TEST_NODE_V2, "--domain", "125", "--duration", "20"}, dir_ / "node.log");
  auto console = start_console(cfg);
  const int rc = console->wait_exit(15.0);
  const std::string log = slurp(dir_ / "console.log");
  EXPECT_EQ(rc, 4) << log;
  EXPECT_NE(log.find("topic version 2"), std::string::npos) << log;
  EXPECT_NE(log.find("this console speaks version 1"), std::string::npos) << log;
  EXPECT_NE(summary().find("refusing"), std::string::npos);
}

}  // namespace
