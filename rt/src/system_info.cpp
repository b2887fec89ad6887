#include "tissuetrack/rt/system_info.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace tt::rt {

namespace {

std::string read_first_line(const char* path, bool* found = nullptr) {
  std::ifstream in(path);
  std::string line;
  if (found != nullptr) *found = static_cast<bool>(in);
  if (in) std::getline(in, line);
  return line;
}

std::string limit_text(rlim_t v) { return v == RLIM_INFINITY ? "unlimited" : std::to_string(static_cast<unsigned long long>(v)); }

std::string rlimit_text(int resource, const char* unit) {
  rlimit rl{};
  if (getrlimit(resource, &rl) != 0) return std::string("unknown (") + std::strerror(errno) + ")";
  return "soft " + limit_text(rl.rlim_cur) + ", hard " + limit_text(rl.rlim_max) + (unit[0] ? std::string(" ") + unit : "");
}

std::string cpu_list(const cpu_set_t& set) {
  std::string out;
  for (int i = 0; i < CPU_SETSIZE; ++i) {
    if (!CPU_ISSET(i, &set)) continue;
    int j = i;
    while (j + 1 < CPU_SETSIZE && CPU_ISSET(j + 1, &set)) ++j;
    out += (out.empty() ? "" : ",") + std::to_string(i) + (j > i ? "-" + std::to_string(j) : "");
    i = j;
  }
  return out.empty() ? "none" : out;
}

}  // namespace

SystemInfo probe_system() {
  SystemInfo s;
  s.rtprio_limit = rlimit_text(RLIMIT_RTPRIO, "");
  s.memlock_limit = rlimit_text(RLIMIT_MEMLOCK, "bytes");
  bool found = false;
  s.isolated_cpus = read_first_line("/sys/devices/system/cpu/isolated", &found);
  if (!found) s.isolated_cpus = "unknown (/sys/devices/system/cpu/isolated not readable)";
  else if (s.isolated_cpus.empty()) s.isolated_cpus = "none";
  s.clock_source = read_first_line("/sys/devices/system/clocksource/clocksource0/current_clocksource", &found);
  if (!found || s.clock_source.empty()) s.clock_source = "unknown";

  utsname u{};
  std::string version;
  if (uname(&u) == 0) {
    version = u.version;
    s.kernel = std::string(u.release) + " " + u.version;
  }
  const std::string realtime = read_first_line("/sys/kernel/realtime", &found);
  if (found && realtime == "1") {
    s.preemption = "PREEMPT_RT (/sys/kernel/realtime = 1)";
  } else if (version.find("PREEMPT_RT") != std::string::npos) {
    s.preemption = "PREEMPT_RT (uname -v)";
  } else if (version.find("PREEMPT_DYNAMIC") != std::string::npos) {
    s.preemption = "PREEMPT_DYNAMIC, not PREEMPT_RT (uname -v; mode in /sys/kernel/debug/sched/preempt)";
  } else if (version.find("PREEMPT") != std::string::npos) {
    s.preemption = "PREEMPT (low-latency desktop), not PREEMPT_RT (uname -v)";
  } else {
    s.preemption = "none/voluntary, not PREEMPT_RT (uname -v)";
  }
  s.cpus_online = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  cpu_set_t set;
  CPU_ZERO(&set);
  s.cpus_allowed = sched_getaffinity(0, sizeof set, &set) == 0 ? cpu_list(set) : "unknown";

  // Try, then undo: the probe must leave the process as it found it.
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    s.mlockall_ok = true;
    s.mlockall_detail = "would succeed (tried and undone)";
    munlockall();
  } else {
    s.mlockall_detail = std::string("refused: ") + std::strerror(errno);
  }
  int old_policy = 0;
  sched_param old_param{};
  pthread_getschedparam(pthread_self(), &old_policy, &old_param);
  sched_param fifo{};
  fifo.sched_priority = 1;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &fifo);
  if (err == 0) {
    s.sched_fifo_ok = true;
    s.sched_fifo_detail = "would succeed (priority 1 tried and undone)";
    pthread_setschedparam(pthread_self(), old_policy, &old_param);
  } else {
    s.sched_fifo_detail = std::string("refused: ") + std::strerror(err);
  }
  return s;
}

void SystemInfo::print(std::FILE* out) const {
  std::fprintf(out, "RT priority limit (RLIMIT_RTPRIO): %s\n", rtprio_limit.c_str());
  std::fprintf(out, "memlock limit (RLIMIT_MEMLOCK):    %s\n", memlock_limit.c_str());
  std::fprintf(out, "isolated CPUs:                     %s\n", isolated_cpus.c_str());
  std::fprintf(out, "CPUs online / allowed:             %d / %s\n", cpus_online, cpus_allowed.c_str());
  std::fprintf(out, "clock source:                      %s\n", clock_source.c_str());
  std::fprintf(out, "kernel:                            %s\n", kernel.c_str());
  std::fprintf(out, "preemption model:                  %s\n", preemption.c_str());
  std::fprintf(out, "mlockall(MCL_CURRENT|MCL_FUTURE):  %s\n", mlockall_detail.c_str());
  std::fprintf(out, "SCHED_FIFO:                        %s\n", sched_fifo_detail.c_str());
  const bool rt = mlockall_ok && sched_fifo_ok && preemption.rfind("PREEMPT_RT", 0) == 0;
  std::fprintf(out, "verdict:                           %s\n",
               rt ? "real-time capable"
                  : (mlockall_ok && sched_fifo_ok ? "real-time scheduling allowed, but no PREEMPT_RT kernel (soft real-time)"
                                                  : "NOT real-time: the node runs, with warnings, without these guarantees"));
}

}  // namespace tt::rt
