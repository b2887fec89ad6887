#include "tissuetrack/rt/fork_join.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace {

TEST(ForkJoin, RunsEveryTaskOnceOnItsThread) {
  for (int threads = 1; threads <= 4; ++threads) {
    tt::rt::ForkJoin team(threads);
    EXPECT_EQ(team.threads(), threads);
    for (int tasks : {0, 1, 3, 13, 64}) {
      std::vector<int> runs(static_cast<std::size_t>(tasks), 0);
      std::vector<int> on(static_cast<std::size_t>(tasks), -1);
      team.run(tasks, [&](int task, int thread) noexcept {
        ++runs[static_cast<std::size_t>(task)];
        on[static_cast<std::size_t>(task)] = thread;
      });
      for (int t = 0; t < tasks; ++t) {
        EXPECT_EQ(runs[static_cast<std::size_t>(t)], 1) << threads << " threads, task " << t;
        EXPECT_EQ(on[static_cast<std::size_t>(t)], t % threads) << threads << " threads, task " << t;
      }
    }
  }
}

// Back-to-back runs: each one sees the writes of the one before (the caller reduces between runs).
TEST(ForkJoin, EachRunSeesThePreviousRunsResults) {
  tt::rt::ForkJoin team(3);
  std::vector<long> slots(9, 0);
  long total = 0;
  for (int round = 0; round < 2000; ++round) {
    team.run(9, [&](int task, int) noexcept { slots[static_cast<std::size_t>(task)] += task + 1; });
    total = 0;
    for (long v : slots) total += v;
    ASSERT_EQ(total, 45L * (round + 1)) << "round " << round;
  }
}

TEST(ForkJoin, WorkersRunConcurrentlyWithTheCaller) {
  tt::rt::ForkJoin team(2);
  std::atomic<int> arrived{0};
  std::atomic<bool> both{false};
  // Task 0 (the caller) waits until task 1 (the worker) has started: only possible if they overlap.
  team.run(2, [&](int, int) noexcept {
    arrived.fetch_add(1);
    while (arrived.load() < 2) {
    }
    both.store(true);
  });
  EXPECT_TRUE(both.load());
  EXPECT_EQ(arrived.load(), 2);
}

TEST(ForkJoin, RefusesThreadCountsOutsideItsRange) {
  EXPECT_THROW(tt::rt::ForkJoin(0), std::invalid_argument);
  EXPECT_THROW(tt::rt::ForkJoin(tt::rt::ForkJoin::kMaxThreads + 1), std::invalid_argument);
}

}  // namespace
