// Stereo recordings: StereoRecorder writes the layout, StereoReplaySource reads it back byte for
// byte; bad input (a missing or corrupt right image, mismatched timestamps, a bad stereo.yaml, a
// right.txt of another length) is an error or a drop naming the file and line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <iterator>

#include "tissuetrack/recorder/recorder.hpp"
#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/replay/stereo_replay_source.hpp"

namespace tt::recorder {
namespace {
namespace fs = std::filesystem;
using frame::ReadStatus;

constexpr int kW = 64;
constexpr int kH = 48;

fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("tt_stereo_rec_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

frame::StereoCalibration calibration() {
  frame::StereoCalibration c;
  for (auto* k : {&c.left, &c.right}) {
    k->width_px = kW;
    k->height_px = kH;
    k->fx_px = k->fy_px = 50.0;
    k->cx_px = 31.5;
    k->cy_px = 23.5;
  }
  c.translation_m = {-0.005, 0.0, 0.0};
  return c;
}

std::uint8_t value(int frame, int view, std::size_t i) { return static_cast<std::uint8_t>((i * 7 + frame * 13 + view * 101) % 251); }

frame::StereoFrame pair(int i) {
  frame::StereoFrame f;
  f.allocate(kW, kH);
  for (std::size_t p = 0; p < f.left_bgr.size(); ++p) {
    f.left_bgr[p] = value(i, 0, p);
    f.right_bgr[p] = value(i, 1, p);
  }
  f.stamp_s = 1000.0 + i / 30.0;
  f.right_stamp_s = f.stamp_s + 0.0002;
  f.tool_pose_valid = i % 2 == 0;
  f.tool_pose = {0.01 * i, 0.02, 0.03, 0.0, 0.0, 0.0, 1.0};
  return f;
}

fs::path record(const std::string& tag, int frames) {
  const fs::path dir = temp_dir(tag);
  StereoRecorder rec({.dir = dir, .sync_interval_s = 10.0, .png_compression = 1}, calibration());
  rec.enable_tool({0.015, 0.003, 0.03});
  recording::TruthInfo info;
  info.scene = "unit";
  info.surface_vertices = 3;
  info.triangles = {{0, 1, 2}};
  rec.enable_truth(info);
  for (int i = 0; i < frames; ++i) {
    recording::TruthFrame t;
    t.surface_m = {{0, 0, 0}, {0.01f, 0, 0}, {0, 0.01f, 0}};
    t.camera_pose = recording::PoseStamped{};
    EXPECT_TRUE(rec.write(pair(i), &t));
  }
  rec.close();
  return dir;
}

replay::StereoReplayOptions at(const fs::path& dir) {
  replay::StereoReplayOptions o;
  o.dir = dir;
  return o;
}

std::string open_error(const fs::path& dir) {
  try {
    replay::StereoReplaySource s(at(dir));
    s.open();
  } catch (const frame::SourceError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string read_text(const fs::path& f) {
  std::ifstream in(f);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void write_text(const fs::path& f, const std::string& s) { std::ofstream(f) << s; }

ReadStatus next(replay::StereoReplaySource& s, frame::StereoFrame& f) {
  ReadStatus st = ReadStatus::kNotReady;
  for (int i = 0; i < 100 && st == ReadStatus::kNotReady; ++i) st = s.read(f);
  return st;
}

TEST(StereoRecording, RoundTripGivesTheSamePairsStampsAndToolPoses) {
  const fs::path dir = record("roundtrip", 5);
  for (const char* f : {"stereo.yaml", "rgb.txt", "right.txt", "tool.txt", "tool.yaml", "groundtruth.txt", "truth/truth.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  EXPECT_FALSE(fs::exists(dir / "depth.txt"));
  replay::StereoReplaySource s(at(dir));
  s.open();
  EXPECT_EQ(s.frame_count(), 5u);
  EXPECT_TRUE(s.warnings().empty());
  EXPECT_EQ(s.calibration().translation_m[0], -0.005);
  EXPECT_EQ(s.calibration().left.fx_px, 50.0);
  ASSERT_TRUE(s.tool_geometry().has_value());
  s.start();
  frame::StereoFrame f;
  f.allocate(kW, kH);
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(next(s, f), ReadStatus::kFrame) << i;
    const frame::StereoFrame want = pair(i);
    EXPECT_EQ(f.left_bgr, want.left_bgr) << i;
    EXPECT_EQ(f.right_bgr, want.right_bgr) << i;
    EXPECT_NEAR(f.stamp_s, want.stamp_s, 1e-6);
    EXPECT_NEAR(f.right_stamp_s, want.right_stamp_s, 1e-6);
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(f.tool_pose_valid, want.tool_pose_valid);
    if (want.tool_pose_valid) {
      EXPECT_NEAR(f.tool_pose[0], want.tool_pose[0], 1e-9);
    }
  }
  EXPECT_EQ(next(s, f), ReadStatus::kEndOfStream);
  EXPECT_EQ(s.health().delivered, 5u);
  fs::remove_all(dir);
}

TEST(StereoRecording, MissingOrCorruptRightImageIsAnErrorFirstAndADropLater) {
  const fs::path dir = record("missing", 4);
  const std::string stamp2 = recording::format_stamp(pair(2).stamp_s);
  const std::string stamp0 = recording::format_stamp(pair(0).stamp_s);
  // Later pair: a drop naming right.txt's line and the image; the stream goes on.
  fs::remove(dir / "right" / (stamp2 + ".png"));
  {
    replay::StereoReplaySource s(at(dir));
    s.open();
    s.start();
    frame::StereoFrame f;
    f.allocate(kW, kH);
    EXPECT_EQ(next(s, f), ReadStatus::kFrame);
    EXPECT_EQ(next(s, f), ReadStatus::kFrame);
    EXPECT_EQ(next(s, f), ReadStatus::kDropped);
    const std::string e = s.health().last_error;
    EXPECT_NE(e.find("right.txt:6"), std::string::npos) << e;  // three header lines, then entries
    EXPECT_NE(e.find("missing"), std::string::npos) << e;
    EXPECT_EQ(next(s, f), ReadStatus::kFrame);
    EXPECT_EQ(next(s, f), ReadStatus::kEndOfStream);
    EXPECT_EQ(s.health().dropped, 1u);
  }
  // First pair corrupt: open() refuses, naming the file and line.
  write_text(dir / "right" / (stamp0 + ".png"), "not a png");
  const std::string e = open_error(dir);
  EXPECT_NE(e.find("right.txt:4"), std::string::npos) << e;
  EXPECT_NE(e.find(stamp0 + ".png"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(StereoRecording, MismatchedTimestampsAndLengthsAreErrorsNamingTheLine) {
  const fs::path dir = record("stamps", 3);
  const std::string right = read_text(dir / "right.txt");
  // The second pair's right timestamp moved by 5 ms.
  const std::string stamp1 = recording::format_stamp(pair(1).right_stamp_s);
  std::string moved = right;
  moved.replace(moved.find(stamp1), stamp1.size(), recording::format_stamp(pair(1).right_stamp_s + 0.005));
  write_text(dir / "right.txt", moved);
  std::string e = open_error(dir);
  EXPECT_NE(e.find("right.txt:5: timestamp"), std::string::npos) << e;
  EXPECT_NE(e.find("rgb.txt:5"), std::string::npos) << e;
  EXPECT_NE(e.find("does not match"), std::string::npos) << e;
  // right.txt two entries short: an error, not a silent truncation.
  write_text(dir / "right.txt", right.substr(0, right.find(stamp1)));
  e = open_error(dir);
  EXPECT_NE(e.find("right.txt: 1 entries"), std::string::npos) << e;
  EXPECT_NE(e.find("rgb.txt has 3"), std::string::npos) << e;
  // One short (a crash between the two index lines): the last left image is dropped with a warning.
  const std::string stamp2 = recording::format_stamp(pair(2).right_stamp_s);
  write_text(dir / "right.txt", right.substr(0, right.find(stamp2)));
  replay::StereoReplaySource s(at(dir));
  s.open();
  EXPECT_EQ(s.frame_count(), 2u);
  ASSERT_EQ(s.warnings().size(), 1u);
  EXPECT_NE(s.warnings()[0].find("rgb.txt:6"), std::string::npos) << s.warnings()[0];
  // No right.txt at all.
  fs::remove(dir / "right.txt");
  e = open_error(dir);
  EXPECT_NE(e.find("right.txt"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(StereoRecording, BadStereoYamlIsAnErrorNamingFileLineAndKey) {
  const fs::path dir = record("yaml", 2);
  const std::string good = read_text(dir / "stereo.yaml");
  std::string bad = good;
  bad.replace(bad.find("translation"), std::string("translation").size(), "translatoin");
  write_text(dir / "stereo.yaml", bad);
  std::string e = open_error(dir);
  EXPECT_NE(e.find("stereo.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'translation'"), std::string::npos) << e;  // the one required, or the unknown one
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  fs::remove(dir / "stereo.yaml");
  e = open_error(dir);
  EXPECT_NE(e.find("stereo.yaml: missing"), std::string::npos) << e;
  // A right camera of another size than its images.
  std::string resized = good;
  const auto right_at = resized.find("right:");
  resized.replace(resized.find("width: 64", right_at), 9, "width: 65");
  write_text(dir / "stereo.yaml", resized);
  e = open_error(dir);
  EXPECT_NE(e.find("stereo.yaml"), std::string::npos) << e;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tt::recorder
