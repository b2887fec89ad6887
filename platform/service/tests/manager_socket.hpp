// A stand-in for the service manager: a bound unix datagram socket (a file under the test's
// temporary directory, or an abstract name) that the tests read the notifications from.
#pragma once

#include <optional>
#include <string>

namespace tt::service::testing {

class ManagerSocket {
 public:
  explicit ManagerSocket(bool abstract = false);
  ~ManagerSocket();
  ManagerSocket(const ManagerSocket&) = delete;
  ManagerSocket& operator=(const ManagerSocket&) = delete;

  // What NOTIFY_SOCKET would hold: the path, or "@name".
  const std::string& address() const { return address_; }
  // The next datagram, or nothing within `timeout_ms`.
  std::optional<std::string> receive(int timeout_ms = 1000);

 private:
  int fd_ = -1;
  std::string address_;
  std::string path_;  // empty for an abstract socket
};

}  // namespace tt::service::testing
