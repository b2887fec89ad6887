#pragma once
// Writes frames from any source into a recording (docs/recording-format.md).
//
// Crash and full-disk safety: per frame the PNGs are written first, then one complete line is
// appended to rgb.txt and depth.txt with a single write(2) each (no user-space buffering), so a
// process crash loses at most the frame in progress and leaves a valid, shorter recording. Every
// `sync_interval_s` (and on close) syncfs() makes what was written durable against power loss.
// Write errors and ENOSPC are RecordingError naming the file; frames before the failing one stay
// valid. Not real-time safe: run it on a non-RT thread.
#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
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

// What Recorder and StereoRecorder share: the directory with its calibration file, its two image
// streams and their index files, truth/, groundtruth.txt and tool.txt / tool.yaml, the order of
// timestamps, the periodic sync and closing. Each recorder adds its frame type and its PNGs.
class RecordingWriter {
 public:
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Adds truth/ (call before the first frame). Truth frames that carry a camera pose also go to
  // groundtruth.txt.
  void enable_truth(const recording::TruthInfo& info);
  // Adds the robot's kinematics (call before the first frame): writes tool.yaml; frames with a
  // valid tool_pose then append a line to tool.txt.
  void enable_tool(const recording::ToolGeometry& geometry);
  // Copies a file into the recording under `name` (e.g. the board.yaml a scene was rendered with).
  void copy_in(const std::filesystem::path& source, const std::string& name);

  // Final sync and close; throws RecordingError if that fails.
  void close();

  [[nodiscard]] std::uint64_t frames() const { return frames_; }
  [[nodiscard]] std::uint64_t refused() const { return refused_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return opt_.dir; }

 protected:
  // One image stream: the folder of its PNGs, its index file and what the index lists (the first
  // line of its header).
  struct Stream {
    const char* dir;
    const char* index;
    const char* lists;
  };
  // What a kind of recording is made of.
  struct Layout {
    const char* calibration_file;    // camera.yaml, stereo.yaml
    std::string calibration_text;
    frame::CameraIntrinsics camera;  // the frames' size (a stereo pair's: the left camera's)
    const char* frame_noun;          // what errors call a frame: "frame", "pair"
    std::array<Stream, 2> streams;
  };
  // Creates the layout (the directory must not exist or be empty): both streams' folders, the
  // calibration file and both index files with their headers.
  RecordingWriter(RecorderOptions options, Layout layout);
  ~RecordingWriter();  // closes; errors on this path are swallowed, call close() to see them

  // write() for `Frame`, given what only the recorder knows: `sized` (the frame's buffers fit its
  // own width and height), the timestamp of its line in the second index (a stereo pair's right
  // image has its own) and encode(i), the PNG of stream i, called only for a frame that is written.
  // Checks, order and errors as Recorder::write(). Defined in recorder.cpp, where both recorders use it.
  template <typename Frame, typename Encode>
  bool write_frame(const Frame& f, bool sized, double second_stamp_s, const recording::TruthFrame* truth, Encode encode);
  [[nodiscard]] const frame::CameraIntrinsics& camera() const { return layout_.camera; }
  [[nodiscard]] int png_compression() const { return opt_.png_compression; }

 private:
  // The truth (stamped `stamp`) and the tool pose of one frame, before its index lines.
  void write_extras(const std::string& stamp, double rounded_stamp_s, const recording::TruthFrame* truth,
                    bool tool_pose_valid, const std::array<double, 7>& tool_pose);

  RecorderOptions opt_;
  Layout layout_;
  std::array<recording::AppendFile, 2> index_;
  std::optional<recording::TruthWriter> truth_;
  recording::AppendFile groundtruth_;
  recording::AppendFile tool_;
  std::uint64_t frames_ = 0;
  std::uint64_t refused_ = 0;
  double last_stamp_s_ = 0.0;
  std::chrono::steady_clock::time_point last_sync_;
  bool closed_ = false;
};

// The TUM RGB-D layout: colour as rgb.txt and rgb/, depth as depth.txt and depth/, camera.yaml.
class Recorder : public RecordingWriter {
 public:
  // Creates the layout and writes camera.yaml and the index headers.
  Recorder(RecorderOptions options, const recording::CameraFile& camera);
  // Appends one frame (and its truth, if enabled and given). Returns false, writing nothing, for a
  // frame whose timestamp does not increase after rounding to the file format's microseconds (counted
  // in refused()). Throws RecordingError on write errors.
  bool write(const frame::RgbdFrame& f, const recording::TruthFrame* truth = nullptr);
};

// Writes a stereo recording: the left view as rgb.txt and rgb/ (the TUM layout), the right view as
// right.txt and right/, stereo.yaml, and optionally truth/, groundtruth.txt (the left camera's
// pose) and tool.txt / tool.yaml (docs/recording-format.md, "Stereo recordings"). Per frame both
// PNGs first, then truth and tool lines, then one line each to rgb.txt and right.txt, so a crash
// leaves a valid, shorter recording (right.txt at most one line behind rgb.txt, the replay drops
// the unpaired tail). Same options, safety and errors as Recorder.
class StereoRecorder : public RecordingWriter {
 public:
  StereoRecorder(RecorderOptions options, const frame::StereoCalibration& calibration);
  // Both images carry the left timestamp's file name; the right line gets the right timestamp.
  bool write(const frame::StereoFrame& f, const recording::TruthFrame* truth = nullptr);
};

}  // namespace tt::recorder
