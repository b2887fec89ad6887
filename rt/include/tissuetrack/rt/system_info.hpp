#pragma once
// What this machine allows for real-time work (for `tissuetrack check-system` and start-up logs).
// Not real-time safe.
#include <cstdio>
#include <string>

namespace tt::rt {

struct SystemInfo {
  std::string rtprio_limit;       // RLIMIT_RTPRIO soft/hard
  std::string memlock_limit;      // RLIMIT_MEMLOCK soft/hard
  std::string isolated_cpus;      // /sys/devices/system/cpu/isolated ("none" if empty)
  std::string clock_source;       // current clocksource
  std::string kernel;             // uname -r and -v
  std::string preemption;         // PREEMPT_RT / PREEMPT / PREEMPT_DYNAMIC / none, and how it was found
  int cpus_online = 0;
  std::string cpus_allowed;       // CPUs this process may run on
  bool mlockall_ok = false;       // tried and undone
  std::string mlockall_detail;
  bool sched_fifo_ok = false;     // SCHED_FIFO priority 1 tried on this thread and undone
  std::string sched_fifo_detail;

  // Prints one "name: value" line per item.
  void print(std::FILE* out) const;
};

SystemInfo probe_system();

}  // namespace tt::rt
