#include "tissuetrack/v4l2/device.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace tt::v4l2 {

int KernelV4l2Device::open(const std::string& path) {
  close();
  fd_ = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  return fd_ < 0 ? -errno : 0;
}

void KernelV4l2Device::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

int KernelV4l2Device::ioctl(unsigned long request, void* arg) noexcept {
  if (fd_ < 0) return -EBADF;
  int r = 0;
  do {
    r = ::ioctl(fd_, request, arg);
  } while (r < 0 && errno == EINTR);
  return r < 0 ? -errno : 0;
}

void* KernelV4l2Device::mmap(std::size_t length, std::uint32_t offset) noexcept {
  void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, static_cast<off_t>(offset));
  return p == MAP_FAILED ? nullptr : p;
}

void KernelV4l2Device::munmap(void* address, std::size_t length) noexcept {
  if (address != nullptr) ::munmap(address, length);
}

int KernelV4l2Device::poll(int timeout_ms) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r < 0) return errno == EINTR ? 0 : -errno;
  return r == 0 ? 0 : p.revents;
}

DeviceFactory kernel_device_factory() {
  return [] { return std::make_unique<KernelV4l2Device>(); };
}

}  // namespace tt::v4l2
