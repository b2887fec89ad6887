// `tissuetrack check-system`: what this machine allows for real-time work. Always exits 0; it only
// reports (the node itself runs either way, with warnings when guarantees are missing).
#include <cstdio>

#include "command.hpp"
#include "tissuetrack/rt/system_info.hpp"

namespace tt::app {

void register_check_system(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand(
      "check-system",
      "print what this machine allows for real-time work: RT priority and memlock limits, isolated "
      "CPUs, clock source, kernel preemption model, and whether mlockall/SCHED_FIFO would succeed");
  cmd->callback([&action] {
    action = [] {
      const tt::rt::SystemInfo info = tt::rt::probe_system();
      info.print(stdout);
      return kExitOk;
    };
  });
}

}  // namespace tt::app
