#include "tissuetrack/service/notifier.hpp"

#include <cstddef>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace tt::service {

Notifier::Notifier(std::string_view socket_address) {
  if (socket_address.empty()) return;
  const bool abstract = socket_address.front() == '@';
  if (socket_address.front() != '/' && !abstract) {
    throw std::runtime_error("service notify socket '" + std::string(socket_address) +
                             "': expected an absolute path or @name");
  }
  if (socket_address.size() > sizeof address_.sun_path - (abstract ? 0 : 1)) {
    throw std::runtime_error("service notify socket '" + std::string(socket_address) + "': longer than " +
                             std::to_string(sizeof address_.sun_path - 1) + " bytes");
  }
  address_.sun_family = AF_UNIX;
  std::memcpy(address_.sun_path, socket_address.data(), socket_address.size());
  if (abstract) address_.sun_path[0] = '\0';  // the abstract namespace: a leading NUL, no terminator
  address_length_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + socket_address.size() + (abstract ? 0 : 1));
  // Non-blocking: a real-time thread never waits for the manager.
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) {
    throw std::runtime_error("service notify socket '" + std::string(socket_address) + "': " + std::strerror(errno));
  }
}

Notifier Notifier::from_environment() {
  const char* s = std::getenv("NOTIFY_SOCKET");
  return Notifier(s ? std::string_view(s) : std::string_view());
}

Notifier::Notifier(Notifier&& other) noexcept
    : fd_(other.fd_), address_(other.address_), address_length_(other.address_length_) {
  other.fd_ = -1;
}

Notifier& Notifier::operator=(Notifier&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    address_ = other.address_;
    address_length_ = other.address_length_;
    other.fd_ = -1;
  }
  return *this;
}

Notifier::~Notifier() {
  if (fd_ >= 0) ::close(fd_);
}

bool Notifier::send(const char* message, std::size_t length) noexcept {
  if (fd_ < 0) return false;
  const ssize_t n = ::sendto(fd_, message, length, MSG_NOSIGNAL | MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&address_), address_length_);
  return n == static_cast<ssize_t>(length);
}

bool Notifier::ready() noexcept {
  static constexpr char kMessage[] = "READY=1";
  return send(kMessage, sizeof kMessage - 1);
}

bool Notifier::watchdog() noexcept {
  static constexpr char kMessage[] = "WATCHDOG=1";
  return send(kMessage, sizeof kMessage - 1);
}

bool Notifier::stopping() noexcept {
  static constexpr char kMessage[] = "STOPPING=1";
  return send(kMessage, sizeof kMessage - 1);
}

bool Notifier::status(std::string_view text) noexcept {
  static constexpr char kKey[] = "STATUS=";
  char message[sizeof kKey - 1 + kMaxStatus];
  const std::size_t n = text.size() < kMaxStatus ? text.size() : kMaxStatus;
  std::memcpy(message, kKey, sizeof kKey - 1);
  std::memcpy(message + sizeof kKey - 1, text.data(), n);
  // One message is one line of assignments: a newline in the text would start a new assignment.
  for (std::size_t i = sizeof kKey - 1; i < sizeof kKey - 1 + n; ++i) {
    if (message[i] == '\n') message[i] = ' ';
  }
  return send(message, sizeof kKey - 1 + n);
}

std::chrono::microseconds watchdog_interval_from_environment() {
  const char* usec = std::getenv("WATCHDOG_USEC");
  if (usec == nullptr || *usec == '\0') return std::chrono::microseconds(0);
  if (const char* pid = std::getenv("WATCHDOG_PID"); pid != nullptr && *pid != '\0') {
    char* end = nullptr;
    const long long p = std::strtoll(pid, &end, 10);
    if (*end != '\0' || p != static_cast<long long>(::getpid())) return std::chrono::microseconds(0);
  }
  char* end = nullptr;
  const unsigned long long v = std::strtoull(usec, &end, 10);
  if (*end != '\0' || v == 0) return std::chrono::microseconds(0);
  return std::chrono::microseconds(static_cast<long long>(v));
}

}  // namespace tt::service
