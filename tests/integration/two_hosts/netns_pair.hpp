#pragma once
// Two "hosts" on one machine: two network namespaces joined by a veth pair, like the node and the
// console on the OR network. Names carry the test process's pid, so parallel runs do not collide;
// the destructor removes both namespaces (and with them the veth pair), also after a failed
// assertion, and a new pair first removes the pairs of test processes that no longer exist.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "two_process.hpp"

namespace tt::two_hosts {

namespace fs = std::filesystem;

// One end of the link: a namespace, its veth device and its address.
struct Host {
  std::string netns, device, address;
};

// Runs `args` to completion; its output is returned in `output`. The exit status (127: not run).
inline int run_command(const std::vector<std::string>& args, const fs::path& log, std::string& output,
                       double timeout_s = 15.0) {
  dds_test::Process p(args, log);
  const int rc = p.wait_exit(timeout_s);
  output = dds_test::slurp(log);
  return rc;
}

// Why network namespaces cannot be made here ("" when they can): `ip netns add` needs
// CAP_SYS_ADMIN (root, or a privileged container).
inline std::string netns_unavailable_reason() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("CapEff:", 0) != 0) continue;
    const std::uint64_t eff = std::stoull(line.substr(7), nullptr, 16);
    constexpr int kCapSysAdmin = 21;  // linux/capability.h
    if (((eff >> kCapSysAdmin) & 1U) == 0) {
      return "no CAP_SYS_ADMIN (not root?): network namespaces cannot be created";
    }
    return "";
  }
  return "cannot read the capabilities in /proc/self/status";
}

class NetnsPair {
 public:
  // `ip`: path of iproute2's ip; `dir`: where the commands' logs go.
  NetnsPair(std::string ip, fs::path dir) : ip_(std::move(ip)), dir_(std::move(dir)) {
    const std::string id = std::to_string(getpid());
    node_ = {"tt-node-" + id, "ttn" + id, "10.77.0.1"};
    console_ = {"tt-console-" + id, "ttc" + id, "10.77.0.2"};
  }
  NetnsPair(const NetnsPair&) = delete;
  NetnsPair& operator=(const NetnsPair&) = delete;
  ~NetnsPair() { remove(); }

  // Creates both namespaces and the link, up. Returns "" or what failed, with ip's words.
  std::string create() {
    remove_left_over();
    created_ = true;
    for (const Host* h : {&node_, &console_}) {
      if (const auto e = ip({"netns", "add", h->netns}); !e.empty()) return e;
    }
    if (const auto e = ip({"link", "add", node_.device, "netns", node_.netns, "type", "veth", "peer", "name",
                           console_.device, "netns", console_.netns});
        !e.empty()) {
      return e;
    }
    for (const Host* h : {&node_, &console_}) {
      const std::vector<std::vector<std::string>> steps = {
          {"-n", h->netns, "addr", "add", h->address + "/24", "dev", h->device},
          {"-n", h->netns, "link", "set", "lo", "up"},
          {"-n", h->netns, "link", "set", h->device, "up"}};
      for (const auto& a : steps) {
        if (const auto e = ip(a); !e.empty()) return e;
      }
    }
    return "";
  }

  const Host& node() const { return node_; }
  const Host& console() const { return console_; }

  // Pulls (false) or plugs (true) the node's end of the link; "" or what failed.
  std::string set_node_link(bool up) {
    return ip({"-n", node_.netns, "link", "set", node_.device, up ? "up" : "down"});
  }

  // True when both ends report carrier (LOWER_UP): the link carries packets.
  bool link_up() {
    for (const Host* h : {&node_, &console_}) {
      std::string out;
      const int rc =
          run_command({ip_, "-n", h->netns, "-o", "link", "show", "dev", h->device}, dir_ / "ip_show.log", out);
      if (rc != 0 || out.find("LOWER_UP") == std::string::npos) {
        return false;
      }
    }
    return true;
  }

  // `args` run in `host`'s namespace with the environment `env` ("NAME=value" each).
  std::vector<std::string> in(const Host& host, const std::vector<std::string>& env,
                              const std::vector<std::string>& args) const {
    std::vector<std::string> out = {ip_, "netns", "exec", host.netns, "/usr/bin/env"};
    out.insert(out.end(), env.begin(), env.end());
    out.insert(out.end(), args.begin(), args.end());
    return out;
  }

 private:
  std::string ip(const std::vector<std::string>& args) {
    std::vector<std::string> cmd = {ip_};
    cmd.insert(cmd.end(), args.begin(), args.end());
    std::string out;
    const int rc = run_command(cmd, dir_ / "ip.log", out);
    if (rc == 0) return "";
    std::string text = "ip";
    for (const auto& a : args) text += " " + a;
    return text + ": exit " + std::to_string(rc) + ": " + out;
  }

  void remove() {
    if (!created_) return;
    std::string out;
    for (const Host* h : {&node_, &console_}) {
      (void)run_command({ip_, "netns", "del", h->netns}, dir_ / "ip_del.log", out);
    }
    created_ = false;
  }

  // Pairs of test processes killed before their destructor ran (e.g. by a ctest timeout).
  void remove_left_over() {
    std::string out;
    if (run_command({ip_, "netns", "list"}, dir_ / "ip_list.log", out) != 0) return;
    const std::regex re(R"(^(tt-(?:node|console)-([0-9]+))\b)");
    std::istringstream lines(out);
    std::string line;
    while (std::getline(lines, line)) {
      std::smatch m;
      if (!std::regex_search(line, m, re)) continue;
      const pid_t owner = static_cast<pid_t>(std::stol(m[2]));
      if (::kill(owner, 0) != 0 && errno == ESRCH) {
        (void)run_command({ip_, "netns", "del", m[1].str()}, dir_ / "ip_del.log", out);
      }
    }
  }

  std::string ip_;
  fs::path dir_;
  Host node_, console_;
  bool created_ = false;
};

}  // namespace tt::two_hosts
