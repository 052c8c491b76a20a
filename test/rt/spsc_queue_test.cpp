#include "bldc/rt/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace bldc::rt {
namespace {

TEST(SpscQueue, PopsItemsInTheOrderTheyWerePushed) {
  SpscQueue<int, 8> queue;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(queue.TryPush(i));
  EXPECT_EQ(queue.SizeApprox(), 5u);
  for (int i = 0; i < 5; ++i) {
    int out = -1;
    ASSERT_TRUE(queue.TryPop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_EQ(queue.SizeApprox(), 0u);
}

TEST(SpscQueue, RefusesAPopWhenEmptyAndLeavesTheOutputUntouched) {
  SpscQueue<int, 4> queue;
  int out = 42;
  EXPECT_FALSE(queue.TryPop(out));
  EXPECT_EQ(out, 42);
}

TEST(SpscQueue, AcceptsExactlyCapacityItemsThenRefusesAPushUntilOneIsPopped) {
  SpscQueue<int, 4> queue;
  static_assert(SpscQueue<int, 4>::Capacity() == 4);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(queue.TryPush(i));
  EXPECT_FALSE(queue.TryPush(99));
  EXPECT_EQ(queue.SizeApprox(), 4u);
  int out = -1;
  ASSERT_TRUE(queue.TryPop(out));
  EXPECT_EQ(out, 0);
  EXPECT_TRUE(queue.TryPush(4));
  EXPECT_FALSE(queue.TryPush(5));
  for (int expected = 1; expected <= 4; ++expected) {
    ASSERT_TRUE(queue.TryPop(out));
    EXPECT_EQ(out, expected);
  }
  EXPECT_FALSE(queue.TryPop(out));
}

TEST(SpscQueue, KeepsOrderAcrossManyWraparoundsOfTheRing) {
  struct Sample {
    std::int64_t time_ns;
    double value;
  };
  SpscQueue<Sample, 8> queue;
  std::int64_t next_push = 0, next_pop = 0;
  // Uneven push / pop bursts walk the indices round the ring more than 1000 times.
  for (int round = 0; round < 4000; ++round) {
    const int pushes = 1 + round % 7, pops = 1 + (round * 3) % 6;
    for (int i = 0; i < pushes; ++i) {
      if (!queue.TryPush({next_push, 0.5 * static_cast<double>(next_push)})) break;
      ++next_push;
    }
    for (int i = 0; i < pops; ++i) {
      Sample out{};
      if (!queue.TryPop(out)) break;
      ASSERT_EQ(out.time_ns, next_pop);
      ASSERT_EQ(out.value, 0.5 * static_cast<double>(next_pop));
      ++next_pop;
    }
    ASSERT_EQ(queue.SizeApprox(), static_cast<std::size_t>(next_push - next_pop));
  }
  EXPECT_GT(next_pop, 8 * 1000);
}

}  // namespace
}  // namespace bldc::rt
