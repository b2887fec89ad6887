#include "tissuetrack/replay/replay_source.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>

#include "tissuetrack/rt/clock.hpp"
#include "tum_fixture.hpp"

namespace tt::replay {
namespace {
namespace fs = std::filesystem;
using frame::ReadStatus;
using frame::RgbdFrame;
using testing::TumWriter;

// Reads the next status that is not kNotReady (kAsFastAsRead waits for the reader itself).
ReadStatus next(ReplaySource& s, RgbdFrame& f) {
  ReadStatus st = ReadStatus::kNotReady;
  for (int i = 0; i < 100 && st == ReadStatus::kNotReady; ++i) st = s.read(f);
  return st;
}

void expect_frame_content(const RgbdFrame& f, int i, double depth_scale = 5000.0) {
  for (int r = 0; r < f.height_px; ++r) {
    for (int c = 0; c < f.width_px; ++c) {
      const std::size_t p = static_cast<std::size_t>(r * f.width_px + c);
      const cv::Vec3b want = testing::colour_of(i, r, c);
      ASSERT_EQ(f.bgr[3 * p + 0], want[0]) << "frame " << i << " px " << r << "," << c;
      ASSERT_EQ(f.bgr[3 * p + 1], want[1]);
      ASSERT_EQ(f.bgr[3 * p + 2], want[2]);
      const std::uint16_t u = testing::depth_units_of(i, r, c);
      if (u == 0) {
        ASSERT_TRUE(std::isnan(f.depth_m[p])) << "depth 0 must read as NaN";
      } else {
        ASSERT_FLOAT_EQ(f.depth_m[p], static_cast<float>(u / depth_scale));
      }
    }
  }
}

ReplayOptions at(const fs::path& dir) {
  ReplayOptions o;
  o.dir = dir;
  return o;
}

std::string open_error(const ReplayOptions& o) {
  try {
    ReplaySource s(o);
    s.open();
  } catch (const frame::SourceError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Replay, HandMadeRecordingReplaysInOrder) {
  TumWriter w("replay_basic");
  w.camera(1000.0);
  w.frames(5);
  ReplayOptions o = at(w.dir);
  o.read_ahead = 2;
  ReplaySource s(o);
  s.open();
  EXPECT_EQ(s.frame_count(), 5u);
  EXPECT_EQ(s.intrinsics().width_px, w.width);
  EXPECT_EQ(s.intrinsics().depth_scale_units_per_m, 1000.0);
  RgbdFrame f;
  f.allocate(w.width, w.height);
  s.start();
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(next(s, f), ReadStatus::kFrame) << i;
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(i));
    EXPECT_DOUBLE_EQ(f.stamp_s, std::stod(recording::format_stamp(1305031102.175304 + i / 30.0)));
    expect_frame_content(f, i, 1000.0);
  }
  EXPECT_EQ(next(s, f), ReadStatus::kEndOfStream);
  EXPECT_EQ(next(s, f), ReadStatus::kEndOfStream);
  s.stop();
  EXPECT_EQ(s.health().delivered, 5u);
  EXPECT_EQ(s.health().dropped, 0u);
  EXPECT_EQ(s.describe(), "replay:" + w.dir.string());
}

// A real TUM RGB-D dataset as downloaded: 640x480, headers, 1305031102.xxxxxx names, depth on its own
// clock, an extra depth frame and no camera.yaml (intrinsics come from the shipped TUM camera file).
TEST(Replay, RealTumDatasetReplaysAsItIs) {
  TumWriter w("replay_tum");
  w.width = 640;
  w.height = 480;
  w.frames(3, 1305031102.175304, -0.0123);
  {
    std::ofstream depth(w.dir / "depth.txt", std::ios::app);
    depth << "1305031102.260000 depth/1305031102.260000.png\n";  // no colour within 20 ms
  }
  w.depth_png("depth/1305031102.260000.png", 9);
  const std::string e = open_error(at(w.dir));
  EXPECT_NE(e.find((w.dir / "camera.yaml").string()), std::string::npos) << e;
  EXPECT_NE(e.find("tum_freiburg1.yaml"), std::string::npos) << e;

  ReplayOptions o = at(w.dir);
  o.camera_file = fs::path(TT_TEST_CONFIG_DIR) / "cameras" / "tum_freiburg1.yaml";
  ReplaySource s(o);
  s.open();
  EXPECT_EQ(s.frame_count(), 3u);
  EXPECT_EQ(s.unmatched_depth(), 1u);
  EXPECT_DOUBLE_EQ(s.intrinsics().fx_px, 517.3);
  RgbdFrame f;
  f.allocate(640, 480);
  s.start();
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(next(s, f), ReadStatus::kFrame);
    expect_frame_content(f, i);
  }
  EXPECT_EQ(next(s, f), ReadStatus::kEndOfStream);
}

TEST(Replay, MissingFilesAndEmptyRecordingAreNamedErrors) {
  TumWriter w("replay_bad_open");
  EXPECT_NE(open_error(at(w.dir / "nope")).find("recording directory does not exist"), std::string::npos);
  std::string e = open_error(at(w.dir));
  EXPECT_NE(e.find("camera.yaml: cannot open camera file"), std::string::npos) << e;
  w.camera();
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("rgb.txt: cannot open"), std::string::npos) << e;
  std::ofstream(w.dir / "rgb.txt") << "# color images\n";
  std::ofstream(w.dir / "depth.txt") << "# depth maps\n";
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("empty recording"), std::string::npos) << e;
  // Colour and depth that never come within the tolerance are as empty.
  std::ofstream(w.dir / "rgb.txt") << "1.0 rgb/a.png\n";
  std::ofstream(w.dir / "depth.txt") << "1.5 depth/a.png\n";
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("no colour/depth pair within 0.020 s"), std::string::npos) << e;
}

TEST(Replay, BackwardsTimestampsNameTheLine) {
  TumWriter w("replay_backwards");
  w.camera();
  w.frames(3);
  std::ofstream(w.dir / "rgb.txt", std::ios::app) << "1305031102.0 rgb/x.png\n";
  const std::string e = open_error(at(w.dir));
  EXPECT_NE(e.find("rgb.txt:7: timestamp"), std::string::npos) << e;
  EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
}

TEST(Replay, BadFirstFrameIsAnErrorNamingFileAndLine) {
  TumWriter w("replay_bad_first");
  w.camera();
  w.frames(2);
  cv::imwrite((w.dir / w.depth_file(0)).string(), cv::Mat(w.height, w.width, CV_8UC1, cv::Scalar(3)));
  std::string e = open_error(at(w.dir));
  EXPECT_NE(e.find("depth.txt:4: "), std::string::npos) << e;
  EXPECT_NE(e.find(w.depth_file(0) + ": depth image is 8-bit"), std::string::npos) << e;
  w.width = 16;  // camera.yaml now disagrees with the images
  w.camera();
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("rgb.txt:4: "), std::string::npos) << e;
  EXPECT_NE(e.find("image is 32x24, camera.yaml says 16x24"), std::string::npos) << e;
}

TEST(Replay, CorruptFramesMidStreamAreCountedDrops) {
  TumWriter w("replay_drops");
  w.camera();
  w.frames(6);
  // Frame 1: truncated colour PNG; frame 2: missing depth; frame 3: 8-bit depth; frame 4: wrong size.
  fs::resize_file(w.dir / w.colour_file(1), fs::file_size(w.dir / w.colour_file(1)) / 2);
  fs::remove(w.dir / w.depth_file(2));
  cv::imwrite((w.dir / w.depth_file(3)).string(), cv::Mat(w.height, w.width, CV_8UC1, cv::Scalar(3)));
  cv::imwrite((w.dir / w.colour_file(4)).string(), cv::Mat(w.height + 1, w.width, CV_8UC3));
  ReplaySource s(at(w.dir));
  s.open();
  s.start();
  RgbdFrame f;
  f.allocate(w.width, w.height);
  std::vector<ReadStatus> got;
  for (ReadStatus st = next(s, f); st != ReadStatus::kEndOfStream; st = next(s, f)) {
    got.push_back(st);
    if (st == ReadStatus::kFrame) expect_frame_content(f, got.size() == 1 ? 0 : 5);
    ASSERT_LT(got.size(), 10u);
  }
  const std::vector<ReadStatus> want = {ReadStatus::kFrame, ReadStatus::kDropped, ReadStatus::kDropped,
                                        ReadStatus::kDropped, ReadStatus::kDropped, ReadStatus::kFrame};
  EXPECT_EQ(got, want);
  const auto h = s.health();
  EXPECT_EQ(h.delivered, 2u);
  EXPECT_EQ(h.dropped, 4u);
  EXPECT_NE(std::string(h.last_error).find("rgb.txt:8: "), std::string::npos) << h.last_error;
  EXPECT_NE(std::string(h.last_error).find("image is 32x25"), std::string::npos) << h.last_error;
}

TEST(Replay, IndexCutOffMidLineReplaysShorter) {
  TumWriter w("replay_cut");
  w.camera();
  w.frames(4);
  // A crash while appending the last rgb.txt line leaves half a line without '\n'.
  const auto size = fs::file_size(w.dir / "rgb.txt");
  fs::resize_file(w.dir / "rgb.txt", size - 12);
  ReplaySource s(at(w.dir));
  s.open();
  EXPECT_EQ(s.frame_count(), 3u);
  ASSERT_EQ(s.warnings().size(), 1u);
  EXPECT_NE(s.warnings()[0].find("incomplete last line"), std::string::npos);
  s.start();
  RgbdFrame f;
  f.allocate(w.width, w.height);
  int n = 0;
  while (next(s, f) == ReadStatus::kFrame) ++n;
  EXPECT_EQ(n, 3);
  EXPECT_EQ(s.health().dropped, 0u);
}

TEST(Replay, PacesAtRecordedTimestampsOnAManualClock) {
  TumWriter w("replay_pacing");
  w.camera();
  w.frames(3);
  rt::ManualClock clock(1'000'000'000);
  ReplayOptions o = at(w.dir);
  o.pacing = Pacing::kRecordedTimestamps;
  o.clock = &clock;
  o.speed = 2.0;
  o.read_timeout_ns = 1'000'000'000;
  ReplaySource s(o);
  s.open();
  RgbdFrame f;
  f.allocate(w.width, w.height);
  const std::int64_t t0 = clock.now_ns();
  s.start();
  ASSERT_EQ(s.read(f), ReadStatus::kFrame);  // due at start
  EXPECT_EQ(f.capture_time_ns, t0);
  // At speed 2 frame 1 (recorded 33.3 ms later) is due 16.67 ms after the start.
  const std::int64_t due1 = t0 + std::llround((std::stod(recording::format_stamp(1305031102.175304 + 1 / 30.0)) -
                                               std::stod(recording::format_stamp(1305031102.175304))) / 2.0 * 1e9);
  clock.set_ns(due1 - 1);
  EXPECT_EQ(s.read(f), ReadStatus::kNotReady);
  EXPECT_EQ(s.read(f), ReadStatus::kNotReady);
  clock.set_ns(due1);
  ASSERT_EQ(s.read(f), ReadStatus::kFrame);
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(f.capture_time_ns, due1);
  expect_frame_content(f, 1);
  EXPECT_EQ(s.health().late, 0u);
  clock.set_ns(t0 + 500'000'000);  // far past frame 2's due time
  ASSERT_EQ(s.read(f), ReadStatus::kFrame);
  EXPECT_EQ(s.health().late, 1u);
  EXPECT_EQ(s.read(f), ReadStatus::kEndOfStream);
}

TEST(Replay, LoopKeepsTimestampsIncreasing) {
  TumWriter w("replay_loop");
  w.camera();
  w.frames(3);
  ReplayOptions o = at(w.dir);
  o.loop = true;
  ReplaySource s(o);
  s.open();
  s.start();
  RgbdFrame f;
  f.allocate(w.width, w.height);
  double last = -1.0;
  for (int i = 0; i < 8; ++i) {
    ASSERT_EQ(next(s, f), ReadStatus::kFrame);
    EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(i));
    EXPECT_GT(f.stamp_s, last);
    last = f.stamp_s;
    expect_frame_content(f, i % 3);
  }
  // One loop later the stamp has moved by span + one period (3 frames at 30 Hz = 0.1 s).
  EXPECT_NEAR(last - 1305031102.175304, 2 * 0.1 + 1 / 30.0, 1e-5);
  s.stop();
}

TEST(Replay, WrongFrameBufferFailsWithoutWriting) {
  TumWriter w("replay_buffer");
  w.camera();
  w.frames(1);
  ReplaySource s(at(w.dir));
  s.open();
  s.start();
  RgbdFrame f;
  f.allocate(w.width / 2, w.height);
  EXPECT_EQ(next(s, f), ReadStatus::kFailed);
  EXPECT_NE(std::string(s.health().last_error).find("not allocated"), std::string::npos);
  RgbdFrame before;
  EXPECT_EQ(ReplaySource(at(w.dir)).read(before), ReadStatus::kFailed);  // never opened
}

}  // namespace
}  // namespace tt::replay

namespace tt::replay {
namespace {

// tool.txt / tool.yaml next to the frames of `w` (frames at t0 + i/30 s).
void write_tool(const TumWriter& w, const std::string& lines, bool geometry = true) {
  std::ofstream(w.dir / "tool.txt") << "# timestamp tx ty tz qx qy qz qw\n" << lines;
  if (geometry) std::ofstream(w.dir / "tool.yaml") << "diameter: 0.015\nedge_radius: 0.003\nhead_length: 0.03\n";
}

std::string tool_line(double stamp, double x) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.6f %.6f 0.010000 -0.020000 0 0 0 1\n", stamp, x);
  return buf;
}

TEST(ReplayTool, KinematicPoseGoesWithTheNearestFrameWithinTolerance) {
  TumWriter w("replay_tool");
  w.camera();
  w.frames(5);
  const double t0 = 1305031102.175304;
  // Frames 0, 1, 3 have a pose a few ms off; frame 2 none; frame 4's is 50 ms away (beyond 20 ms).
  write_tool(w, tool_line(t0 + 0 / 30.0 + 0.003, 0.0) + tool_line(t0 + 1 / 30.0 - 0.004, 0.1) +
                    tool_line(t0 + 3 / 30.0 + 0.002, 0.3) + tool_line(t0 + 4 / 30.0 + 0.05, 0.4));
  ReplaySource s(at(w.dir));
  s.open();
  ASSERT_TRUE(s.tool_geometry().has_value());
  EXPECT_DOUBLE_EQ(s.tool_geometry()->diameter_m, 0.015);
  EXPECT_DOUBLE_EQ(s.tool_geometry()->edge_radius_m, 0.003);
  EXPECT_EQ(s.frames_with_tool_pose(), 3u);
  RgbdFrame f;
  f.allocate(w.width, w.height);
  s.start();
  const bool valid[5] = {true, true, false, true, false};
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(next(s, f), ReadStatus::kFrame) << i;
    EXPECT_EQ(f.tool_pose_valid, valid[i]) << "frame " << i;
    if (valid[i]) {
      EXPECT_DOUBLE_EQ(f.tool_pose[0], 0.1 * i);
      EXPECT_DOUBLE_EQ(f.tool_pose[2], -0.02);
      EXPECT_DOUBLE_EQ(f.tool_pose[6], 1.0);
    }
  }
  s.stop();
}

TEST(ReplayTool, WithoutToolFileFramesHaveNoKinematics) {
  TumWriter w("replay_notool");
  w.camera();
  w.frames(2);
  ReplaySource s(at(w.dir));
  s.open();
  EXPECT_FALSE(s.tool_geometry().has_value());
  EXPECT_EQ(s.frames_with_tool_pose(), 0u);
  RgbdFrame f;
  f.allocate(w.width, w.height);
  f.tool_pose_valid = true;  // must be overwritten
  s.start();
  ASSERT_EQ(next(s, f), ReadStatus::kFrame);
  EXPECT_FALSE(f.tool_pose_valid);
  s.stop();
}

TEST(ReplayTool, MalformedLineOrMissingGeometryNameFileAndLine) {
  TumWriter w("replay_badtool");
  w.camera();
  w.frames(2);
  const double t0 = 1305031102.175304;
  write_tool(w, tool_line(t0, 0.0) + "1305031102.300000 0.1 0.2 x 0 0 0 1\n");
  std::string e = open_error(at(w.dir));
  EXPECT_NE(e.find("tool.txt:3"), std::string::npos) << e;
  write_tool(w, tool_line(t0, 0.0) + "1305031102.300000 0.1 0.2 0.3 0 0 0 3\n");
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("tool.txt:3"), std::string::npos) << e;
  EXPECT_NE(e.find("quaternion"), std::string::npos) << e;
  std::filesystem::remove(w.dir / "tool.yaml");
  write_tool(w, tool_line(t0, 0.0), false);
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("tool.yaml"), std::string::npos) << e;
  std::ofstream(w.dir / "tool.yaml") << "diameter: 0.015\nedge_radius: 0.02\n";  // rim larger than the radius
  e = open_error(at(w.dir));
  EXPECT_NE(e.find("tool.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("edge_radius"), std::string::npos) << e;
}

}  // namespace
}  // namespace tt::replay
