#pragma once
// A camera on V4L2 video nodes as a FrameSource: a colour node, a depth (Z16) node, or both (an
// RGB-D camera such as a RealSense D4xx over UVC), paired by timestamp and with depth registered
// into the colour camera. Each node streams on its own capture thread (poll with timeouts, MJPG
// decoding, reconnect with back-off); read() only picks up the newest converted images.
#include <atomic>
#include <memory>
#include <string>

#include "tissuetrack/frame/frame_source.hpp"
#include "tissuetrack/v4l2/camera_config.hpp"
#include "tissuetrack/v4l2/device.hpp"
#include "tissuetrack/v4l2/latest.hpp"
#include "tissuetrack/v4l2/registration.hpp"

namespace tt::v4l2 {

class CaptureNode;

class V4l2Source final : public frame::FrameSource {
 public:
  // `colour_factory`/`depth_factory` make the device objects (kernel devices by default; tests pass
  // FakeCamera::factory()).
  explicit V4l2Source(CameraConfig config, DeviceFactory colour_factory = kernel_device_factory(),
                      DeviceFactory depth_factory = kernel_device_factory());
  ~V4l2Source() override;

  void open() override;
  [[nodiscard]] frame::CameraIntrinsics intrinsics() const override { return output_; }
  void start() override;
  // Real-time safe: waits at most camera.read_timeout for a new (paired) frame. kFrame with a new
  // frame; kDropped once after frames were lost (driver error, short or corrupt buffer, unpaired or
  // overwritten); kFailed while a node is disconnected or stalled and being reconnected (at once
  // on the first read after the loss, then after waiting up to the timeout for it to recover);
  // kNotReady on timeout.
  [[nodiscard]] frame::ReadStatus read(frame::RgbdFrame& frame) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] frame::SourceHealth health() const noexcept override;
  [[nodiscard]] std::string describe() const override;
  // What each node negotiated (format actually used, rate, buffers); valid after open().
  [[nodiscard]] std::string negotiated() const;
  [[nodiscard]] const CameraConfig& config() const { return config_; }

 private:
  [[nodiscard]] std::uint64_t total_drops() const noexcept;
  CameraConfig config_;
  DeviceFactory colour_factory_;
  DeviceFactory depth_factory_;
  frame::CameraIntrinsics output_;
  std::unique_ptr<DepthRegistration> registration_;
  std::unique_ptr<CaptureNode> colour_;
  std::unique_ptr<CaptureNode> depth_;
  EventCounter events_;
  bool started_ = false;
  // Reader state (read() is called from one thread).
  bool colour_fresh_ = false;
  bool depth_fresh_ = false;
  std::uint64_t reported_drops_ = 0;
  bool reported_down_ = false;
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::uint64_t> unpaired_{0};
  std::atomic<bool> bad_frame_{false};
};

}  // namespace tt::v4l2
