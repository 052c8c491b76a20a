#include <gtest/gtest.h>

#include <cstdint>
#include <thread>

#include "bldc/rt/spsc_queue.hpp"

namespace bldc::rt {
namespace {

TEST(SpscQueueStress, DeliversAMillionItemsFromOneThreadToAnotherExactlyOnceInOrder) {
  constexpr std::uint64_t kItems = 1'000'000;
  SpscQueue<std::uint64_t, 4096> queue;  // ~244 trips round the ring
  std::uint64_t full_retries = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems; ++i) {
      while (!queue.TryPush(i)) {
        ++full_retries;
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expected = 0, out_of_order = 0, empty_polls = 0;
  while (expected < kItems) {
    std::uint64_t value = 0;
    if (!queue.TryPop(value)) {
      ++empty_polls;
      std::this_thread::yield();
      continue;
    }
    if (value != expected) ++out_of_order;
    expected = value + 1;
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(expected, kItems);
  std::uint64_t extra = 0;
  EXPECT_FALSE(queue.TryPop(extra));
  RecordProperty("full_retries", std::to_string(full_retries));
  RecordProperty("empty_polls", std::to_string(empty_polls));
}

}  // namespace
}  // namespace bldc::rt
