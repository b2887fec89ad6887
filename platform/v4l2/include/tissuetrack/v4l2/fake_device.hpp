#pragma once
// An in-memory V4L2 capture device for tests: it answers the ioctls the driver uses, replays frames
// pushed by the test in any pixel format, and injects faults (an errno on the next VIDIOC_DQBUF, a
// disconnect, a stall by pushing nothing, a format the driver did not ask for, a short buffer).
// FakeCamera is the "hardware" shared by every FakeV4l2Device the factory opens, so a reconnect
// after unplug()/plug() meets the same camera. Not real-time safe (uses a mutex); tests only.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "tissuetrack/v4l2/device.hpp"

namespace tt::v4l2 {

struct FakeFormat {
  std::uint32_t fourcc = 0;
  int width = 640;
  int height = 480;
  std::vector<int> fps{30};
};

class FakeCamera : public std::enable_shared_from_this<FakeCamera> {
 public:
  struct Options {
    std::string path = "/dev/video0";
    std::string driver = "fake";
    std::string card = "Fake camera";
    std::string bus = "fake:0";
    std::vector<FakeFormat> formats;
    // S_FMT answers with this fourcc whatever was asked (0: honour the request when listed).
    std::uint32_t force_fourcc = 0;
    // Extra bytes at the end of every row (bytesperline = width * bpp + row_padding_bytes).
    std::uint32_t row_padding_bytes = 0;
    std::uint32_t max_buffers = 8;
  };
  explicit FakeCamera(Options options);

  // Queues one frame; `bytesused` overrides the reported size (a short buffer), `error_flag` sets
  // V4L2_BUF_FLAG_ERROR. The bytes are the raw buffer contents with the negotiated layout.
  void push_frame(std::vector<std::uint8_t> bytes, std::int64_t timestamp_ns,
                  std::optional<std::uint32_t> bytesused = std::nullopt, bool error_flag = false);
  // The next VIDIOC_DQBUF fails with this errno (EAGAIN, EIO, ENODEV, ...).
  void push_error(int errno_value);
  // Device gone: every call on an open handle fails with ENODEV, open() with ENOENT.
  void unplug();
  void plug();

  [[nodiscard]] int opens() const;
  [[nodiscard]] int stream_ons() const;
  // Bytes per row of the negotiated format.
  [[nodiscard]] std::uint32_t stride() const;
  [[nodiscard]] const Options& options() const { return options_; }

  [[nodiscard]] DeviceFactory factory();

 private:
  friend class FakeV4l2Device;
  struct Event {
    int error = 0;
    std::vector<std::uint8_t> bytes;
    std::int64_t timestamp_ns = 0;
    std::optional<std::uint32_t> bytesused;
    bool error_flag = false;
  };
  Options options_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Event> script_;
  bool plugged_ = true;
  int opens_ = 0;
  int stream_ons_ = 0;
  std::uint32_t generation_ = 0;  // bumps on unplug so stale handles stay dead
  // Negotiated state (one open handle at a time).
  std::uint32_t fourcc_ = 0;
  int width_ = 0;
  int height_ = 0;
  std::uint32_t stride_ = 0;
  std::uint32_t size_image_ = 0;
  std::uint32_t fps_ = 30;
  bool streaming_ = false;
  std::vector<std::vector<std::uint8_t>> buffers_;
  std::deque<std::uint32_t> queued_;
  std::uint32_t sequence_ = 0;
};

class FakeV4l2Device final : public V4l2Device {
 public:
  explicit FakeV4l2Device(std::shared_ptr<FakeCamera> camera) : camera_(std::move(camera)) {}
  int open(const std::string& path) override;
  void close() noexcept override;
  int ioctl(unsigned long request, void* arg) noexcept override;
  void* mmap(std::size_t length, std::uint32_t offset) noexcept override;
  void munmap(void* address, std::size_t length) noexcept override;
  int poll(int timeout_ms) noexcept override;

 private:
  int handle_ioctl(unsigned long request, void* arg);
  std::shared_ptr<FakeCamera> camera_;
  bool open_ = false;
  std::uint32_t generation_ = 0;
};

}  // namespace tt::v4l2
