#include "tissuetrack/rt/clock.hpp"

#include <gtest/gtest.h>

namespace tt::rt {

TEST(ManualClock, MovesOnlyForwardAndOnlyWhenTold) {
  ManualClock c(1000);
  EXPECT_EQ(c.now_ns(), 1000);
  c.sleep_until_ns(5000);
  EXPECT_EQ(c.now_ns(), 5000);
  c.sleep_until_ns(3000);  // in the past: no-op
  EXPECT_EQ(c.now_ns(), 5000);
  c.advance_ns(250);
  EXPECT_EQ(c.now_ns(), 5250);
  c.advance_ns(-100);
  EXPECT_EQ(c.now_ns(), 5250);
  c.set_ns(10);
  EXPECT_EQ(c.now_ns(), 5250);
}

TEST(MonotonicClock, AbsoluteSleepReachesItsDeadline) {
  MonotonicClock c;
  const std::int64_t t0 = c.now_ns();
  EXPECT_GT(t0, 0);
  const std::int64_t target = t0 + 2'000'000;
  c.sleep_until_ns(target);
  EXPECT_GE(c.now_ns(), target);
  const std::int64_t before = c.now_ns();
  c.sleep_until_ns(before - 1'000'000);  // already past: returns at once
  EXPECT_LT(c.now_ns() - before, 50'000'000);
}

}  // namespace tt::rt
