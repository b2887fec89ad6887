// Node and console on two "hosts" over a real network interface: two network namespaces joined by
// a veth pair (10.77.0.1 node, 10.77.0.2 console), the stand-in node in one and the real
// `tissuetrack console` (headless) in the other, with the shipped OR Cyclone configurations:
// SPDP multicast, unicast peers, and unicast peers with DDS Security on (a PKI made by
// deploy/security/make-pki.sh at test time, each host's security.xml merged after the network
// settings). Checks that every topic arrives with a matching QoS, prints the ForceLevel latency
// against ddsperf (open DDS) on the same link, and pulls the link for 2 s.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "console_output.hpp"
#include "ddsperf_figures.hpp"
#include "netns_pair.hpp"
#include "two_process.hpp"

namespace fs = std::filesystem;
using namespace tt::dds_test;  // processes, polling, the console's output, ddsperf's figures
using tt::two_hosts::Host;
using tt::two_hosts::NetnsPair;

namespace {

constexpr int kDomain = 141;
constexpr int kDdsperfDomain = 142;  // ddsperf's participants never meet ours
constexpr double kDeadlineS = 0.2;
constexpr double kLeaseS = 0.4;    // longer than the deadline (see dds_console_test.cpp)
constexpr double kRateHz = 50.0;   // node's frame rate, also ddsperf's ping rate
constexpr double kMeasureS = 8.0;  // the console's run in the latency test
constexpr double kOutageS = 2.0;   // how long the link is pulled
constexpr int kForceLevelBytes = 128;  // ddsperf payload of about a ForceLevel sample
// Starting a process (exec, libraries, Cyclone) on a loaded 2-core CI host can take seconds.
constexpr double kProcessStartS = 30.0;

const char* const kTopics[] = {"SurfaceModel", "DeformedSurface", "ForceLevel", "CameraPose", "NodeHealth",
                               "CameraImage", "ToolPose"};

// One way of configuring Cyclone for the OR network.
struct LinkSetup {
  const char* name;
  const char* cyclone_xml;  // template of config/, expanded by Cyclone from the environment
  bool secure = false;      // each participant's security.xml merged after cyclone_xml
};
void PrintTo(const LinkSetup& s, std::ostream* os) {
  *os << s.name << " (" << s.cyclone_xml << (s.secure ? ", DDS Security" : "") << ")";
}

class TwoHosts : public ::testing::TestWithParam<LinkSetup> {
 protected:
  void SetUp() override {
    unsetenv("CYCLONEDDS_URI");  // it would replace the configuration under test
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() / ("tt_two_hosts_" + name + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_NE(std::string(TT_IP_EXE), "") << "iproute2's ip was not found at configure time (deploy/install-deps.sh)";
    ASSERT_NE(std::string(TT_DDSPERF_EXE), "") << "ddsperf was not found at configure time (cyclonedds-tools)";
    if (const auto why = tt::two_hosts::netns_unavailable_reason(); !why.empty()) GTEST_SKIP() << why;
    net_ = std::make_unique<NetnsPair>(TT_IP_EXE, dir_);
    const std::string err = net_->create();
    const bool refused = err.find("Operation not permitted") != std::string::npos ||
                         err.find("Permission denied") != std::string::npos;
    if (refused) {
      GTEST_SKIP() << "network namespaces cannot be created here: " << err;
    }
    ASSERT_EQ(err, "");
    ASSERT_TRUE(wait_until([&] { return net_->link_up(); }, 10.0)) << "the veth pair has no carrier";
    if (GetParam().secure) {
      Process pki({"/bin/bash", TT_MAKE_PKI, "--days", "1", (dir_ / "pki").string()}, dir_ / "pki.log");
      ASSERT_EQ(pki.wait_exit(60.0), 0) << "make-pki.sh failed:\n" << slurp(dir_ / "pki.log");
    }
  }
  void TearDown() override {
    net_.reset();  // namespaces and link go, also after a failure
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Cyclone's variables of `host`: its interface and the other host's address as the peer. Our
  // processes name the XML in publish.yaml (as the service does); ddsperf needs CYCLONEDDS_URI.
  std::vector<std::string> cyclone_env(const Host& host, bool with_uri) const {
    const Host& other = &host == &net_->node() ? net_->console() : net_->node();
    std::vector<std::string> env = {"TISSUETRACK_DDS_INTERFACE=" + host.device,
                                    "TISSUETRACK_DDS_PEER=" + other.address};
    if (with_uri) env.push_back(std::string("CYCLONEDDS_URI=file://") + GetParam().cyclone_xml);
    return env;
  }

  // publish.cyclonedds_config of a participant ("node" or "console"): the OR template, then its
  // security profile when the case is secure (merged by Cyclone in this order).
  std::string cyclone_config(const std::string& participant) const {
    std::string c = GetParam().cyclone_xml;
    if (GetParam().secure) c += "," + (dir_ / "pki" / participant / "security.xml").string();
    return c;
  }
  fs::path write_config(const std::string& participant) {
    const fs::path f = dir_ / ("publish-" + participant + ".yaml");
    std::ofstream(f) << "publish:\n"
                     << "  domain_id: " << kDomain << "\n"
                     << "  cyclonedds_config: " << cyclone_config(participant) << "\n"
                     << "  frame_period_s: " << 1.0 / kRateHz << "\n"
                     << "  deadline_s: " << kDeadlineS << "\n"
                     << "  liveliness_lease_s: " << kLeaseS << "\n"
                     << "  fem_fresh_s: 0.1\n"
                     << "  camera_image:\n    enabled: true\n";
    return f;
  }
  std::unique_ptr<Process> start_node() {
    const auto args = net_->in(net_->node(), cyclone_env(net_->node(), false),
                               {TT_TEST_NODE, "--config", write_config("node").string(), "--vertices", "900", "--rate",
                                std::to_string(kRateHz), "--duration", "60", "--ready-file", ready_file().string()});
    return std::make_unique<Process>(args, dir_ / "node.log");
  }
  fs::path ready_file() const { return dir_ / "node.ready"; }
  std::unique_ptr<Process> start_console(double duration_s) {
    const auto args = net_->in(net_->console(), cyclone_env(net_->console(), false),
                               {TT_CONSOLE_EXE, "console", "--config", write_config("console").string(), "--duration",
                                std::to_string(duration_s), "--out", (dir_ / "out").string(), "--no-window"});
    auto p = std::make_unique<Process>(args, dir_ / "console.log");
    // Its --duration counts from here: what a test waits for afterwards is within that run.
    EXPECT_TRUE(wait_until([&] { return find_event(events(), "start", "").has_value(); }, kProcessStartS))
        << slurp(dir_ / "console.log");
    return p;
  }
  // ddsperf ping (node side) / pong (console side) on the same link and network configuration, open
  // DDS in every case (the PKI grants only tissuetrack's topics): in the secure case the ratio is
  // what security costs on top of the link.
  DdsperfFigures run_ddsperf(double seconds) {
    const std::string dom = std::to_string(kDdsperfDomain);
    Process pong(net_->in(net_->console(), cyclone_env(net_->console(), true),
                          {TT_DDSPERF_EXE, "-i", dom, "-D", std::to_string(seconds + 15), "pong"}),
                 dir_ / "ddsperf_pong.log");
    // Pings start once the pong has matched (initwait), so discovery is not in the figures.
    Process ping(net_->in(net_->node(), cyclone_env(net_->node(), true),
                          {TT_DDSPERF_EXE, "-i", dom, "-Q", "minmatch:1", "-Q", "initwait:10", "-D",
                           std::to_string(seconds), "ping", std::to_string(static_cast<int>(kRateHz)) + "Hz", "size",
                           std::to_string(kForceLevelBytes)}),
                 dir_ / "ddsperf_ping.log");
    EXPECT_EQ(ping.wait_exit(seconds + 15), 0) << slurp(dir_ / "ddsperf_ping.log");
    pong.signal(SIGINT);
    (void)pong.wait_exit(5.0);
    return parse_ddsperf_ping(slurp(dir_ / "ddsperf_ping.log"));
  }

  fs::path events() const { return dir_ / "out" / "events.tsv"; }
  std::string summary() const { return slurp(dir_ / "out" / "summary.json"); }
  std::string logs() const {
    return "--- node\n" + slurp(dir_ / "node.log") + "--- console\n" + slurp(dir_ / "console.log") + "--- events\n" +
           slurp(events());
  }
  // The console says at start whether DDS Security is on; it must match the case.
  void expect_security_as_configured() {
    const std::string said = GetParam().secure ? "dds: security on" : "dds: security off";
    EXPECT_NE(slurp(dir_ / "console.log").find(said), std::string::npos) << "expected '" << said << "'\n" << logs();
  }
  // No reader of the console was refused a writer for its QoS, and no topic version was refused.
  void expect_qos_matched(const std::string& s) {
    EXPECT_FALSE(find_event(events(), "incompatible_qos", "").has_value()) << slurp(events());
    EXPECT_EQ(json_text(s, "", "incompatible_qos"), "") << s;
    EXPECT_EQ(json_text(s, "", "refused"), "") << s;
  }

  fs::path dir_;
  std::unique_ptr<NetnsPair> net_;
};

TEST_P(TwoHosts, AllTopicsArriveWithTheirQosAndForceLatencyIsSetAgainstDdsperf) {
  const auto ref = run_ddsperf(5.0);
  auto node = start_node();
  ASSERT_TRUE(wait_until([&] { return fs::exists(ready_file()); }, kProcessStartS)) << slurp(dir_ / "node.log");
  auto console = start_console(kMeasureS);  // joins late: the TRANSIENT_LOCAL topics come from history
  for (const char* t : kTopics) {
    EXPECT_TRUE(wait_until([&] { return find_event(events(), "first_sample", t).has_value(); }, kMeasureS))
        << "no " << t << " crossed the link\n" << logs();
  }
  // NodeHealth carries the node's view: its ForceLevel writer matched this console's reader.
  EXPECT_TRUE(wait_until([&] { return find_event(events(), "health", "ForceLevel:1r").has_value(); }, kMeasureS))
      << logs();
  ASSERT_EQ(console->wait_exit(kMeasureS + 10.0), 0) << logs();
  const std::string s = summary();
  for (const char* t : kTopics) EXPECT_GT(json_number(s, "samples", t), 0) << t << "\n" << s;
  EXPECT_EQ(json_number(s, "samples", "SurfaceModel"), 1);  // KEEP_LAST 1 history, delivered once
  EXPECT_EQ(json_number(s, "model", "vertices"), 900);
  expect_qos_matched(s);
  expect_security_as_configured();

  const double p50_us = json_number(s, "latency_ms", "force_p50") * 1e3;
  const double p99_us = json_number(s, "latency_ms", "force_p99") * 1e3;
  std::printf("[%s] ForceLevel node->console over veth, %.0f Hz: tissuetrack p50 %.0f us p99 %.0f us (n=%.0f) | "
              "ddsperf (open) %d B rtt/2 p50 %.0f us p99 %.0f us (n=%zu) | p99 ratio ours/ddsperf %.2f\n",
              GetParam().name, kRateHz, p50_us, p99_us, json_number(s, "samples", "ForceLevel"), kForceLevelBytes,
              ref.p50_us, ref.p99_us, ref.n, ref.p99_us > 0 ? p99_us / ref.p99_us : 0.0);
  EXPECT_GT(ref.n, 0U) << "ddsperf measured nothing on the link\n" << slurp(dir_ / "ddsperf_ping.log");
}

TEST_P(TwoHosts, PulledLinkMakesTheLevelStaleWithinItsDeadlineAndItRecovers) {
  auto node = start_node();
  ASSERT_TRUE(wait_until([&] { return fs::exists(ready_file()); }, kProcessStartS)) << slurp(dir_ / "node.log");
  auto console = start_console(60.0);
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "fresh", "").has_value(); }, 15.0)) << logs();

  const std::int64_t t_down = mono_ns();
  ASSERT_EQ(net_->set_node_link(false), "");
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "stale", "", t_down).has_value(); }, 5.0)) << logs();
  const auto stale = find_event(events(), "stale", "", t_down);
  const double detect_s = static_cast<double>(stale->t_ns - t_down) * 1e-9;
  // The outage lasts kOutageS: a span of the scenario, not a wait for anything.
  std::this_thread::sleep_for(std::chrono::nanoseconds(t_down + static_cast<std::int64_t>(kOutageS * 1e9) - mono_ns()));
  EXPECT_EQ(last_freshness(events(), t_down), "stale") << "fresh while the link was down\n" << logs();

  const std::int64_t t_up = mono_ns();
  ASSERT_EQ(net_->set_node_link(true), "");
  ASSERT_TRUE(wait_until([&] { return find_event(events(), "fresh", "", t_up).has_value(); }, 10.0)) << logs();
  const double recover_s = static_cast<double>(find_event(events(), "fresh", "", t_up)->t_ns - t_up) * 1e-9;
  std::printf("[%s] link pulled %.1f s: STALE %.3f s after link down (%s; deadline %.3f s), fresh %.3f s after "
              "link up\n",
              GetParam().name, kOutageS, detect_s, stale->detail.c_str(), kDeadlineS, recover_s);
  // Seen through the deadline (or the lease), not Cyclone's 10 s participant lease: within the
  // deadline after the last sample, plus one deadline for the scheduling of a loaded host.
  EXPECT_LE(detect_s, 2.0 * kDeadlineS);

  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0) << logs();
  const std::string s = summary();
  EXPECT_GE(json_number(s, "", "stale_events"), 1) << s;
  EXPECT_NE(s.find("\"stale_at_end\": false"), std::string::npos) << s;
  expect_qos_matched(s);
  expect_security_as_configured();
}

INSTANTIATE_TEST_SUITE_P(two_hosts, TwoHosts,
                         ::testing::Values(LinkSetup{"Multicast", TT_CONFIG_DIR "/cyclonedds-or-multicast.xml"},
                                           LinkSetup{"Unicast", TT_CONFIG_DIR "/cyclonedds-or-unicast.xml"},
                                           LinkSetup{"UnicastSecure", TT_CONFIG_DIR "/cyclonedds-or-unicast.xml", true}),
                         [](const ::testing::TestParamInfo<LinkSetup>& info) { return std::string(info.param.name); });

}  // namespace
