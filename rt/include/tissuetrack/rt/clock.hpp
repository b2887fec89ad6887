#pragma once
// Clocks are injected into everything that needs time: live runs use CLOCK_MONOTONIC with absolute
// sleeps, tests and fast replay use a ManualClock so the same input gives the same trace.
#include <atomic>
#include <cstdint>

namespace tt::rt {

class Clock {
 public:
  virtual ~Clock() = default;
  // Current time in ns on this clock's time line. Real-time safe.
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
  // Returns once now_ns() >= t_ns (immediately if already past). Real-time safe.
  virtual void sleep_until_ns(std::int64_t t_ns) noexcept = 0;
};

// CLOCK_MONOTONIC; sleeps with absolute clock_nanosleep (TIMER_ABSTIME), so wake-ups do not drift
// and an interrupting signal (EINTR) just resumes the same absolute sleep.
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override;
  void sleep_until_ns(std::int64_t t_ns) noexcept override;
};

// Time moves only when told: sleep_until_ns() jumps forward to the requested time, advance_ns()
// and set_ns() move it from a test. Never goes backwards. Thread-safe (atomic), deterministic.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) noexcept : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_.load(std::memory_order_acquire); }
  void sleep_until_ns(std::int64_t t_ns) noexcept override { set_ns(t_ns); }
  // Moves time forward by d_ns (negative values are ignored).
  void advance_ns(std::int64_t d_ns) noexcept {
    if (d_ns > 0) now_.fetch_add(d_ns, std::memory_order_acq_rel);
  }
  // Moves time forward to t_ns; a t_ns in the past is ignored.
  void set_ns(std::int64_t t_ns) noexcept {
    std::int64_t cur = now_.load(std::memory_order_acquire);
    while (t_ns > cur && !now_.compare_exchange_weak(cur, t_ns, std::memory_order_acq_rel)) {
    }
  }

 private:
  std::atomic<std::int64_t> now_;
};

// CPU time the calling thread has used (CLOCK_THREAD_CPUTIME_ID), ns: what a measurement on a
// loaded or shared machine should compare, since wall time also counts other processes and the
// hypervisor's stalls. Real-time safe.
[[nodiscard]] std::int64_t thread_cpu_ns() noexcept;

}  // namespace tt::rt
