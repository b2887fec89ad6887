#pragma once
// A libcamera camera (e.g. a Raspberry Pi CSI sensor) as a FrameSource: camera selected by id, one
// colour stream configured and validated, buffers from FrameBufferAllocator mapped once, a fixed set
// of requests recycled (Request::ReuseBuffers) from the completion handler, which converts each
// frame into a triple buffer. Depth, which such cameras lack, comes from a paired FrameSource (e.g.
// a V4L2 Z16 node registered into this camera), matched by timestamp.
#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/v4l2/camera_config.hpp"
#include "tissuetrack/v4l2/latest.hpp"

namespace tt::libcamera {

struct CameraInfo {
  std::string id;
  std::string model;  // from the camera's properties, empty if unknown
};

// Cameras libcamera sees (starts a camera manager). Not real-time safe.
[[nodiscard]] std::vector<CameraInfo> list_cameras();
// Says plainly when there is none.
void print_cameras(std::ostream& out, const std::vector<CameraInfo>& cameras);

class LibcameraSource final : public frame::FrameSource {
 public:
  // `depth` (may be null): a source delivering depth already in this camera's geometry (a V4L2
  // depth node whose calibration registers it into the colour camera); it is opened, started and
  // stopped with this one and must have read_timeout 0.
  explicit LibcameraSource(v4l2::CameraConfig config, std::unique_ptr<frame::FrameSource> depth = nullptr);
  ~LibcameraSource() override;

  void open() override;
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override { return output_; }
  void start() override;
  // Real-time safe: waits at most camera.read_timeout. kFrame, kDropped (a failed or short
  // frame, an unpaired one), kFailed (camera disconnected or stalled; the depth source failed),
  // kNotReady on timeout.
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& frame) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] std::string negotiated() const { return negotiated_; }

 private:
  struct Impl;
  void complete(void* request) noexcept;
  v4l2::CameraConfig config_;
  std::unique_ptr<frame::FrameSource> depth_;
  frame::CameraIntrinsics output_;
  std::unique_ptr<Impl> impl_;
  std::string negotiated_;
  v4l2::Latest<v4l2::Image> latest_;
  v4l2::EventCounter events_;
  frame::RgbdFrame depth_frame_;
  bool colour_fresh_ = false;
  bool depth_fresh_ = false;
  bool reported_down_ = false;
  std::uint64_t reported_drops_ = 0;
  std::atomic<bool> running_{false};
  std::atomic<bool> disconnected_{false};
  std::atomic<std::int64_t> last_completion_ns_{0};
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::uint64_t> drops_{0};
  std::atomic<int> last_fault_{0};  // 0 none, 1 frame error, 2 short buffer, 3 unpaired
  std::atomic<bool> bad_frame_{false};
};

// Builds (does not open) a source from the text after "libcamera:": a camera id, or a YAML file
// with a `camera` section whose `libcamera` mapping configures the stream and whose `depth` node, if
// set, becomes the paired V4L2 depth source (registered into this camera by the calibration).
// `calibration_file` (may be empty) replaces the config's calibration. Throws frame::SourceError.
[[nodiscard]] std::unique_ptr<LibcameraSource> make_source(const std::string& argument,
                                                           const std::filesystem::path& calibration_file = {});

}  // namespace tt::libcamera
