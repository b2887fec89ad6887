#include "tissuetrack/rt/process_setup.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace tt::rt {

bool SetupReport::all_ok() const {
  for (const auto& s : steps) {
    if (!s.ok) return false;
  }
  return true;
}

void SetupReport::add(std::string what, bool ok, std::string detail) {
  steps.push_back({std::move(what), ok, std::move(detail)});
}

void SetupReport::append(const SetupReport& other) {
  steps.insert(steps.end(), other.steps.begin(), other.steps.end());
}

void SetupReport::print(std::FILE* out) const {
  for (const auto& s : steps) {
    std::fprintf(out, "rt: %-8s %s%s%s\n", s.ok ? "ok" : "WARNING", s.what.c_str(), s.detail.empty() ? "" : ": ",
                 s.detail.c_str());
  }
  if (!all_ok()) {
    std::fprintf(out, "rt: WARNING  running WITHOUT full real-time guarantees (see the steps above; "
                      "`tissuetrack check-system` shows what this machine allows)\n");
  }
}

namespace {

std::string errno_text(int err) { return std::string(std::strerror(err)); }

std::string hint_for(int err, const char* what) {
  if (err == EPERM || err == ENOMEM) {
    return std::string(" (needs CAP_SYS_NICE/CAP_IPC_LOCK or a ") + what +
           " limit in /etc/security/limits.conf; see `tissuetrack check-system`)";
  }
  return "";
}

}  // namespace

void prefault_stack(std::size_t bytes) noexcept {
  // One alloca'd block below the current frame, touched page by page (volatile: the writes must
  // stay), so later stack growth down to that depth does not fault.
  auto* p = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  for (std::size_t i = 0; i < bytes; i += page) p[i] = 0;
}

SetupReport setup_process(const ProcessSetupOptions& options) {
  SetupReport r;
  if (options.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.add("mlockall(MCL_CURRENT|MCL_FUTURE)", true, "");
    } else {
      const int err = errno;
      r.add("mlockall(MCL_CURRENT|MCL_FUTURE)", false, errno_text(err) + hint_for(err, "memlock"));
    }
  }
  if (options.prefault_heap_bytes > 0) {
    // Keep freed memory in the heap (no trimming, no mmap for big blocks) so the prefaulted pages
    // serve later allocations without page faults.
    const bool trim = mallopt(M_TRIM_THRESHOLD, -1) == 1;
    const bool mmap = mallopt(M_MMAP_MAX, 0) == 1;
    auto* p = static_cast<volatile unsigned char*>(std::malloc(options.prefault_heap_bytes));
    if (p != nullptr && trim && mmap) {
      const long page = sysconf(_SC_PAGESIZE);
      for (std::size_t i = 0; i < options.prefault_heap_bytes; i += static_cast<std::size_t>(page)) p[i] = 1;
      std::free(const_cast<unsigned char*>(p));
      r.add("heap prefault", true, std::to_string(options.prefault_heap_bytes >> 20) + " MiB touched and kept");
    } else {
      std::free(const_cast<unsigned char*>(p));
      r.add("heap prefault", false, p == nullptr ? "malloc refused the prefault block" : "mallopt refused");
    }
  }
  if (options.prefault_stack_bytes > 0) prefault_stack(options.prefault_stack_bytes);
  return r;
}

SetupReport setup_current_thread(const std::string& who, int priority, int cpu) {
  SetupReport r;
  if (priority > 0) {
    sched_param sp{};
    sp.sched_priority = priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    const std::string what = who + ": SCHED_FIFO priority " + std::to_string(priority);
    if (err == 0) {
      r.add(what, true, "");
    } else {
      r.add(what, false, errno_text(err) + hint_for(err, "rtprio") + "; runs SCHED_OTHER");
    }
  }
  if (cpu >= 0) {
    const std::string what = who + ": CPU " + std::to_string(cpu);
    if (cpu >= CPU_SETSIZE) {
      r.add(what, false, "CPU number out of range; runs on any CPU");
    } else {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      const int err = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      if (err == 0) {
        r.add(what, true, "");
      } else {
        r.add(what, false, errno_text(err) + " (CPU absent or not allowed); runs on any CPU");
      }
    }
  }
  return r;
}

}  // namespace tt::rt
