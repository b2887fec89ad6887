#pragma once
// One V4L2 video node streaming on its own (non-real-time) thread: negotiation, mmap buffers,
// poll/DQBUF with timeouts, conversion (MJPG decoding included) into a Latest<Image>, and recovery
// from disconnects and stalls with exponential back-off. Internal to platform/v4l2.
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "tissuetrack/v4l2/camera_config.hpp"
#include "tissuetrack/v4l2/convert.hpp"
#include "tissuetrack/v4l2/device.hpp"
#include "tissuetrack/v4l2/latest.hpp"
#include "tissuetrack/v4l2/registration.hpp"

namespace tt::v4l2 {

enum class NodeState : int { kIdle, kStreaming, kReconnecting };

class CaptureNode {
 public:
  // `role` is "colour" or "depth". `registration` (depth only, may be null) maps the depth image into
  // the output geometry; `out_w`/`out_h` is the size of the Image this node publishes.
  CaptureNode(std::string role, NodeConfig node, const CameraConfig& camera, DeviceFactory factory,
              EventCounter& events, const DepthRegistration* registration, int out_w, int out_h);
  ~CaptureNode();
  CaptureNode(const CaptureNode&) = delete;
  CaptureNode& operator=(const CaptureNode&) = delete;

  // First connection, synchronous; throws frame::SourceError with a clear message.
  void open();
  void start();
  void stop() noexcept;

  Latest<Image>& latest() noexcept { return latest_; }
  [[nodiscard]] NodeState state() const noexcept { return state_.load(std::memory_order_acquire); }
  [[nodiscard]] std::uint64_t drops() const noexcept { return drops_.load(std::memory_order_acquire); }
  [[nodiscard]] std::uint64_t reconnects() const noexcept { return reconnects_.load(std::memory_order_acquire); }
  [[nodiscard]] std::string last_error() const;
  // What was negotiated, e.g. "/dev/video2 Z16 848x480 @30 fps". Call after open(), before start()
  // (a reconnect renegotiates on the capture thread).
  [[nodiscard]] std::string negotiated() const;
  [[nodiscard]] PixelFormat format() const { return actual_format_; }

 private:
  struct Mapping {
    void* address = nullptr;
    std::size_t length = 0;
  };
  std::string connect();  // empty on success, else the reason
  void disconnect() noexcept;
  void run();
  void handle_buffer(std::uint32_t index, std::uint32_t bytesused, std::uint32_t flags, std::int64_t stamp_ns);
  void drop(const std::string& why);
  void set_error(const std::string& why);
  void lose(const std::string& why);  // go to reconnecting
  bool wait_backoff(std::int64_t ns);

  std::string role_;
  NodeConfig node_;
  CameraConfig camera_;
  DeviceFactory factory_;
  EventCounter& events_;
  const DepthRegistration* registration_;
  int out_w_;
  int out_h_;
  std::unique_ptr<DepthUnits> units_;
  std::vector<float> depth_scratch_;  // depth geometry, before registration
  cv::Mat mjpg_target_[3];            // headers over the Latest slots (MJPG decodes in place)

  std::unique_ptr<V4l2Device> device_;
  std::array<Mapping, 32> maps_{};
  std::uint32_t buffer_count_ = 0;
  PixelFormat actual_format_ = PixelFormat::kYuyv;
  std::uint32_t stride_ = 0;
  std::uint32_t size_image_ = 0;
  double actual_fps_ = 0.0;
  std::string note_;  // e.g. format substitution

  Latest<Image> latest_;
  std::atomic<NodeState> state_{NodeState::kIdle};
  std::atomic<std::uint64_t> drops_{0};
  std::atomic<std::uint64_t> reconnects_{0};
  mutable std::mutex error_mutex_;
  std::string last_error_;

  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_requested_ = false;
  std::thread thread_;
};

}  // namespace tt::v4l2
