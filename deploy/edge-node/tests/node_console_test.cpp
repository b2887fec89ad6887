// The node and the console live together over DDS: two processes (`tissuetrack run` on a replay in
// live mode, `tissuetrack console`), loopback, a domain of their own. The console must receive every
// topic from the real node, with the node's model and the node's reasons.
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "synthetic_recording.hpp"
#include "tissuetrack/json/json_file.hpp"

namespace tt::edge_node {
namespace {

pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(NodeAndConsole, TheConsoleReceivesEveryTopicFromTheRunningNode) {
  const auto root = std::filesystem::temp_directory_path() / ("tt_node_console_" + std::to_string(::getpid()));
  const auto rec = testing::make_synthetic_recording(root, 45, true);
  const std::string domain = std::to_string(150 + ::getpid() % 30);
  const std::string bin = TT_TISSUETRACK_BIN;
  // The console first (it must see the durable SurfaceModel either way), then the node.
  const pid_t console = spawn({bin, "console", "--domain", domain, "--duration", "6", "--no-window", "--out", (root / "console").string()},
                              root / "console.log");
  const pid_t node = spawn({bin, "run", "--config", rec.node_yaml.string(), "--source", "replay:" + rec.dir.string(), "--loop",
                            "--duration", "4", "--domain", domain, "--no-rt", "--out", (root / "node").string()},
                           root / "node.log");
  const int node_rc = wait_for(node);
  const int console_rc = wait_for(console);
  const std::string node_log = slurp(root / "node.log");
  ASSERT_EQ(node_rc, 0) << node_log;
  ASSERT_EQ(console_rc, 0) << slurp(root / "console.log");
  ASSERT_TRUE(std::filesystem::exists(root / "console" / "summary.json")) << "no console summary";
  const tt::json::Json summary = tt::json::read_file(root / "console" / "summary.json");
  for (const char* topic : {"SurfaceModel", "DeformedSurface", "ForceLevel", "CameraPose", "NodeHealth"}) {
    EXPECT_GT(summary["samples"][topic].get<long>(), 0) << topic << " not received:\n" << summary.dump(2);
  }
  // The model the node published: the slab's surface.
  const tt::json::Json report = tt::json::read_file(root / "node" / "report.json");
  const long vertices = report["model"]["surface_vertices"].get<long>();
  ASSERT_GT(vertices, 0) << report.dump(2);
  EXPECT_EQ(summary["model"]["vertices"].get<long>(), vertices) << summary.dump(2);
  // The level's reason as the node gave it, verbatim: the slab has no label model, and the looped
  // replay outruns its ground-truth poses ("no camera pose").
  const std::string reason = summary["force"]["reason"].get<std::string>();
  EXPECT_TRUE(reason == "no label model" || reason == "no camera pose") << reason;
  EXPECT_NE(slurp(root / "node" / "timeline.csv").find("," + reason + "\n"), std::string::npos) << reason;
  EXPECT_GT(report["dds"]["written"].get<long>(), 100) << report.dump(2);
}

}  // namespace
}  // namespace tt::edge_node
