// DDS Security over loopback: a PKI made at test time by deploy/security/make-pki.sh, the stand-in
// node with the node's identity and the real console with a console's identity; an open participant
// on the same domain, a console identity trying to write ForceLevel, an expired certificate and a
// tampered permissions document. Every test uses a domain of its own.
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tissuetrack/json/json_file.hpp"
#include "tissuetrack/publish/config.hpp"
#include "tissuetrack/publish/dds.hpp"
#include "tissuetrack/publish/topic_qos.hpp"
#include "tissuetrack/topics/topics.hpp"
#include "two_process.hpp"

namespace tt::dds_test {
namespace {

using publish::TopicKind;

constexpr const char* kTopics[] = {"SurfaceModel", "DeformedSurface", "ForceLevel", "CameraPose", "NodeHealth", "CameraImage", "ToolPose"};

// Why a test cannot run here, or "" when openssl and the plugins of the security profile exist.
std::string missing_prerequisite() {
  if (std::system("command -v openssl >/dev/null 2>&1") != 0) return "openssl is not installed (Debian package openssl)";
  const std::string profile = slurp(TT_SECURITY_PROFILE);
  const std::regex library("<Library path=\"([^\"]+)\"");
  int libraries = 0;
  for (std::sregex_iterator it(profile.begin(), profile.end(), library), end; it != end; ++it, ++libraries) {
    if (!fs::exists((*it)[1].str())) return "DDS Security plugin " + (*it)[1].str() + " is absent (Debian package libddsc0debian)";
  }
  return libraries == 3 ? "" : std::string("no plugin libraries found in ") + TT_SECURITY_PROFILE;
}

class DdsSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string why = missing_prerequisite();
    if (!why.empty()) GTEST_SKIP() << why;
    unsetenv("CYCLONEDDS_URI");
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("tt_dds_sec_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Process pki({"/bin/bash", TT_MAKE_PKI, "--days", "1", "--expired", (dir_ / "pki").string()}, dir_ / "pki.log");
    ASSERT_EQ(pki.wait_exit(60.0), 0) << slurp(dir_ / "pki.log");
  }
  void TearDown() override {
    if (!HasFailure() && !dir_.empty()) fs::remove_all(dir_);
  }

  // The Cyclone configuration of a participant: the loopback settings, then its security profile
  // ("" for open DDS).
  std::string cyclone_config(const std::string& participant) const {
    return participant.empty() ? std::string(TT_CYCLONE_XML)
                               : std::string(TT_CYCLONE_XML) + "," + (dir_ / "pki" / participant / "security.xml").string();
  }
  fs::path write_config(int domain, const std::string& participant) const {
    const fs::path f = dir_ / (participant.empty() ? "open.yaml" : participant + ".yaml");
    std::ofstream(f) << "publish:\n"
                     << "  domain_id: " << domain << "\n"
                     << "  cyclonedds_config: " << cyclone_config(participant) << "\n"
                     << "  frame_period_s: 0.02\n"
                     << "  deadline_s: 0.2\n"
                     << "  liveliness_lease_s: 0.4\n"
                     << "  camera_image:\n    enabled: true\n";
    return f;
  }
  std::unique_ptr<Process> start_node(const fs::path& config, const std::string& tag) const {
    return std::make_unique<Process>(
        std::vector<std::string>{TT_TEST_NODE, "--config", config.string(), "--vertices", "900", "--rate", "50",
                                 "--duration", "30", "--ready-file", (dir_ / (tag + ".ready")).string()},
        dir_ / (tag + ".log"));
  }
  bool node_ready(const std::string& tag) const {
    return wait_until([&] { return fs::exists(dir_ / (tag + ".ready")); }, 15.0);
  }
  std::unique_ptr<Process> start_console(const fs::path& config) const {
    return std::make_unique<Process>(
        std::vector<std::string>{TT_CONSOLE_EXE, "console", "--config", config.string(), "--duration", "40", "--out",
                                 (dir_ / "out").string(), "--no-window"},
        dir_ / "console.log");
  }
  bool console_got(const std::string& topic, double timeout_s) const {
    return wait_until([&] {
      const std::string ev = slurp(dir_ / "out" / "events.tsv");
      return ev.find("\tfirst_sample\ttissuetrack/v1/" + topic) != std::string::npos;
    }, timeout_s);
  }
  json::Json summary() const { return json::read_file(dir_ / "out" / "summary.json"); }

  fs::path dir_;
};

TEST_F(DdsSecurity, SecureNodeAndConsoleExchangeEveryTopic) {
  auto node = start_node(write_config(141, "node"), "node");
  ASSERT_TRUE(node_ready("node")) << slurp(dir_ / "node.log");
  auto console = start_console(write_config(141, "console"));
  for (const char* t : kTopics) EXPECT_TRUE(console_got(t, 15.0)) << "no " << t << "\n" << slurp(dir_ / "console.log");
  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0) << slurp(dir_ / "console.log");
  EXPECT_NE(slurp(dir_ / "console.log").find("dds: security on"), std::string::npos) << slurp(dir_ / "console.log");
  const auto s = summary();
  for (const char* t : kTopics) {
    std::printf("secure console received %ld %s\n", s["samples"][t].get<long>(), t);
    EXPECT_GT(s["samples"][t].get<long>(), 0) << t;
  }
  EXPECT_EQ(s["model"]["vertices"].get<long>(), 900);
  EXPECT_EQ(s["health"]["node"].get<std::string>(), "tissuetrack-node");
}

TEST_F(DdsSecurity, OpenParticipantDiscoversAndReadsNothingOfTheSecureNode) {
  auto node = start_node(write_config(142, "node"), "node");
  ASSERT_TRUE(node_ready("node")) << slurp(dir_ / "node.log");
  // A secure console on the same domain shows the node is publishing meanwhile.
  auto console = start_console(write_config(142, "console"));
  const auto cfg = publish::load_publish_config(write_config(142, ""));
  publish::Participant open(142, cfg.cyclonedds_config);
  std::vector<std::unique_ptr<publish::Topic>> topics;
  std::vector<std::unique_ptr<publish::Reader>> readers;
  for (int k = 0; k < publish::kTopicCount; ++k) {
    const auto kind = static_cast<TopicKind>(k);
    topics.push_back(std::make_unique<publish::Topic>(open, publish::topic_type(kind), publish::topic_name(kind)));
    readers.push_back(std::make_unique<publish::Reader>(open, *topics.back(), publish::reader_qos(kind, cfg), 0));
  }
  const publish::Entity publications(dds_create_reader(open.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr));
  const publish::Entity participants(dds_create_reader(open.get(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr));
  ASSERT_TRUE(publications && participants);
  ASSERT_TRUE(console_got("ForceLevel", 15.0)) << slurp(dir_ / "console.log");
  const std::int64_t until = mono_ns() + 3'000'000'000;  // 150 frames of the node
  long samples = 0, endpoints = 0;
  while (mono_ns() < until) {
    for (const auto& r : readers) {
      void* buf[8] = {};
      dds_sample_info_t info[8];
      const dds_return_t n = dds_take(r->get(), buf, info, 8, 8);
      if (n > 0) {
        samples += n;
        dds_return_loan(r->get(), buf, n);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  void* buf[16] = {};
  dds_sample_info_t info[16];
  const dds_return_t n = dds_read(publications.get(), buf, info, 16, 16);
  for (dds_return_t i = 0; i < n; ++i) {
    const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
    if (info[i].valid_data && std::string(ep->topic_name).rfind("tissuetrack/", 0) == 0) {
      ++endpoints;
      ADD_FAILURE() << "the open participant discovered " << ep->topic_name;
    }
  }
  if (n > 0) dds_return_loan(publications.get(), buf, n);
  const dds_return_t seen = dds_read(participants.get(), buf, info, 16, 16);
  if (seen > 0) dds_return_loan(participants.get(), buf, seen);
  // SPDP announcements are plain by the DDS Security specification: the node's participant may be
  // seen to exist, never its topics or data.
  std::printf("open participant: %ld samples, %ld tissuetrack endpoints, %d participants (itself included)\n", samples,
              endpoints, static_cast<int>(seen));
  EXPECT_EQ(samples, 0);
  EXPECT_EQ(endpoints, 0);
  console->signal(SIGINT);
  EXPECT_EQ(console->wait_exit(), 0);
  EXPECT_GT(summary()["samples"]["ForceLevel"].get<long>(), 0);
}

TEST_F(DdsSecurity, ConsoleIdentityCannotWriteForceLevel) {
  auto console = start_console(write_config(143, "console"));
  ASSERT_TRUE(wait_until([&] { return fs::exists(dir_ / "out" / "events.tsv"); }, 10.0)) << slurp(dir_ / "console.log");
  const auto cfg = publish::load_publish_config(write_config(143, "console"));
  publish::Participant intruder(143, cfg.cyclonedds_config);
  const publish::Topic topic(intruder, publish::topic_type(TopicKind::kForceLevel),
                                 publish::topic_name(TopicKind::kForceLevel));
  const dds_entity_t w = dds_create_writer(intruder.get(), topic.get(),
                                           publish::writer_qos(TopicKind::kForceLevel, cfg).get(), nullptr);
  std::printf("console identity creating a ForceLevel writer: %s\n", w < 0 ? dds_strretcode(w) : "created");
  EXPECT_EQ(w, DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
  if (w > 0) {  // had it been allowed: nothing it writes may reach a secure reader
    const publish::Entity writer(w);
    tissuetrack_v1_ForceLevel sample{};
    for (int i = 0; i < 100; ++i) {
      sample.seq = static_cast<std::uint64_t>(i);
      (void)dds_write(w, &sample);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  console->signal(SIGINT);
  ASSERT_EQ(console->wait_exit(), 0) << slurp(dir_ / "console.log");
  EXPECT_EQ(summary()["samples"]["ForceLevel"].get<long>(), 0);
}

// The node and the console both refuse to start; the message names the file and what is wrong.
void expect_refused(const std::vector<std::string>& args, const fs::path& log, const std::string& file,
                    const std::string& what) {
  Process p(args, log);
  const int rc = p.wait_exit(20.0);
  const std::string text = slurp(log);
  std::printf("%s exit %d: %s", args[0].c_str(), rc, text.c_str());
  EXPECT_NE(rc, 0) << text;
  EXPECT_NE(text.find(file + ": " + what), std::string::npos) << "expected '" << file << ": " << what << "' in\n" << text;
}

TEST_F(DdsSecurity, ExpiredCertificateIsRefusedNamingTheFile) {
  const auto cfg = write_config(144, "expired-node");
  const std::string cert = (dir_ / "pki" / "expired-node" / "identity.pem").string();
  expect_refused({TT_TEST_NODE, "--config", cfg.string(), "--duration", "5"}, dir_ / "node.log", cert,
                 "identity certificate expired on");
  expect_refused({TT_CONSOLE_EXE, "console", "--config", cfg.string(), "--duration", "5", "--no-window"},
                 dir_ / "console.log", cert, "identity certificate expired on");
}

TEST_F(DdsSecurity, TamperedPermissionsAreRefusedNamingTheFile) {
  // The node's files with the console's grant changed from subscribe to publish (same length).
  const fs::path copy = dir_ / "pki" / "tampered";
  fs::copy(dir_ / "pki" / "node", copy);
  std::string xml = slurp(copy / "security.xml");
  const std::string from = (dir_ / "pki" / "node").string();
  for (auto i = xml.find(from); i != std::string::npos; i = xml.find(from, i)) xml.replace(i, from.size(), copy.string());
  std::ofstream(copy / "security.xml") << xml;
  std::string p7s = slurp(copy / "permissions.p7s");
  const auto at = p7s.rfind("<subscribe>");
  ASSERT_NE(at, std::string::npos);
  p7s.replace(at, 11, "<publish  >");
  p7s.replace(p7s.find("</subscribe>", at), 12, "</publish  >");
  std::ofstream(copy / "permissions.p7s", std::ios::binary) << p7s;
  const auto cfg = write_config(145, "tampered");
  expect_refused({TT_TEST_NODE, "--config", cfg.string(), "--duration", "5"}, dir_ / "node.log",
                 (copy / "permissions.p7s").string(), "S/MIME signature does not verify");
}

}  // namespace
}  // namespace tt::dds_test
