// `tissuetrack record` end to end: a replayed recording recorded again gives the same frames.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tissuetrack/replay/replay_source.hpp"
#include "tum_fixture.hpp"

namespace tt {
namespace {
namespace fs = std::filesystem;
using frame::ReadStatus;
using frame::RgbdFrame;

int run(const std::string& args, std::string* output) {
  const fs::path log = fs::temp_directory_path() / ("tt_cli_" + std::to_string(::getpid()) + ".log");
  const int rc = std::system((std::string(TT_EXE) + " " + args + " > " + log.string() + " 2>&1").c_str());
  std::stringstream ss;
  ss << std::ifstream(log).rdbuf();
  *output = ss.str();
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::vector<RgbdFrame> replay_all(const fs::path& dir) {
  replay::ReplayOptions o;
  o.dir = dir;
  replay::ReplaySource s(o);
  s.open();
  s.start();
  std::vector<RgbdFrame> out;
  RgbdFrame f;
  f.allocate(s.intrinsics().width_px, s.intrinsics().height_px);
  while (s.read(f) == ReadStatus::kFrame) out.push_back(f);
  return out;
}

TEST(RecordCli, RecordingAReplayReproducesIt) {
  testing::TumWriter w("cli_src");
  w.camera();
  w.frames(5);
  const fs::path out = w.dir.string() + "_copy";
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(run("record --source replay:" + w.dir.string() + " --out " + out.string() + " --frames 4", &log), 0) << log;
  EXPECT_NE(log.find("recorded 4 frames"), std::string::npos) << log;
  const auto a = replay_all(w.dir);
  const auto b = replay_all(out);
  ASSERT_EQ(a.size(), 5u);
  ASSERT_EQ(b.size(), 4u);
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(a[i].bgr, b[i].bgr);
    EXPECT_EQ(a[i].stamp_s, b[i].stamp_s);
    for (std::size_t p = 0; p < a[i].pixel_count(); ++p) {
      ASSERT_TRUE(a[i].depth_m[p] == b[i].depth_m[p] || (std::isnan(a[i].depth_m[p]) && std::isnan(b[i].depth_m[p])));
    }
  }
  // The output directory is never overwritten.
  EXPECT_EQ(run("record --source replay:" + w.dir.string() + " --out " + out.string(), &log), 1) << log;
  EXPECT_NE(log.find("not empty"), std::string::npos) << log;
  fs::remove_all(out);
}

// The copy of a replayed recording takes its board and camera poses along, and says that its
// per-frame truth/ is left out (it used to leave all three out without a word).
TEST(RecordCli, ACopyOfARecordingKeepsItsBoardAndPosesAndSaysWhatItLeavesOut) {
  testing::TumWriter w("cli_desc");
  w.camera();
  w.frames(3);
  const std::string board = "type: grid\ndictionary: DICT_4X4_50\nmarkers_x: 6\nmarkers_y: 5\nmarker_length: 0.040\n";
  const std::string poses = "# timestamp tx ty tz qx qy qz qw\n1305031102.175304 0 0 0.5 0 0 0 1\n";
  std::ofstream(w.dir / "board.yaml") << board;
  std::ofstream(w.dir / "groundtruth.txt") << poses;
  fs::create_directories(w.dir / "truth");
  const fs::path out = w.dir.string() + "_copy";
  fs::remove_all(out);
  std::string log;
  ASSERT_EQ(run("record --source replay:" + w.dir.string() + " --out " + out.string(), &log), 0) << log;
  const auto slurp = [](const fs::path& f) {
    std::stringstream ss;
    ss << std::ifstream(f).rdbuf();
    return ss.str();
  };
  EXPECT_EQ(slurp(out / "board.yaml"), board);
  EXPECT_EQ(slurp(out / "groundtruth.txt"), poses);
  EXPECT_FALSE(fs::exists(out / "truth"));
  EXPECT_NE(log.find("truth"), std::string::npos) << log;
  EXPECT_NE(log.find("not copied"), std::string::npos) << log;
  fs::remove_all(out);
}

TEST(RecordCli, BadSourcesAreClearErrors) {
  std::string log;
  EXPECT_EQ(run("record --source webcam:0 --out /tmp/never", &log), 1);
  EXPECT_NE(log.find("unknown kind"), std::string::npos) << log;
  EXPECT_EQ(run("record --source replay:/nonexistent --out /tmp/never", &log), 1);
  EXPECT_NE(log.find("/nonexistent: recording directory does not exist"), std::string::npos) << log;
  EXPECT_EQ(run("record --out /tmp/never", &log), 2);
  EXPECT_FALSE(fs::exists("/tmp/never"));
}

}  // namespace
}  // namespace tt
