#include "tissuetrack/rt/mailbox.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

namespace tt::rt {

TEST(Mailbox, ReadsOnlyNewValuesAndAlwaysTheLatest) {
  Mailbox<int> m;
  int out = -1;
  EXPECT_FALSE(m.read_latest(out));
  EXPECT_EQ(out, -1);
  m.publish(1);
  ASSERT_TRUE(m.read_latest(out));
  EXPECT_EQ(out, 1);
  EXPECT_FALSE(m.read_latest(out));
  EXPECT_EQ(out, 1);
  m.publish(2);
  m.publish(3);
  m.publish(4);  // overwrites: the reader sees only the newest
  ASSERT_TRUE(m.read_latest(out));
  EXPECT_EQ(out, 4);
  EXPECT_FALSE(m.read_latest(out));
  EXPECT_EQ(m.publishes(), 4u);
  // Buffers rotate through all three slots many times without losing the newest value.
  for (int i = 5; i < 50; ++i) {
    m.publish(i);
    if (i % 3 == 0) {
      ASSERT_TRUE(m.read_latest(out));
      EXPECT_EQ(out, i);
    }
  }
}

// A value made of many words, all equal: a torn read would show different words.
struct Block {
  std::array<std::uint64_t, 16> w{};
};

TEST(Mailbox, TwoThreadStressNeverTearsAndNeverGoesBack) {
  auto m = std::make_unique<Mailbox<Block>>();
  constexpr std::uint64_t kValues = 100'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    Block b;
    for (std::uint64_t v = 1; v <= kValues; ++v) {
      b.w.fill(v);
      m->publish(b);
    }
    done.store(true, std::memory_order_release);
  });
  Block b;
  std::uint64_t last = 0;
  std::uint64_t reads = 0;
  bool torn = false;
  bool backwards = false;
  auto check = [&] {
    for (auto x : b.w) torn = torn || x != b.w[0];
    backwards = backwards || b.w[0] <= last;
    last = b.w[0];
    ++reads;
  };
  // Read until the final value arrives; once the writer is done, it must be readable at once.
  while (last != kValues) {
    if (m->read_latest(b)) {
      check();
    } else if (done.load(std::memory_order_acquire)) {
      if (m->read_latest(b)) check();
      break;
    }
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(backwards);
  EXPECT_EQ(last, kValues) << "the final value must always be readable";
  EXPECT_GT(reads, 0u);
}

}  // namespace tt::rt
