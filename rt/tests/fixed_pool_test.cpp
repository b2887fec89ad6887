#include "tissuetrack/rt/fixed_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include "tissuetrack/rt/spsc_queue.hpp"

namespace tt::rt {

TEST(FixedPool, HandsOutEveryIndexOnceThenReportsExhaustion) {
  FixedPool<int, 4> pool([](int& v, std::uint32_t i) { v = static_cast<int>(i) * 10; });
  std::set<std::uint32_t> got;
  for (int i = 0; i < 4; ++i) {
    const auto idx = pool.acquire();
    ASSERT_NE(idx, pool.kNone);
    EXPECT_EQ(pool[idx], static_cast<int>(idx) * 10);
    got.insert(idx);
  }
  EXPECT_EQ(got.size(), 4u);
  EXPECT_EQ(pool.in_use(), 4u);
  EXPECT_EQ(pool.acquire(), pool.kNone);
  EXPECT_EQ(pool.exhausted(), 1u);
  EXPECT_TRUE(pool.release(2));
  EXPECT_FALSE(pool.release(2)) << "double release must be refused";
  EXPECT_FALSE(pool.release(17)) << "out of range";
  EXPECT_EQ(pool.in_use(), 3u);
  EXPECT_EQ(pool.acquire(), 2u);
}

TEST(FixedPool, IndicesMoveThroughAQueueBetweenThreads) {
  // The frame pattern: the producer acquires, fills and queues an index; the consumer checks and
  // releases it. No index is ever held twice; everything returns to the pool.
  struct Frame {
    std::uint64_t seq = 0;
    std::uint64_t payload[8] = {};
  };
  auto pool = std::make_unique<FixedPool<Frame, 4>>();
  auto q = std::make_unique<SpscQueue<std::uint32_t, 4>>();
  constexpr std::uint64_t kFrames = 50'000;
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> sent{0};
  std::thread producer([&] {
    for (std::uint64_t s = 1; s <= kFrames; ++s) {
      const auto idx = pool->acquire();
      if (idx == pool->kNone) continue;  // consumer behind: frame dropped
      Frame& f = (*pool)[idx];
      f.seq = s;
      for (auto& p : f.payload) p = s * 3;
      if (q->try_push(idx)) {
        sent.fetch_add(1, std::memory_order_relaxed);
      } else {
        pool->release(idx);
      }
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t received = 0;
  std::uint64_t last = 0;
  bool ok = true;
  for (;;) {
    std::uint32_t idx = 0;
    if (q->try_pop(idx)) {
      const Frame& f = (*pool)[idx];
      ok = ok && f.seq > last;
      for (auto p : f.payload) ok = ok && p == f.seq * 3;
      last = f.seq;
      ok = pool->release(idx) && ok;
      ++received;
    } else if (done.load(std::memory_order_acquire) && q->empty_approx()) {
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(ok);
  EXPECT_EQ(received, sent.load());
  EXPECT_EQ(pool->in_use(), 0u);
  EXPECT_GT(received, 0u);
}

TEST(FixedPool, ConcurrentAcquireReleaseFromTwoThreadsNeverSharesAnIndex) {
  auto pool = std::make_unique<FixedPool<std::atomic<int>, 8>>();
  std::atomic<bool> shared{false};
  auto churn = [&] {
    for (int i = 0; i < 50'000; ++i) {
      const auto idx = pool->acquire();
      if (idx == pool->kNone) continue;
      if ((*pool)[idx].fetch_add(1) != 0) shared = true;  // someone else holds it too
      (*pool)[idx].fetch_sub(1);
      pool->release(idx);
    }
  };
  std::thread a(churn);
  std::thread b(churn);
  a.join();
  b.join();
  EXPECT_FALSE(shared.load());
  EXPECT_EQ(pool->in_use(), 0u);
}

}  // namespace tt::rt
