#include "tissuetrack/rt/latest.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace tt::rt {

TEST(Latest, NewestWinsAndOverwritesAreReported) {
  Latest<int> l;
  EXPECT_FALSE(l.take());
  EXPECT_FALSE(l.pending());
  l.write_slot() = 1;
  EXPECT_FALSE(l.publish());
  EXPECT_TRUE(l.pending());
  l.write_slot() = 2;
  EXPECT_TRUE(l.publish());  // 1 was never read
  ASSERT_TRUE(l.take());
  EXPECT_EQ(l.read_slot(), 2);
  EXPECT_FALSE(l.pending());
  EXPECT_FALSE(l.take());
  l.write_slot() = 3;
  EXPECT_FALSE(l.publish());
  EXPECT_EQ(l.read_slot(), 2);  // unchanged until the next take
  ASSERT_TRUE(l.take());
  EXPECT_EQ(l.read_slot(), 3);
  l.write_slot() = 4;
  (void)l.publish();
  l.clear();
  EXPECT_FALSE(l.pending());
  EXPECT_FALSE(l.take());
}

// Buffers sized once before the threads start keep their storage: the slots are rotated, never
// reallocated, and the writer never writes the slot the reader holds.
TEST(Latest, SlotsSizedAtSetUpRotateWithoutReallocating) {
  Latest<std::vector<int>> l;
  const int* data[3];
  for (int i = 0; i < 3; ++i) {
    l.slot(i).assign(8, 0);
    data[i] = l.slot(i).data();
  }
  for (int v = 1; v < 40; ++v) {
    std::vector<int>& w = l.write_slot();
    ASSERT_EQ(w.size(), 8u);
    if (v > 1) {
      ASSERT_NE(w.data(), l.read_slot().data()) << "writer and reader share a slot";
    }
    w.assign(8, v);
    (void)l.publish();
    if (v % 2 == 0) {
      ASSERT_TRUE(l.take());
      EXPECT_EQ(l.read_slot()[7], v);
    }
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(l.slot(i).data(), data[i]);
}

// A value made of many words, all equal: a torn read would show different words.
struct Block {
  std::array<std::uint64_t, 16> w{};
};

TEST(Latest, TwoThreadStressNeverTearsAndNeverGoesBack) {
  auto l = std::make_unique<Latest<Block>>();
  constexpr std::uint64_t kValues = 100'000;
  std::atomic<bool> done{false};
  std::uint64_t lost = 0;
  std::thread writer([&] {
    for (std::uint64_t v = 1; v <= kValues; ++v) {
      l->write_slot().w.fill(v);
      if (l->publish()) ++lost;
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t last = 0, reads = 0;
  bool torn = false, backwards = false;
  auto check = [&] {
    const Block& b = l->read_slot();
    for (auto x : b.w) torn = torn || x != b.w[0];
    backwards = backwards || b.w[0] <= last;
    last = b.w[0];
    ++reads;
  };
  while (last != kValues) {
    if (l->take()) {
      check();
    } else if (done.load(std::memory_order_acquire)) {
      if (l->take()) check();
      break;
    }
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(backwards);
  EXPECT_EQ(last, kValues) << "the final value must always be readable";
  EXPECT_EQ(reads + lost, kValues) << "every value was either read or reported lost";
}

}  // namespace tt::rt
