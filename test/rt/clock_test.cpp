#include "bldc/rt/clock.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <thread>

namespace bldc::rt {
namespace {

TEST(MonotonicNowNs, NeverGoesBackwardsAndAdvancesAcrossASleep) {
  std::int64_t previous_ns = MonotonicNowNs();
  for (int i = 0; i < 10000; ++i) {
    const std::int64_t now_ns = MonotonicNowNs();
    ASSERT_GE(now_ns, previous_ns);
    previous_ns = now_ns;
  }
  const std::int64_t before_ns = MonotonicNowNs();
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_GE(MonotonicNowNs() - before_ns, 2 * kNsPerMs);
}

TEST(RealtimeNowUs, AgreesWithTheSystemClockInMicrosecondsSinceTheEpoch) {
  const auto system_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count();
  const std::int64_t now_us = RealtimeNowUs();
  EXPECT_NEAR(static_cast<double>(now_us), static_cast<double>(system_us), 1e5);
  EXPECT_GT(now_us, std::int64_t{1'600'000'000} * 1'000'000);  // after Sept. 2020
}

}  // namespace
}  // namespace bldc::rt
