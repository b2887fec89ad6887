#include <gtest/gtest.h>

#include "tissuetrack/rt/clock.hpp"
#include "tissuetrack/rt/host_probe.hpp"

namespace tt::rt {
namespace {

std::int64_t monotonic_ns() { return MonotonicClock{}.now_ns(); }

// A 1 kHz probe whose every period counts as a stall (each wake-up is a little late), so its
// report holds the time each period was due.
HostProbeOptions every_period_a_stall() {
  HostProbeOptions o;
  o.period_ns = 1'000'000;
  o.stall_ns = 0;
  o.max_duration_ns = 2'000'000'000;
  return o;
}

// Starts a probe, lets it run for `for_ns` of CLOCK_MONOTONIC and stops it.
HostProbeReport run_probe(const HostProbeOptions& o, std::int64_t for_ns) {
  HostProbe probe(o);
  probe.start();
  MonotonicClock{}.sleep_until_ns(monotonic_ns() + for_ns);
  return probe.stop();
}

TEST(HostProbe, AccountsForEveryPeriodOnEveryCpu) {
  HostProbeOptions o;
  o.period_ns = 1'000'000;
  o.max_duration_ns = 5'000'000'000;
  HostProbe probe(o);
  const std::int64_t t_before = monotonic_ns();
  probe.start();
  const std::int64_t t_started = monotonic_ns();
  MonotonicClock clock;
  clock.sleep_until_ns(t_started + 300'000'000);
  const std::int64_t t_stop = monotonic_ns();
  const HostProbeReport r = probe.stop();
  const std::int64_t t_after = monotonic_ns();
  r.print(stdout);
  ASSERT_GE(r.cpus, 1);
  // A period either woke its sleeper or was counted as stalled: none is lost, none invented.
  const auto per_cpu_max = static_cast<std::uint64_t>((t_after - t_before) / o.period_ns + 1);
  const auto per_cpu_min = static_cast<std::uint64_t>((t_stop - t_started) / o.period_ns - 2);
  EXPECT_LE(r.periods, per_cpu_max * static_cast<std::uint64_t>(r.cpus));
  EXPECT_GE(r.periods, per_cpu_min * static_cast<std::uint64_t>(r.cpus));
  EXPECT_LE(r.stalled + r.slow, r.periods);
  EXPECT_GT(r.work_p05_ns, 0);
  EXPECT_LE(r.work_p05_ns, r.work_p50_ns);
  EXPECT_LE(r.lateness_p99_ns, r.lateness_max_ns);
}

TEST(HostProbe, RecordsWhenEachStallHappened) {
  const std::int64_t t_before = monotonic_ns();
  const HostProbeReport r = run_probe(every_period_a_stall(), 100'000'000);
  const std::int64_t t_after = monotonic_ns();
  ASSERT_GT(r.stalls.size(), 50u * static_cast<std::uint64_t>(r.cpus));
  EXPECT_LE(r.stalls.size(), r.stalled);
  for (const auto& st : r.stalls) {
    EXPECT_GE(st.from_ns, t_before);
    EXPECT_LT(st.from_ns, st.to_ns);
    EXPECT_LE(st.to_ns, t_after);
  }
  EXPECT_TRUE(r.stalled_within(r.stalls.front().from_ns, r.stalls.front().from_ns));
  EXPECT_FALSE(r.stalled_within(t_before - 10'000'000, t_before - 1));  // before the probe ran
  EXPECT_FALSE(r.stalled_within(t_after + 1, t_after + 10'000'000));
}

TEST(HostProbe, WakesOnTheRequestedPhase) {
  HostProbeOptions o = every_period_a_stall();
  o.phase_epoch_ns = monotonic_ns() + 12'345'678;  // in the future, off the millisecond
  const std::int64_t t_before = monotonic_ns();
  const HostProbeReport r = run_probe(o, 50'000'000);
  ASSERT_GT(r.stalls.size(), 20u * static_cast<std::uint64_t>(r.cpus));
  for (const auto& st : r.stalls) {
    const std::int64_t offset = st.from_ns - o.phase_epoch_ns;
    EXPECT_EQ(((offset % o.period_ns) + o.period_ns) % o.period_ns, 0) << "due at " << st.from_ns;
    EXPECT_GT(st.from_ns, t_before);  // the first wake-up is still ahead when the probe starts
  }
}

TEST(HostProbe, StopsWhenItsReservedStorageIsFull) {
  HostProbeOptions o;
  o.period_ns = 1'000'000;
  o.max_duration_ns = 20'000'000;  // 21 periods of storage per CPU
  const HostProbeReport r = run_probe(o, 200'000'000);
  // Recording ends with the storage: periods after that are neither recorded nor blamed on the host.
  EXPECT_LE(r.periods - r.stalled, 21u * static_cast<std::uint64_t>(r.cpus));
}

}  // namespace
}  // namespace tt::rt
