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
#include <array>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>

#include "tissuetrack/frame/rgbd_frame.hpp"
#include "tissuetrack/frame/stereo_frame.hpp"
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

namespace detail {
// What both recorders write besides the images: truth/, groundtruth.txt and tool.txt / tool.yaml.
class FrameExtras {
 public:
  void enable_truth(const std::filesystem::path& dir, const recording::TruthInfo& info);
  void enable_tool(const std::filesystem::path& dir, const recording::ToolGeometry& geometry);
  // The truth (stamped `stamp`) and the tool pose of one frame, before its index lines.
  void write(const std::filesystem::path& dir, const std::string& stamp, double rounded_stamp_s,
             const recording::TruthFrame* truth, bool tool_pose_valid, const std::array<double, 7>& tool_pose);
  void close();

 private:
  std::optional<recording::TruthWriter> truth_;
  recording::AppendFile groundtruth_;
  recording::AppendFile tool_;
};

// The recording directory: must not exist or be empty; `subdirs` are created in it.
void create_layout(const std::filesystem::path& dir, std::initializer_list<const char*> subdirs, int png_compression);
// Copies `source` into `dir` as `name`.
void copy_file_in(const std::filesystem::path& dir, const std::filesystem::path& source, const std::string& name);
// The timestamp text of a frame and whether it increases on `last` after rounding (frames > 0).
bool next_stamp(double stamp_s, std::uint64_t frames, double last_stamp_s, std::string& stamp, double& rounded);
}  // namespace detail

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
  detail::FrameExtras extras_;
  std::uint64_t frames_ = 0;
  std::uint64_t refused_ = 0;
  double last_stamp_s_ = 0.0;
  std::chrono::steady_clock::time_point last_sync_;
  bool closed_ = false;
};

// Writes a stereo recording: the left view as rgb.txt and rgb/ (the TUM layout), the right view as
// right.txt and right/, stereo.yaml, and optionally truth/, groundtruth.txt (the left camera's
// pose) and tool.txt / tool.yaml (docs/recording-format.md, "Stereo recordings"). Per frame both
// PNGs first, then truth and tool lines, then one line each to rgb.txt and right.txt, so a crash
// leaves a valid, shorter recording (right.txt at most one line behind rgb.txt, the replay drops
// the unpaired tail). Same options, safety and errors as Recorder.
class StereoRecorder {
 public:
  StereoRecorder(RecorderOptions options, const frame::StereoCalibration& calibration);
  ~StereoRecorder();
  StereoRecorder(const StereoRecorder&) = delete;
  StereoRecorder& operator=(const StereoRecorder&) = delete;

  void enable_truth(const recording::TruthInfo& info);
  void enable_tool(const recording::ToolGeometry& geometry);
  void copy_in(const std::filesystem::path& source, const std::string& name);
  // Both images carry the left timestamp's file name; the right line gets the right timestamp.
  bool write(const frame::StereoFrame& f, const recording::TruthFrame* truth = nullptr);
  void close();

  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  [[nodiscard]] std::uint64_t refused() const { return refused_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return opt_.dir; }

 private:
  RecorderOptions opt_;
  frame::StereoCalibration calibration_;
  recording::AppendFile left_;
  recording::AppendFile right_;
  detail::FrameExtras extras_;
  std::uint64_t frames_ = 0;
  std::uint64_t refused_ = 0;
  double last_stamp_s_ = 0.0;
  std::chrono::steady_clock::time_point last_sync_;
  bool closed_ = false;
};

}  // namespace tt::recorder
