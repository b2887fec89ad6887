#include "manager_socket.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace tt::service::testing {

ManagerSocket::ManagerSocket(bool abstract) {
  const std::string name = "tt-notify-" + std::to_string(::getpid()) + "-" + std::to_string(reinterpret_cast<std::uintptr_t>(this));
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  socklen_t length = 0;
  if (abstract) {
    address_ = "@" + name;
    std::memcpy(a.sun_path + 1, name.data(), name.size());
    length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + name.size());
  } else {
    path_ = (std::filesystem::temp_directory_path() / name).string();
    address_ = path_;
    std::memcpy(a.sun_path, path_.c_str(), path_.size() + 1);
    length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path_.size() + 1);
  }
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0 || ::bind(fd_, reinterpret_cast<const sockaddr*>(&a), length) != 0) {
    throw std::runtime_error("manager socket " + address_ + ": " + std::strerror(errno));
  }
}

ManagerSocket::~ManagerSocket() {
  if (fd_ >= 0) ::close(fd_);
  if (!path_.empty()) ::unlink(path_.c_str());
}

std::optional<std::string> ManagerSocket::receive(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) != 1) return std::nullopt;
  char buffer[4096];
  const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
  if (n < 0) return std::nullopt;
  return std::string(buffer, static_cast<std::size_t>(n));
}

}  // namespace tt::service::testing
