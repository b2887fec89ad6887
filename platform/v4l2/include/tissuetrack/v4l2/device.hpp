#pragma once
// The thin boundary between the V4L2 driver and a video node: open/ioctl/mmap/poll/close. The real
// implementation calls the kernel; tests use FakeV4l2Device (fake_device.hpp), which replays frames
// and injects faults. Every call returns errors as negative errno values, never throws.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace tt::v4l2 {

class V4l2Device {
 public:
  virtual ~V4l2Device() = default;
  V4l2Device() = default;
  V4l2Device(const V4l2Device&) = delete;
  V4l2Device& operator=(const V4l2Device&) = delete;

  // Opens the node non-blocking. 0 or -errno.
  virtual int open(const std::string& path) = 0;
  virtual void close() noexcept = 0;
  // One V4L2 ioctl (EINTR retried). 0 or -errno.
  virtual int ioctl(unsigned long request, void* arg) noexcept = 0;
  // Maps a buffer reported by VIDIOC_QUERYBUF; nullptr on failure.
  virtual void* mmap(std::size_t length, std::uint32_t offset) noexcept = 0;
  virtual void munmap(void* address, std::size_t length) noexcept = 0;
  // Waits for a frame: >0 the poll revents (POLLIN, POLLERR...), 0 on timeout, -errno on error.
  virtual int poll(int timeout_ms) noexcept = 0;
};

// Makes a fresh, closed device object; called at open() and at every reconnect.
using DeviceFactory = std::function<std::unique_ptr<V4l2Device>()>;

// The kernel device (open(2), ioctl(2), mmap(2), poll(2)).
class KernelV4l2Device final : public V4l2Device {
 public:
  ~KernelV4l2Device() override { close(); }
  int open(const std::string& path) override;
  void close() noexcept override;
  int ioctl(unsigned long request, void* arg) noexcept override;
  void* mmap(std::size_t length, std::uint32_t offset) noexcept override;
  void munmap(void* address, std::size_t length) noexcept override;
  int poll(int timeout_ms) noexcept override;

 private:
  int fd_ = -1;
};

[[nodiscard]] DeviceFactory kernel_device_factory();

}  // namespace tt::v4l2
