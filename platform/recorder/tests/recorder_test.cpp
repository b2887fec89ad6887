#include "tissuetrack/recorder/recorder.hpp"

#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>

#include "tissuetrack/recording/layout.hpp"
#include "tissuetrack/recording/truth.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace tt::recorder {
namespace {
namespace fs = std::filesystem;
using frame::ReadStatus;
using frame::RgbdFrame;

constexpr int kW = 40;
constexpr int kH = 30;

recording::CameraFile camera() {
  recording::CameraFile c;
  c.intrinsics.width_px = kW;
  c.intrinsics.height_px = kH;
  c.intrinsics.fx_px = 40;
  c.intrinsics.fy_px = 40;
  c.intrinsics.cx_px = 20;
  c.intrinsics.cy_px = 15;
  return c;
}

// Pseudo-random content (so PNGs do not compress to nothing) that identifies the frame.
RgbdFrame synthetic(int i) {
  RgbdFrame f;
  f.allocate(kW, kH);
  std::uint32_t x = 2463534242u + static_cast<std::uint32_t>(i);
  for (std::size_t p = 0; p < f.pixel_count(); ++p) {
    x ^= x << 13; x ^= x >> 17; x ^= x << 5;
    f.bgr[3 * p] = static_cast<std::uint8_t>(x);
    f.bgr[3 * p + 1] = static_cast<std::uint8_t>(x >> 8);
    f.bgr[3 * p + 2] = static_cast<std::uint8_t>(i);
    f.depth_m[p] = (x % 11 == 0) ? RgbdFrame::kNoDepth : 0.4f + static_cast<float>(x % 1000) * 1e-4f;
  }
  f.stamp_s = 100.0 + i / 30.0;
  f.sequence = static_cast<std::uint64_t>(i);
  return f;
}

fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("tt_rec_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Replays `dir` as fast as possible and returns the frames (checked against synthetic()).
int replay_and_check(const fs::path& dir, bool* ok) {
  replay::ReplayOptions o;
  o.dir = dir;
  replay::ReplaySource s(o);
  s.open();
  s.start();
  RgbdFrame f;
  f.allocate(kW, kH);
  int n = 0;
  *ok = true;
  for (ReadStatus st = s.read(f); st != ReadStatus::kEndOfStream; st = s.read(f)) {
    if (st != ReadStatus::kFrame) {
      *ok = false;
      break;
    }
    const RgbdFrame want = synthetic(n);
    if (f.bgr != want.bgr || std::abs(f.stamp_s - want.stamp_s) > 1e-6) *ok = false;
    for (std::size_t p = 0; p < f.pixel_count(); ++p) {
      const bool both_nan = std::isnan(want.depth_m[p]) && std::isnan(f.depth_m[p]);
      if (!both_nan && !(std::abs(f.depth_m[p] - want.depth_m[p]) <= 0.5f / 5000.0f + 1e-6f)) *ok = false;
    }
    ++n;
  }
  return n;
}

TEST(Recorder, RecordThenReplayGivesTheSameFrames) {
  const fs::path dir = temp_dir("roundtrip");
  {
    Recorder r({.dir = dir, .sync_interval_s = 0.0, .png_compression = 1}, camera());
    for (int i = 0; i < 6; ++i) EXPECT_TRUE(r.write(synthetic(i)));
    EXPECT_EQ(r.frames(), 6u);
    r.close();
  }
  bool ok = false;
  EXPECT_EQ(replay_and_check(dir, &ok), 6);
  EXPECT_TRUE(ok);
  const recording::CameraFile c = recording::read_camera_file(dir / "camera.yaml");
  EXPECT_EQ(c.intrinsics.fx_px, 40.0);
  fs::remove_all(dir);
}

TEST(Recorder, CrashMidLineLeavesAValidShorterRecording) {
  const fs::path dir = temp_dir("crash");
  {
    Recorder r({.dir = dir, .sync_interval_s = 1.0, .png_compression = 1}, camera());
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(r.write(synthetic(i)));
  }
  // Cut rgb.txt inside its last line (as a crash during the append would).
  const fs::path rgb = dir / "rgb.txt";
  fs::resize_file(rgb, fs::file_size(rgb) - 7);
  bool ok = false;
  EXPECT_EQ(replay_and_check(dir, &ok), 4);
  EXPECT_TRUE(ok);
  // Cut depth.txt as well, right after a timestamp.
  const fs::path depth = dir / "depth.txt";
  fs::resize_file(depth, fs::file_size(depth) - std::string(" depth/100.133333.png\n").size() - 30);
  EXPECT_EQ(replay_and_check(dir, &ok), 3);
  EXPECT_TRUE(ok);
  fs::remove_all(dir);
}

TEST(Recorder, RefusesNonIncreasingStampsAndBadFrames) {
  const fs::path dir = temp_dir("refuse");
  Recorder r({.dir = dir, .sync_interval_s = 1.0, .png_compression = 1}, camera());
  EXPECT_TRUE(r.write(synthetic(1)));
  RgbdFrame same = synthetic(2);
  same.stamp_s = synthetic(1).stamp_s + 1e-8;  // equal after rounding to microseconds
  EXPECT_FALSE(r.write(same));
  EXPECT_FALSE(r.write(synthetic(0)));
  EXPECT_EQ(r.refused(), 2u);
  RgbdFrame small;
  small.allocate(kW - 1, kH);
  small.stamp_s = 200.0;
  EXPECT_THROW(r.write(small), recording::RecordingError);
  r.close();
  EXPECT_THROW(r.write(synthetic(5)), recording::RecordingError);
  EXPECT_THROW(Recorder({.dir = dir, .sync_interval_s = 1.0, .png_compression = 1}, camera()),
               recording::RecordingError);  // not empty
  fs::remove_all(dir);
}

// Records into `dir` until a write fails; returns the error text, and the frames that made it.
std::string record_until_failure(const fs::path& dir, std::uint64_t* frames) {
  Recorder r({.dir = dir, .sync_interval_s = 1.0, .png_compression = 0}, camera());
  try {
    for (int i = 0; i < 10000; ++i) {
      r.write(synthetic(i));
      *frames = r.frames();
    }
  } catch (const recording::RecordingError& e) {
    return e.what();
  }
  return "(no error)";
}

// Child-process exit codes of the full-disk tests.
constexpr int kChildOk = 0;
constexpr int kChildNoMount = 77;
constexpr int kChildWrongError = 10;
constexpr int kChildBadReplay = 11;

// Runs `child` in a child process that sees a tmpfs of `size` (e.g. "256k") mounted on `dir` in a
// private mount namespace: a real full disk. Returns the child's exit code (kChildNoMount when no
// tmpfs could be mounted here); an exception in the child is kChildBadReplay.
int on_full_disk(const fs::path& dir, const char* size, const std::function<int()>& child) {
  fs::create_directories(dir);
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    if (::unshare(CLONE_NEWNS) != 0 && ::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) ::_exit(kChildNoMount);
    if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) ::_exit(kChildNoMount);
    const std::string options = std::string("size=") + size;
    if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, options.c_str()) != 0) ::_exit(kChildNoMount);
    try {
      ::_exit(child());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
      ::_exit(kChildBadReplay);
    }
  }
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  fs::remove_all(dir);
  return WEXITSTATUS(status);
}

// A real full disk: a 256 KiB tmpfs in a private mount namespace of a child process.
TEST(Recorder, FullDiskIsReportedAndTheRecordingStaysValid) {
  const fs::path dir = temp_dir("enospc");
  const int rc = on_full_disk(dir, "256k", [&] {
    std::uint64_t frames = 0;
    const std::string e = record_until_failure(dir / "rec", &frames);
    std::fprintf(stderr, "recorder reported: %s (after %llu frames)\n", e.c_str(),
                 static_cast<unsigned long long>(frames));
    if (e.find("No space left on device") == std::string::npos || e.find(dir.string()) == std::string::npos) {
      return kChildWrongError;
    }
    bool ok = false;
    const int n = replay_and_check(dir / "rec", &ok);
    return ok && n == static_cast<int>(frames) && n > 0 ? kChildOk : kChildBadReplay;
  });
  if (rc == kChildNoMount) GTEST_SKIP() << "cannot mount a private tmpfs here (needs CAP_SYS_ADMIN or user namespaces)";
  EXPECT_EQ(rc, kChildOk) << "10: wrong or missing error, 11: recording not valid after ENOSPC";
}

// Records frames with truth into `dir` until a write fails; returns the error text.
std::string record_with_truth_until_failure(const fs::path& dir, std::uint64_t* frames) {
  Recorder r({.dir = dir, .sync_interval_s = 1.0, .png_compression = 0}, camera());
  recording::TruthInfo info;
  info.scene = "test";
  info.surface_vertices = 8000;  // a truth frame much larger than its images: the disk fills on the truth
  info.triangles = {{0, 1, 2}};
  info.tool_diameter_m = 0.015;
  info.tool_length_m = 0.1;
  r.enable_truth(info);
  try {
    for (int i = 0; i < 10000; ++i) {
      recording::TruthFrame t;
      t.surface_m.assign(info.surface_vertices, {0.001f * static_cast<float>(i), 0.0f, 0.0f});
      r.write(synthetic(i), &t);
      *frames = r.frames();
    }
  } catch (const recording::RecordingError& e) {
    return e.what();
  }
  return "(no error)";
}

// A disk that fills up while frames and their truth are written: every frame in the index has its
// truth, and the count the recorder reports is what replays (it used to index a frame whose truth
// was never written, and `track` then failed on the truth).
TEST(Recorder, FullDiskWithTruthKeepsIndexAndTruthConsistent) {
  const fs::path dir = temp_dir("enospc_truth");
  const int rc = on_full_disk(dir, "512k", [&] {
    std::uint64_t frames = 0;
    const std::string e = record_with_truth_until_failure(dir / "rec", &frames);
    std::fprintf(stderr, "recorder reported: %s (after %llu frames)\n", e.c_str(), static_cast<unsigned long long>(frames));
    if (e.find("No space left on device") == std::string::npos) return kChildWrongError;
    bool ok = false;
    const int n = replay_and_check(dir / "rec", &ok);
    const recording::TruthReader truth(dir / "rec");
    std::fprintf(stderr, "replayed %d frames, truth for %zu\n", n, truth.size());
    bool all_have_truth = true;
    for (int i = 0; i < n; ++i) all_have_truth = all_have_truth && truth.find(synthetic(i).stamp_s).has_value();
    // The frame being written when the disk filled may have its truth without its index lines: a
    // truth frame no image refers to is never read.
    const bool truth_count_ok = truth.size() == static_cast<std::size_t>(n) || truth.size() == static_cast<std::size_t>(n) + 1;
    return ok && n == static_cast<int>(frames) && all_have_truth && truth_count_ok ? kChildOk : kChildBadReplay;
  });
  if (rc == kChildNoMount) GTEST_SKIP() << "cannot mount a private tmpfs here (needs CAP_SYS_ADMIN or user namespaces)";
  EXPECT_EQ(rc, kChildOk) << "10: wrong or missing error, 11: index and truth disagree after ENOSPC";
}

// A write error that needs no privileges: the file size limit (EFBIG) in a child process.
TEST(Recorder, WriteErrorIsReportedAndTheRecordingStaysValid) {
  const fs::path dir = temp_dir("efbig");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) try {
    ::signal(SIGXFSZ, SIG_IGN);
    // Bytes per file: each uncompressed PNG fits, rgb.txt overflows mid-line after ~130 frames.
    const rlimit lim{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    std::uint64_t frames = 0;
    const std::string e = record_until_failure(dir, &frames);
    const rlimit unlimited{RLIM_INFINITY, RLIM_INFINITY};
    ::setrlimit(RLIMIT_FSIZE, &unlimited);
    if (e.find("File too large") == std::string::npos) ::_exit(kChildWrongError);
    bool ok = false;
    const int n = replay_and_check(dir, &ok);
    std::fprintf(stderr, "recorder reported: %s; %d frames replayed\n", e.c_str(), n);
    ::_exit(ok && n == static_cast<int>(frames) && n > 0 ? kChildOk : kChildBadReplay);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "child: %s\n", e.what());
    ::_exit(kChildBadReplay);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  fs::remove_all(dir);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), kChildOk) << "10: wrong or missing error, 11: recording not valid after the error";
}

}  // namespace
}  // namespace tt::recorder
