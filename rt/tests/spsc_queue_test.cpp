#include "tissuetrack/rt/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "lifecycle.hpp"

namespace tt::rt {

using test::Lifecycle;
using test::NoDefault;

static_assert(alignof(SpscQueue<int, 4>) >= kCacheLine);

TEST(SpscQueue, CapacityOneFillsEmptiesAndCountsDrops) {
  SpscQueue<int, 1> q;
  int out = -1;
  EXPECT_FALSE(q.try_pop(out));
  EXPECT_TRUE(q.try_push(7));
  EXPECT_FALSE(q.try_push(8));
  EXPECT_FALSE(q.try_push(9));
  EXPECT_EQ(q.drops(), 2u);
  EXPECT_EQ(q.size_approx(), 1u);
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(out, 7);
  EXPECT_FALSE(q.try_pop(out));
  EXPECT_TRUE(q.try_push(10));
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(out, 10);
}

TEST(SpscQueue, NonPowerOfTwoCapacityWrapsAroundInOrder) {
  SpscQueue<std::uint64_t, 3> q;
  std::uint64_t next_in = 0;
  std::uint64_t next_out = 0;
  // Many wrap-arounds with varying fill levels; FIFO order and no loss.
  for (int round = 0; round < 1000; ++round) {
    const int pushes = round % 4;  // 0..3, sometimes one more than fits
    for (int i = 0; i < pushes; ++i) {
      if (q.try_push(next_in)) ++next_in;
    }
    const int pops = (round * 7) % 4;
    for (int i = 0; i < pops; ++i) {
      std::uint64_t v = 0;
      if (!q.try_pop(v)) break;
      EXPECT_EQ(v, next_out);
      ++next_out;
    }
    ASSERT_LE(q.size_approx(), 3u);
    ASSERT_EQ(q.size_approx(), next_in - next_out);
  }
  EXPECT_GT(next_out, 500u);
}

TEST(SpscQueue, ElementsAreConstructedAndDestroyedExactlyOnce) {
  Lifecycle::reset();
  {
    SpscQueue<Lifecycle, 4> q;
    EXPECT_EQ(Lifecycle::alive(), 0) << "the queue must not construct elements up front";
    for (std::uint64_t i = 0; i < 10; ++i) {
      Lifecycle v(i);
      (void)q.try_push(std::move(v));
      if (i % 3 == 2) {
        Lifecycle out;
        ASSERT_TRUE(q.try_pop(out));
      }
    }
    EXPECT_EQ(q.size_approx(), 4u);
    EXPECT_EQ(Lifecycle::alive(), 4);  // exactly the queued ones
  }
  EXPECT_EQ(Lifecycle::constructed.load(), Lifecycle::destroyed.load());
  EXPECT_EQ(Lifecycle::alive(), 0);
}

TEST(SpscQueue, WorksWithoutDefaultConstructor) {
  SpscQueue<NoDefault, 2> q;
  EXPECT_TRUE(q.try_emplace(3));
  EXPECT_TRUE(q.try_push(NoDefault(4)));
  EXPECT_FALSE(q.try_emplace(5));
  NoDefault out(0);
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(out.value, 3);
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(out.value, 4);
}

// Two threads, a tiny queue (constant wrap-around and full/empty races): every value arrives once,
// in order; pushed = popped + drops; the sum matches. Runs under ThreadSanitizer in CI.
TEST(SpscQueue, TwoThreadStressKeepsSequenceAndSum) {
  auto q = std::make_unique<SpscQueue<std::uint64_t, 8>>();
  constexpr std::uint64_t kValues = 200'000;
  std::atomic<bool> producer_done{false};
  std::uint64_t pushed_sum = 0;
  std::uint64_t pushed = 0;
  std::thread producer([&] {
    for (std::uint64_t v = 1; v <= kValues; ++v) {
      // Retry a few times, then give up on this value (counts as a drop), like a real producer.
      bool ok = false;
      for (int tries = 0; tries < 4 && !ok; ++tries) ok = q->try_push(v);
      if (ok) {
        pushed_sum += v;
        ++pushed;
      }
    }
    producer_done.store(true, std::memory_order_release);
  });
  std::uint64_t popped = 0;
  std::uint64_t popped_sum = 0;
  std::uint64_t last = 0;
  bool ordered = true;
  for (;;) {
    std::uint64_t v = 0;
    if (q->try_pop(v)) {
      ordered = ordered && v > last;
      last = v;
      popped_sum += v;
      ++popped;
    } else if (producer_done.load(std::memory_order_acquire)) {
      if (!q->try_pop(v)) break;  // drained after the producer finished
      ordered = ordered && v > last;
      last = v;
      popped_sum += v;
      ++popped;
    }
  }
  producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(popped, pushed);
  EXPECT_EQ(popped_sum, pushed_sum);
  // Each refused value was tried 4 times, each try counted as a drop.
  EXPECT_GE(q->drops(), (kValues - pushed) * 4);
  EXPECT_GT(popped, 0u);
}

}  // namespace tt::rt
