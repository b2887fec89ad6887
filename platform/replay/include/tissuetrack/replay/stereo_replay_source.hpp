#pragma once
// Replays a stereo recording (docs/recording-format.md, "Stereo recordings": stereo.yaml, the left
// view as rgb.txt / rgb/, the right view as right.txt / right/, optional tool.txt / tool.yaml)
// through frame::StereoSource, with the strictness of ReplaySource.
//
// open() reads stereo.yaml and both index files and pairs them line by line: the n-th right entry
// belongs to the n-th left entry and must carry its timestamp (within pair_tolerance_s), else an
// error naming right.txt's line and both timestamps. rgb.txt one entry longer than right.txt is
// what a crash between the two index lines leaves: that last left entry is dropped with a warning;
// any other difference in length is an error. The first pair is decoded at open(), where a
// missing, corrupt or wrongly sized image is an error naming the index file, line and image; later
// such pairs are drops (read() returns kDropped, health() names the file). start() runs a reader
// thread that decodes ahead into a fixed pool; read() is real-time safe (copies, no allocation,
// no lock).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tissuetrack/frame/stereo_frame.hpp"
#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/replay/replay_source.hpp"

namespace tt::replay {

struct StereoReplayOptions {
  std::filesystem::path dir;
  Pacing pacing = Pacing::kAsFastAsRead;
  const rt::Clock* clock = nullptr;   // nullptr: CLOCK_MONOTONIC
  double speed = 1.0;
  std::size_t read_ahead = 4;         // 1..kMaxReadAhead decoded pairs ahead
  std::int64_t read_timeout_ns = -1;  // as ReplayOptions
  std::int64_t late_tolerance_ns = 10'000'000;
  double pair_tolerance_s = 0.001;    // |t_right - t_left| allowed on one line pair
  double tool_tolerance_s = 0.02;
};

class StereoReplaySource final : public frame::StereoSource, public recording::KinematicsProvider {
 public:
  static constexpr std::size_t kMaxReadAhead = 8;

  explicit StereoReplaySource(StereoReplayOptions options);
  ~StereoReplaySource() override;

  void open() override;
  [[nodiscard]] frame::StereoCalibration calibration() const override { return calibration_; }
  void start() override;
  [[nodiscard]] frame::ReadStatus read(frame::StereoFrame& frame) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] std::optional<recording::ToolGeometry> tool_geometry() const override;

  [[nodiscard]] std::size_t frame_count() const { return pairs_; }
  [[nodiscard]] std::vector<std::string> warnings() const { return warnings_; }

 private:
  struct Impl;
  // "" or the message naming index file, line and image for pair i.
  std::string decode(std::size_t i, frame::StereoFrame& out, recording::DecodeScratch& scratch) const;

  StereoReplayOptions opt_;
  frame::StereoCalibration calibration_;
  recording::IndexFile left_;
  recording::IndexFile right_;
  std::size_t pairs_ = 0;
  std::optional<recording::ToolKinematics> tool_;
  std::vector<long> tool_index_;
  std::vector<std::string> warnings_;
  std::unique_ptr<Impl> impl_;  // the reader thread and the decoded pairs
};

}  // namespace tt::replay
