#pragma once
// What the machine itself takes away from a run, measured alongside it.
//
// One sleeper per online CPU, pinned there at the top SCHED_FIFO priority, wakes every period and
// runs a fixed, register-only piece of work. Nothing in the process can delay it, so a late wake-up
// is the kernel or the hypervisor stalling that CPU, and work that takes longer than its fastest
// runs is the CPU itself running slower (a busy neighbour of a virtual machine, frequency). Timing
// tests judge their deadline band only on runs the host left alone, and say so when it did not.
// Without SCHED_FIFO the sleepers compete with the process under test, so the report says the
// probe is not meaningful (`fifo == false`) instead of blaming the host.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

namespace tt::rt {

struct HostProbeOptions {
  std::int64_t period_ns = 1'000'000;
  std::int64_t stall_ns = 2'000'000;   // a wake-up later than this is a stall of the CPU
  double slow_factor = 1.8;            // work slower than this times its 5th percentile is a slow period
  std::int64_t max_duration_ns = 120'000'000'000;  // storage is reserved for this long at start()
  // The sleepers wake at phase_epoch_ns + k * period_ns (CLOCK_MONOTONIC) when this is non-zero, so
  // they share the releases of the run under test: on a host whose timers fire on a coarse tick,
  // how late a wake-up is depends on its phase against that tick. 0: an arbitrary phase.
  std::int64_t phase_epoch_ns = 0;
};

// One stall: a sleeper due at from_ns (CLOCK_MONOTONIC, as rt::MonotonicClock) woke at to_ns.
struct HostStall {
  int cpu = 0;
  std::int64_t from_ns = 0, to_ns = 0;
};

struct HostProbeReport {
  bool fifo = false;                   // every sleeper got SCHED_FIFO (else the figures are not the host's alone)
  int cpus = 0;
  std::uint64_t periods = 0;           // periods due, over all CPUs
  std::uint64_t stalled = 0;           // woke later than stall_ns, or never woke for the period
  std::uint64_t slow = 0;              // the fixed work ran slower than slow_factor x its 5th percentile
  std::int64_t lateness_p50_ns = 0;
  std::int64_t lateness_p99_ns = 0;
  std::int64_t lateness_max_ns = 0;
  std::int64_t work_p05_ns = 0;
  std::int64_t work_p50_ns = 0;
  std::vector<HostStall> stalls;       // every stalled period, in time order per CPU
  // Whether a stall on any CPU overlaps [from_ns, to_ns]: work that ran then may have lost that time.
  [[nodiscard]] bool stalled_within(std::int64_t from_ns, std::int64_t to_ns) const noexcept {
    for (const auto& s : stalls) {
      if (s.from_ns <= to_ns && s.to_ns >= from_ns) return true;
    }
    return false;
  }
  [[nodiscard]] double disturbed_fraction() const noexcept {
    return periods ? static_cast<double>(stalled + slow) / static_cast<double>(periods) : 0.0;
  }
  void print(std::FILE* out) const;
};

class HostProbe {
 public:
  explicit HostProbe(HostProbeOptions options = {});
  ~HostProbe();
  HostProbe(const HostProbe&) = delete;
  HostProbe& operator=(const HostProbe&) = delete;

  void start();                        // allocates; then the sleepers run until stop() (a running probe is stopped first)
  HostProbeReport stop();              // joins the sleepers and summarises

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tt::rt
