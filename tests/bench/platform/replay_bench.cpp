// Replay throughput: 640x480 frames decoded per second on the reader thread (read as fast as the
// consumer takes them), against a plain single-threaded cv::imread loop over the same files in the
// same run. Prints figures; asserts nothing.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "tissuetrack/recorder/recorder.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 120;
  const fs::path dir = fs::temp_directory_path() / ("tt_replay_bench_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  tt::recording::CameraFile cam;  // 640x480 defaults
  {
    tt::recorder::Recorder rec({.dir = dir, .sync_interval_s = 10.0, .png_compression = 1}, cam);
    tt::frame::RgbdFrame f;
    f.allocate(cam.intrinsics.width_px, cam.intrinsics.height_px);
    std::uint32_t x = 12345;
    for (int i = 0; i < frames; ++i) {
      // Smooth content with some texture, like a camera image (pure noise would not compress).
      for (int v = 0; v < f.height_px; ++v) {
        for (int u = 0; u < f.width_px; ++u) {
          const auto p = static_cast<std::size_t>(v * f.width_px + u);
          x = x * 1664525u + 1013904223u;
          f.bgr[3 * p] = static_cast<std::uint8_t>(u / 3 + i);
          f.bgr[3 * p + 1] = static_cast<std::uint8_t>(v / 2);
          f.bgr[3 * p + 2] = static_cast<std::uint8_t>((u + v) / 5 + (x >> 30));
          f.depth_m[p] = 0.5f + 0.0002f * static_cast<float>(u) + 0.00005f * static_cast<float>(x >> 28);
        }
      }
      f.stamp_s = 1000.0 + i / 30.0;
      rec.write(f);
    }
    rec.close();
  }

  // Baseline: decode every PNG on one thread with cv::imread.
  const auto colour = tt::recording::read_index(dir / "rgb.txt");
  const auto depth = tt::recording::read_index(dir / "depth.txt");
  auto t0 = Clock::now();
  for (std::size_t i = 0; i < colour.entries.size(); ++i) {
    const cv::Mat c = cv::imread((dir / colour.entries[i].file).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat d = cv::imread((dir / depth.entries[i].file).string(), cv::IMREAD_UNCHANGED);
    if (c.empty() || d.empty()) return 1;
  }
  const double base_s = std::chrono::duration<double>(Clock::now() - t0).count();

  tt::replay::ReplayOptions o;
  o.dir = dir;
  o.read_ahead = 4;
  tt::replay::ReplaySource src(o);
  src.open();
  tt::frame::RgbdFrame f;
  f.allocate(cam.intrinsics.width_px, cam.intrinsics.height_px);
  t0 = Clock::now();
  src.start();
  int got = 0;
  while (true) {
    const auto st = src.read(f);
    if (st == tt::frame::ReadStatus::kFrame) ++got;
    if (st == tt::frame::ReadStatus::kEndOfStream || st == tt::frame::ReadStatus::kFailed) break;
  }
  const double replay_s = std::chrono::duration<double>(Clock::now() - t0).count();
  src.stop();
  std::printf("replay 640x480: %d frames in %.3f s = %.1f frames/s (decode, depth->metres, copy to consumer)\n", got,
              replay_s, got / replay_s);
  std::printf("baseline cv::imread colour+depth, one thread: %.1f frames/s; replay/baseline = %.2f\n",
              frames / base_s, (got / replay_s) / (frames / base_s));
  fs::remove_all(dir);
  return 0;
}
