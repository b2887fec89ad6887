#pragma once
// Writes frames from any source into a recording (docs/recording-format.md).
//
// Crash and full-disk safety: per frame the PNGs are written first, then one complete line is
// appended to rgb.txt and depth.txt with a single write(2) each (no user-space buffering), so a
// process crash loses at most the frame in progress and leaves a valid, shorter recording. Every
// `sync_interval_s` (and on close) syncfs() makes what was written durable against power loss.
// Write errors and ENOSPC are RecordingError naming the file; frames before the failing one stay
// valid. Not real-time safe: run it on a non-RT thread.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>

#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/recording/camera_file.hpp"
#include "tissuetrack/recording/file_io.hpp"
#include "tissuetrack/recording/tool_file.hpp"
#include "tissuetrack/recording/truth.hpp"

namespace tt::recorder {

struct RecorderOptions {
  std::filesystem::path dir;     // created; must not exist or be empty
  double sync_interval_s = 1.0;  // wall time between syncfs() calls; 0 = after every frame
  int png_compression = 1;       // zlib level 0..9 (1: fast, what the TUM tools wrote is similar)
};

class Recorder {
 public:
  // Creates the layout and writes camera.yaml and the index headers.
  Recorder(RecorderOptions options, const recording::CameraFile& camera);
  ~Recorder();  // closes; errors on this path are swallowed, call close() to see them
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Adds truth/ (call before the first frame). Truth frames that carry a camera pose also go to
  // groundtruth.txt.
  void enable_truth(const recording::TruthInfo& info);
  // Adds the robot's kinematics (call before the first frame): writes tool.yaml; frames with a
  // valid tool_pose then append a line to tool.txt.
  void enable_tool(const recording::ToolGeometry& geometry);
  // Copies a file into the recording under `name` (e.g. the board.yaml a scene was rendered with).
  void copy_in(const std::filesystem::path& source, const std::string& name);

  // Appends one frame (and its truth, if enabled and given). Returns false, writing nothing, for a
  // frame whose timestamp does not increase after rounding to the file format's microseconds (counted
  // in refused()). Throws RecordingError on write errors.
  bool write(const frame::RgbdFrame& f, const recording::TruthFrame* truth = nullptr);

  // Final sync and close; throws RecordingError if that fails.
  void close();

  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  [[nodiscard]] std::uint64_t refused() const { return refused_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return opt_.dir; }

 private:
  RecorderOptions opt_;
  recording::CameraFile camera_;
  recording::AppendFile rgb_;
  recording::AppendFile depth_;
  std::optional<recording::TruthWriter> truth_;
  recording::AppendFile groundtruth_;
  recording::AppendFile tool_;
  std::uint64_t frames_ = 0;
  std::uint64_t refused_ = 0;
  double last_stamp_s_ = 0.0;
  std::chrono::steady_clock::time_point last_sync_;
  bool closed_ = false;
};

}  // namespace tt::recorder
