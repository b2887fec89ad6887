#include "tissuetrack/rt/mailbox.hpp"

#include <gtest/gtest.h>

#include <cstdint>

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

// Mailbox is Latest with a copy in and out: the two-thread stress test is Latest's (latest_test.cpp).

}  // namespace tt::rt
