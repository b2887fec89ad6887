// Notifications to the service manager (systemd's sd_notify datagram protocol) without libsystemd:
// READY=1 once the node publishes, WATCHDOG=1 while the pipeline is alive, STOPPING=1 on the way out.
//
// Contract:
// - from_environment() and the constructor may allocate and are not real-time safe. They read
//   $NOTIFY_SOCKET (an absolute path, or "@name" for the abstract namespace) and open one
//   non-blocking datagram socket. Without a socket (not started by systemd) the notifier is
//   disabled and every notification returns false at no cost.
// - ready(), watchdog(), stopping() and status() are real-time safe: noexcept, no allocation, one
//   non-blocking sendto() of a preformatted message. A full or vanished socket is not waited for:
//   the call returns false and the next one tries again.
// - One notifier may be shared by threads: sendto() on a datagram socket is atomic per message.
#pragma once

#include <chrono>
#include <cstddef>
#include <string_view>
#include <sys/socket.h>
#include <sys/un.h>

namespace tt::service {

class Notifier {
 public:
  // Disabled: sends nothing.
  Notifier() noexcept = default;
  // Sends to `socket_address` ("/run/systemd/notify" or "@abstract"); empty: disabled. Throws
  // std::runtime_error naming the address if it is too long or no socket can be opened.
  explicit Notifier(std::string_view socket_address);
  // $NOTIFY_SOCKET, as systemd sets it for Type=notify services.
  static Notifier from_environment();

  Notifier(Notifier&& other) noexcept;
  Notifier& operator=(Notifier&& other) noexcept;
  Notifier(const Notifier&) = delete;
  Notifier& operator=(const Notifier&) = delete;
  ~Notifier();

  bool enabled() const noexcept { return fd_ >= 0; }

  // Real-time safe. True when the manager's socket took the message.
  bool ready() noexcept;     // "READY=1": start-up is complete (the first frame was published)
  bool watchdog() noexcept;  // "WATCHDOG=1": the pipeline is alive; sent at half the interval below
  bool stopping() noexcept;  // "STOPPING=1": a clean stop has begun
  // "STATUS=<text>", shown by `systemctl status`; text longer than kMaxStatus bytes is cut.
  bool status(std::string_view text) noexcept;

  static constexpr std::size_t kMaxStatus = 200;

 private:
  bool send(const char* message, std::size_t length) noexcept;

  int fd_ = -1;
  sockaddr_un address_{};
  socklen_t address_length_ = 0;
};

// The watchdog interval the manager expects ($WATCHDOG_USEC, for this process only when
// $WATCHDOG_PID is set: it names the process the interval is meant for). Zero: no watchdog.
// Feed it at half this interval, as sd_watchdog_enabled(3) advises.
std::chrono::microseconds watchdog_interval_from_environment();

}  // namespace tt::service
