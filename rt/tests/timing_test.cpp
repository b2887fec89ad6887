// Wall-clock test of the threaded scheduler on CLOCK_MONOTONIC.
//
// Tolerance band, chosen for a shared, non-real-time CI machine (2 cores, other builds running, no
// PREEMPT_RT, usually no SCHED_FIFO): over 2 s at 1 kHz the wake-up latency p99 must stay <= 2 ms,
// and deadline misses plus skipped periods <= 2 % of the 2000 periods. A real-time node is expected
// to do far better (tens of us); the figures are printed either way.
#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

#include "tissuetrack/rt/scheduler.hpp"

namespace tt::rt {

TEST(Timing, OneKilohertzGroupForTwoSecondsStaysInTheToleranceBand) {
  constexpr std::int64_t kPeriodNs = 1'000'000;
  constexpr std::uint64_t kTicks = 2000;
  TaskTable t;
  t.period_ns = kPeriodNs;
  t.groups.push_back({"control", 80, -1});
  t.tasks.push_back({"control", "control", 1, 0, 200'000, 0});
  MonotonicClock clock;
  Scheduler s(t, clock);
  volatile std::uint64_t work = 0;
  auto task = [&work](const TickContext& c) noexcept {
    for (int i = 0; i < 200; ++i) work = work + c.tick;  // a few us of real work
  };
  s.bind("control", std::ref(task));
  ThreadOptions opt;
  opt.apply_affinity = false;  // priority is tried; refused priority is reported, not fatal
  const SetupReport rep = s.start_threads(opt);
  rep.print(stdout);
  // Stop once tick kTicks has been released (waiting on the clock, not on a guessed sleep).
  clock.sleep_until_ns(s.epoch_ns() + static_cast<std::int64_t>(kTicks) * kPeriodNs);
  s.stop();

  const TaskStats st = s.task_stats("control");
  const GroupStats g = s.group_stats("control");
  const std::uint64_t lost = st.deadline_misses + st.skipped;
  std::printf("1 kHz group, 2 s: runs %llu, overruns %llu, deadline misses %llu, skipped %llu\n",
              static_cast<unsigned long long>(st.runs), static_cast<unsigned long long>(st.overruns),
              static_cast<unsigned long long>(st.deadline_misses), static_cast<unsigned long long>(st.skipped));
  std::printf("wake-up latency: min %.1f us, p50 %.1f us, p99 %.1f us, max %.1f us\n", g.wakeup.min_ns * 1e-3,
              g.wakeup.p50_ns * 1e-3, g.wakeup.p99_ns * 1e-3, g.wakeup.max_ns * 1e-3);
  std::printf("execution time:  p50 %.1f us, p99 %.1f us, max %.1f us\n", st.execution.p50_ns * 1e-3,
              st.execution.p99_ns * 1e-3, st.execution.max_ns * 1e-3);

  EXPECT_GE(st.runs + st.skipped, kTicks - 2) << "every release is either run or skipped";
  EXPECT_LE(g.wakeup.p99_ns, 2'000'000) << "wake-up latency p99 beyond the 2 ms band";
  EXPECT_LE(static_cast<double>(lost), 0.02 * kTicks) << "more than 2 % of periods missed or skipped";
}

}  // namespace tt::rt
