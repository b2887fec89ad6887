#pragma once
// Real-time process set-up: lock memory, prefault the heap, and give each rate-group thread its
// SCHED_FIFO priority and CPU. Every step the OS refuses is reported once (the caller prints the
// report) and the node keeps running without that guarantee. Start-up only; not real-time safe.
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

namespace tt::rt {

struct SetupStep {
  std::string what;    // e.g. "mlockall(MCL_CURRENT|MCL_FUTURE)", "group 'fem': SCHED_FIFO 90"
  bool ok = false;
  std::string detail;  // why it failed (errno text and a hint) or what was done
};

struct SetupReport {
  std::vector<SetupStep> steps;
  // True when every step succeeded, i.e. the node runs with real-time guarantees.
  [[nodiscard]] bool all_ok() const;
  void add(std::string what, bool ok, std::string detail);
  void append(const SetupReport& other);
  // One line per step: "rt: ok   ..." or "rt: WARNING ...", plus a summary line.
  void print(std::FILE* out) const;
};

struct ProcessSetupOptions {
  bool lock_memory = true;                       // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_heap_bytes = 64u << 20;   // touched once and kept by the allocator
  std::size_t prefault_stack_bytes = 512u << 10;  // of the calling thread
};

// Process-wide steps; call once at start, before the rate-group threads start.
SetupReport setup_process(const ProcessSetupOptions& options);

// Applies SCHED_FIFO `priority` (1..99, 0 = leave the policy alone) and CPU affinity (`cpu` >= 0,
// -1 = leave alone) to the calling thread. `who` names the thread in the report.
SetupReport setup_current_thread(const std::string& who, int priority, int cpu);

// Touches `bytes` of stack so the pages exist before the thread goes real-time.
void prefault_stack(std::size_t bytes) noexcept;

}  // namespace tt::rt
