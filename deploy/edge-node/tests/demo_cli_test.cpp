// `tissuetrack run` without --source (the demo) loops its recording for the whole --duration asked;
// it used to stop at the recording's end ("end of stream" after 7 s of a 20 s request).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include "synthetic_recording.hpp"
#include "tissuetrack/json/json_file.hpp"

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& f) {
  std::stringstream ss;
  ss << std::ifstream(f).rdbuf();
  return ss.str();
}

TEST(DemoCli, TheDemoLoopsItsRecordingForTheWholeDurationAsked) {
  const fs::path root = fs::temp_directory_path() / ("tt_demo_cli_" + std::to_string(::getpid()));
  fs::remove_all(root);
  constexpr int kFrames = 20;  // 0.67 s of recording for a 3 s run
  const auto rec = tt::edge_node::testing::make_synthetic_recording(root / "made", kFrames, false);
  // The demo's recording is made once into the cache and reused: this one stands in for it.
  const fs::path cache = root / "cache";
  fs::create_directories(cache / "tissuetrack" / "recordings");
  fs::copy(rec.dir, cache / "tissuetrack" / "recordings" / "kidney", fs::copy_options::recursive);
  const fs::path out = root / "run";
  const std::string cmd = "XDG_CACHE_HOME=" + cache.string() + " " + TT_TISSUETRACK_BIN + " run --duration 3 --fast --no-dds --out " +
                          out.string() + " > " + (root / "log.txt").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string log = slurp(root / "log.txt");
  ASSERT_TRUE(WIFEXITED(rc)) << log;
  EXPECT_EQ(WEXITSTATUS(rc), 0) << log;
  const tt::json::Json report = tt::json::read_file(out / "report.json");
  EXPECT_EQ(report["stop_reason"], "duration") << report.dump(2);
  EXPECT_GT(report["frames"]["processed"].get<int>(), 2 * kFrames) << "the recording was not looped\n" << log;
  fs::remove_all(root);
}

}  // namespace
