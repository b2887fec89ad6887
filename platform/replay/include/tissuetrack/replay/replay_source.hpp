#pragma once
// Replays a recording in the TUM RGB-D layout (docs/recording-format.md) through FrameSource.
//
// open() reads camera.yaml and the index files, associates colour and depth by nearest timestamp and
// decodes the first pair to fail early on a wrong recording. start() runs a reader thread (not
// real-time) that decodes PNGs ahead into a fixed pool of frames; read() hands them out in order
// without allocating, locking or blocking longer than read_timeout_ns. The recording is never loaded
// whole: at most `read_ahead` decoded frames exist at a time. A recording with tool.txt and tool.yaml
// hands each frame the kinematic tool pose nearest its timestamp (frame.tool_pose); without them the
// frames' tool pose is invalid.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/recording/camera_file.hpp"
#include "tissuetrack/recording/frame_codec.hpp"
#include "tissuetrack/recording/index_file.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/rt/clock.hpp"

namespace tt::replay {

enum class Pacing {
  kAsFastAsRead,        // every frame is available as soon as it is decoded (manual-clock runs)
  kRecordedTimestamps,  // a frame becomes available when the clock reaches its recorded time
};

struct ReplayOptions {
  std::filesystem::path dir;
  std::filesystem::path camera_file;  // empty: <dir>/camera.yaml (required then)
  Pacing pacing = Pacing::kAsFastAsRead;
  const rt::Clock* clock = nullptr;   // nullptr: CLOCK_MONOTONIC
  double speed = 1.0;                 // kRecordedTimestamps: recorded seconds per clock second
  bool loop = false;                  // start again at the end; timestamps keep increasing
  double association_tolerance_s = 0.02;  // as TUM's associate.py
  std::size_t read_ahead = 4;         // decoded frames held ahead, 1..kMaxReadAhead
  // How long read() waits for the reader thread when no decoded frame is ready; negative: 1 s for
  // kAsFastAsRead, 0 (never wait) for kRecordedTimestamps.
  std::int64_t read_timeout_ns = -1;
  std::int64_t late_tolerance_ns = 10'000'000;  // delivered later than due + this counts as late
  // tool.txt (the robot's kinematic tool pose): a frame gets the pose nearest its colour timestamp
  // within this (s); none that near leaves the frame's tool pose invalid.
  double tool_tolerance_s = 0.02;
};

class ReplaySource final : public frame::FrameSource, public recording::KinematicsProvider {
 public:
  static constexpr std::size_t kMaxReadAhead = 8;

  explicit ReplaySource(ReplayOptions options);
  ~ReplaySource() override;

  void open() override;
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override { return camera_.intrinsics; }
  void start() override;
  // Real-time safe.
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& frame) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override;

  // After open(): the camera file and the association.
  [[nodiscard]] const recording::CameraFile& camera() const { return camera_; }
  [[nodiscard]] std::size_t frame_count() const { return pairs_.size(); }
  [[nodiscard]] double first_stamp_s() const;
  // The recording's kinematics (tool.yaml), nullopt without tool.txt.
  [[nodiscard]] std::optional<recording::ToolGeometry> tool_geometry() const override;
  // Frames that have a kinematic tool pose within tool_tolerance_s.
  [[nodiscard]] std::size_t frames_with_tool_pose() const;
  // Colour and depth entries left without a partner by the association.
  [[nodiscard]] std::size_t unmatched_colour() const { return colour_.entries.size() - pairs_.size(); }
  [[nodiscard]] std::size_t unmatched_depth() const { return depth_.entries.size() - pairs_.size(); }
  // Notes from open() that are not errors (e.g. an index cut off mid-line by a crash).
  [[nodiscard]] std::vector<std::string> warnings() const override { return warnings_; }

 private:
  struct Impl;
  // "" or the message naming index file and line for pair `pair`, stamped `offset_s` later than
  // recorded (looping).
  std::string decode(std::size_t pair, double offset_s, frame::RgbdFrame& out, recording::DecodeScratch& scratch) const;

  ReplayOptions opt_;
  recording::CameraFile camera_;
  recording::IndexFile colour_;
  recording::IndexFile depth_;
  std::vector<recording::AssociatedPair> pairs_;
  std::optional<recording::ToolKinematics> tool_;
  std::vector<long> tool_index_;  // per pair: index into tool_->poses, -1 for none
  std::vector<std::string> warnings_;
  std::unique_ptr<Impl> impl_;  // the reader thread and the decoded frames
};

}  // namespace tt::replay
