#include "tissuetrack/rt/stats.hpp"

#include <gtest/gtest.h>

namespace tt::rt {

TEST(LogHistogram, BucketsAreMonotonicAndBoundsContainTheirValues) {
  std::size_t prev = 0;
  for (std::int64_t v : {0LL, 1LL, 15LL, 16LL, 17LL, 100LL, 1000LL, 123456LL, 1'000'000LL, 999'999'999LL,
                         1'099'511'627'775LL}) {
    const std::size_t b = LogHistogram::bucket_of(v);
    EXPECT_GE(b, prev) << v;
    prev = b;
    ASSERT_LT(b, LogHistogram::kBuckets);
    EXPECT_GE(LogHistogram::upper_bound_of(b), v) << v;
    if (b > 0) {
      EXPECT_LT(LogHistogram::upper_bound_of(b - 1), v) << v;
    }
  }
  EXPECT_EQ(LogHistogram::bucket_of(-5), 0u);
  EXPECT_EQ(LogHistogram::bucket_of(INT64_MAX), LogHistogram::kBuckets - 1);
}

TEST(StatsCell, SummaryFollowsTheRecordedValues) {
  StatsCell cell;
  // 1..1000 us; exact p50 = 500 us, p99 = 990 us; the histogram may round up by one bucket (12.5 %).
  for (int i = 1; i <= 1000; ++i) {
    cell.record_run(i * 1000, 2000, i % 10 == 0, i % 100 == 0);
  }
  cell.add_skipped(7);
  const TaskStats s = cell.task_snapshot();
  EXPECT_EQ(s.runs, 1000u);
  EXPECT_EQ(s.overruns, 100u);
  EXPECT_EQ(s.deadline_misses, 10u);
  EXPECT_EQ(s.skipped, 7u);
  EXPECT_EQ(s.wakeup.count, 1000u);
  EXPECT_EQ(s.wakeup.min_ns, 1000);
  EXPECT_EQ(s.wakeup.max_ns, 1'000'000);
  EXPECT_GE(s.wakeup.p50_ns, 500'000);
  EXPECT_LE(s.wakeup.p50_ns, 562'500);
  EXPECT_GE(s.wakeup.p99_ns, 990'000);
  EXPECT_LE(s.wakeup.p99_ns, 1'000'000);
  EXPECT_DOUBLE_EQ(s.wakeup.mean_ns, 500'500.0);
  EXPECT_EQ(s.execution.min_ns, 2000);
  EXPECT_EQ(s.execution.max_ns, 2000);
  EXPECT_EQ(s.execution.p99_ns, 2000);  // clamped to [min, max]
}

TEST(StatsCell, EmptySnapshotIsAllZero) {
  StatsCell cell;
  const TaskStats s = cell.task_snapshot();
  EXPECT_EQ(s.runs, 0u);
  EXPECT_EQ(s.wakeup.count, 0u);
  EXPECT_EQ(s.wakeup.max_ns, 0);
}

}  // namespace tt::rt

#include <atomic>
#include <thread>

namespace tt::rt {

// The sequence lock must never show a half-written update: in every snapshot taken while the
// writer runs, the run counter and both histograms' counts agree.
TEST(StatsCell, SnapshotsTakenDuringWritesAreConsistent) {
  StatsCell cell;
  std::atomic<bool> done{false};
  constexpr int kRuns = 100'000;
  std::thread writer([&] {
    for (int i = 0; i < kRuns; ++i) cell.record_run(i % 5000, i % 300, (i & 1) != 0, false);
    done.store(true, std::memory_order_release);
  });
  std::uint64_t snapshots = 0;
  std::uint64_t last_runs = 0;
  bool consistent = true;
  while (!done.load(std::memory_order_acquire) || snapshots == 0) {
    const TaskStats s = cell.task_snapshot();
    consistent = consistent && s.runs == s.wakeup.count && s.runs == s.execution.count &&
                 s.overruns == s.runs / 2 && s.runs >= last_runs;
    last_runs = s.runs;
    ++snapshots;
  }
  writer.join();
  EXPECT_TRUE(consistent);
  EXPECT_GT(snapshots, 0u);
  EXPECT_EQ(cell.task_snapshot().runs, static_cast<std::uint64_t>(kRuns));
}

}  // namespace tt::rt
