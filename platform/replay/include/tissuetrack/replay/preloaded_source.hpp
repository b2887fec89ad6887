#pragma once
// A recording decoded into memory at open() and delivered at its recorded timestamps on a given
// clock: a camera model that hands over raw frames the way a driver does (no PNG decoding on the
// way), for timing tests and benchmarks on a shared machine. read() is real-time safe (a copy).
// Memory: width x height x 7 bytes per frame (about 2 MB at 640x480); refuses recordings above
// max_frames.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/rt/clock.hpp"

namespace tt::replay {

class PreloadedSource final : public frame::FrameSource {
 public:
  PreloadedSource(std::filesystem::path dir, const rt::Clock& clock, bool loop, std::size_t max_frames = 1200);
  void open() override;
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override { return intr_; }
  void start() override;
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& f) noexcept override;
  void stop() noexcept override {}
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override { return "preloaded:" + dir_.string(); }
  [[nodiscard]] std::size_t frame_count() const noexcept { return frames_.size(); }
  [[nodiscard]] std::vector<std::string> warnings() const override { return warnings_; }

 private:
  std::filesystem::path dir_;
  const rt::Clock& clock_;
  bool loop_;
  std::size_t max_frames_;
  frame::CameraIntrinsics intr_;
  std::vector<frame::RgbdFrame> frames_;
  std::vector<std::string> warnings_;  // the recording's, from ReplaySource::open()
  double pass_s_ = 0.0;  // one pass of the recording including the last frame's period
  std::int64_t start_ns_ = 0;
  std::uint64_t next_ = 0;
  std::int64_t late_tolerance_ns_ = 10'000'000;
  std::atomic<std::uint64_t> delivered_{0}, late_{0};
};

}  // namespace tt::replay
