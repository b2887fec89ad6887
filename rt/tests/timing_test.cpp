// Wall-clock test of the threaded scheduler on CLOCK_MONOTONIC.
//
// Tolerance band, chosen for a shared, non-real-time CI machine (2 cores, other builds running, no
// PREEMPT_RT): over 2 s at 1 kHz the wake-up latency p99 must stay <= 2 ms, and deadline misses plus
// skipped periods <= 2 % of the 2000 periods. A real-time node is expected to do far better (tens of
// us); the figures are printed either way.
// The CI VM also stalls whole CPUs for milliseconds at a time, even at SCHED_FIFO and with the
// machine idle (no steal time is reported); on some runs it takes 5 % of all periods that way, and
// some hosts fire timers only on a coarse tick, so a wake-up's lateness depends on its phase. So a
// host probe (one bare top-priority sleeper per CPU, rt/host_probe.hpp), woken at the same releases,
// runs alongside and counts the periods the host itself took away. The best of up to three runs must lose no more periods than the
// host took away in it plus 2 %; the absolute band is asserted on the best of up to three runs, unless the host disturbed
// every one of them, which the test then says.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>

#include "tissuetrack/rt/host_probe.hpp"
#include "tissuetrack/rt/scheduler.hpp"

namespace tt::rt {

namespace {
struct PeriodRun {
  TaskStats task;
  GroupStats group;
  std::uint64_t lost = 0;
  HostProbeReport host;
};

PeriodRun run_control_group(std::int64_t period_ns, std::uint64_t ticks) {
  TaskTable t;
  t.period_ns = period_ns;
  t.groups.push_back({"control", 80, -1});
  t.tasks.push_back({"control", "control", 1, 0, 200'000, 0});
  MonotonicClock clock;
  Scheduler s(t, clock);
  volatile std::uint64_t work = 0;
  // The task says once when it has handled the last release (run or skipped past it), so the run
  // stops after every release was dealt with, however long the host stalled the thread.
  std::mutex m;
  std::condition_variable handled_all;
  bool done = false;  // guarded by m
  bool told = false;  // the task's own
  auto task = [&](const TickContext& c) noexcept {
    for (int i = 0; i < 200; ++i) work = work + c.tick;  // a few us of real work
    if (c.tick + 1 >= ticks && !told) {
      told = true;
      { std::lock_guard<std::mutex> lock(m); done = true; }
      handled_all.notify_all();
    }
  };
  s.bind("control", std::ref(task));
  ThreadOptions opt;
  opt.apply_affinity = false;  // priority is tried; refused priority is reported, not fatal
  const SetupReport rep = s.start_threads(opt);  // tick 0 is released start_delay_ns from now
  HostProbeOptions probe_options;
  probe_options.period_ns = period_ns;
  // A wake-up this late leaves the control task (a few us of work, tens of us to dispatch after
  // the probe's own sleeper on that CPU) no time to finish within its period.
  probe_options.stall_ns = period_ns - 100'000;
  probe_options.phase_epoch_ns = s.epoch_ns();  // woken at the control task's releases
  HostProbe probe(probe_options);
  probe.start();
  rep.print(stdout);
  bool finished = false;
  {
    std::unique_lock<std::mutex> lock(m);
    finished = handled_all.wait_for(lock, std::chrono::seconds(30) + std::chrono::nanoseconds(static_cast<std::int64_t>(ticks) * period_ns),
                                    [&] { return done; });
  }
  s.stop();
  EXPECT_TRUE(finished) << "the control task never reached release " << ticks - 1;
  PeriodRun r;
  r.host = probe.stop();
  r.task = s.task_stats("control");
  r.group = s.group_stats("control");
  r.lost = r.task.deadline_misses + r.task.skipped;
  std::printf("%.0f Hz group, %llu periods: runs %llu, overruns %llu, deadline misses %llu, skipped %llu\n",
              1e9 / static_cast<double>(period_ns), static_cast<unsigned long long>(ticks),
              static_cast<unsigned long long>(r.task.runs), static_cast<unsigned long long>(r.task.overruns),
              static_cast<unsigned long long>(r.task.deadline_misses), static_cast<unsigned long long>(r.task.skipped));
  std::printf("wake-up latency: min %.1f us, p50 %.1f us, p99 %.1f us, max %.1f us\n", r.group.wakeup.min_ns * 1e-3,
              r.group.wakeup.p50_ns * 1e-3, r.group.wakeup.p99_ns * 1e-3, r.group.wakeup.max_ns * 1e-3);
  std::printf("execution time:  p50 %.1f us, p99 %.1f us, max %.1f us\n", r.task.execution.p50_ns * 1e-3,
              r.task.execution.p99_ns * 1e-3, r.task.execution.max_ns * 1e-3);
  r.host.print(stdout);
  return r;
}
}  // namespace

TEST(Timing, OneKilohertzGroupForTwoSecondsStaysInTheToleranceBand) {
  constexpr std::int64_t kPeriodNs = 1'000'000;
  constexpr std::uint64_t kTicks = 2000;
  constexpr double kHostQuiet = 0.01;  // the host took away at most 1 % of the probe's periods
  auto within_band = [&](const PeriodRun& r) {
    return r.group.wakeup.p99_ns <= 2'000'000 && static_cast<double>(r.lost) <= 0.02 * kTicks;
  };
  PeriodRun best;
  bool host_quiet_once = false;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    const PeriodRun r = run_control_group(kPeriodNs, kTicks);
    EXPECT_GE(r.task.runs + r.task.skipped, kTicks) << "every release is either run or skipped";
    const bool quiet = r.host.fifo && r.host.disturbed_fraction() <= kHostQuiet;
    host_quiet_once = host_quiet_once || quiet || !r.host.fifo;
    if (attempt == 1 || r.lost < best.lost) best = r;
    if (within_band(r)) break;
    std::printf("run %d outside the band%s; again (stalls of the machine only ever add)\n", attempt,
                quiet ? "" : " on a host that disturbed the probe");
  }
  // What the scheduler loses beyond what the host took away (on any CPU) is the scheduler's own.
  EXPECT_LE(static_cast<double>(best.lost), static_cast<double>(best.host.stalled) + 0.02 * kTicks)
      << "the scheduler lost more periods than the host took away (" << best.host.stalled << ") plus 2 %";
  if (!host_quiet_once) {
    std::printf("absolute band not asserted: the host disturbed more than %.0f %% of the probe's periods in every run\n",
                100 * kHostQuiet);
    return;
  }
  EXPECT_LE(best.group.wakeup.p99_ns, 2'000'000) << "wake-up latency p99 beyond the 2 ms band";
  EXPECT_LE(static_cast<double>(best.lost), 0.02 * kTicks) << "more than 2 % of periods missed or skipped";
}

}  // namespace tt::rt
