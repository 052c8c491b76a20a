// Timing tests on the real CLOCK_MONOTONIC at ordinary (not real-time) priority, so the bounds
// on latency are loose (a period); what they pin down is the grid and the skip-not-burst rule.

#include "bldc/rt/periodic_timer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <ctime>

#include "bldc/rt/clock.hpp"

namespace bldc::rt {
namespace {

void SleepForNs(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(ns % kNsPerS);
  while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
  }
}

TEST(PeriodicTimer, WakesOnTheGridOfMultiplesOfThePeriodAfterEachDeadline) {
  constexpr std::int64_t kPeriodNs = 2 * kNsPerMs;
  PeriodicTimer timer(kPeriodNs);
  EXPECT_EQ(timer.period_ns(), kPeriodNs);
  const std::int64_t first_ns = MonotonicNowNs() + kPeriodNs;
  timer.Start(first_ns);
  for (std::int64_t k = 0; k < 50; ++k) {
    const WakeInfo wake = timer.WaitNext();
    if (wake.missed_slots > 0) {
      // The machine stalled us for a whole period: legitimate, but then the grid moves on.
      k += wake.missed_slots;
    }
    ASSERT_EQ(wake.deadline_ns, first_ns + k * kPeriodNs);
    EXPECT_GE(wake.woke_ns, wake.deadline_ns);
    EXPECT_EQ(wake.latency_ns, wake.woke_ns - wake.deadline_ns);
  }
  EXPECT_EQ(timer.next_deadline_ns() % kPeriodNs, first_ns % kPeriodNs);
}

TEST(PeriodicTimer, RunsALateCycleAtOnceWithoutAnOverrunWhenLessThanAPeriodLate) {
  constexpr std::int64_t kPeriodNs = 5 * kNsPerMs;
  PeriodicTimer timer(kPeriodNs);
  timer.Start(MonotonicNowNs() + kPeriodNs);
  const WakeInfo first = timer.WaitNext();
  SleepForNs(kPeriodNs + kPeriodNs / 4);  // the next deadline is now 0.25 periods past
  const WakeInfo late = timer.WaitNext();
  if (late.missed_slots > 0) GTEST_SKIP() << "the 1.25-period sleep overslept by > 0.75 period";
  EXPECT_EQ(late.deadline_ns, first.deadline_ns + kPeriodNs);
  EXPECT_GE(late.latency_ns, kPeriodNs / 4);
  EXPECT_EQ(timer.overruns(), 0);
  EXPECT_EQ(timer.missed_slots(), 0);
}

TEST(PeriodicTimer, SkipsTheSlotsMissedByAnOverrunInsteadOfBurstingThem) {
  constexpr std::int64_t kPeriodNs = 5 * kNsPerMs;
  constexpr std::int64_t kWindowSlots = 30;
  PeriodicTimer timer(kPeriodNs);
  const std::int64_t first_ns = MonotonicNowNs() + kPeriodNs;
  timer.Start(first_ns);
  const std::int64_t window_end_ns = first_ns + kWindowSlots * kPeriodNs;  // exclusive
  std::int64_t wakes = 0;
  bool injected = false, check_this_wake = false;
  WakeInfo wake{}, previous{};
  for (;;) {
    const std::int64_t called_ns = MonotonicNowNs();
    wake = timer.WaitNext();
    if (wake.deadline_ns >= window_end_ns) break;
    ++wakes;
    ASSERT_EQ((wake.deadline_ns - first_ns) % kPeriodNs, 0) << "off the grid";
    if (wakes > 1) {
      ASSERT_EQ(wake.deadline_ns, previous.deadline_ns + (wake.missed_slots + 1) * kPeriodNs);
    }
    if (check_this_wake) {
      // The cycle after the injected 3.5-period stall: >= 3 slots skipped, the new deadline was
      // in the future when WaitNext was called, and it woke close to it (a burst would have
      // returned at once, >= 2.5 periods late, and then again and again).
      EXPECT_GE(wake.missed_slots, 3);
      EXPECT_GT(wake.deadline_ns, called_ns);
      EXPECT_LT(wake.latency_ns, kPeriodNs);
      check_this_wake = false;
    }
    if (wakes == 10) {
      SleepForNs(kPeriodNs * 7 / 2);
      injected = check_this_wake = true;
    }
    previous = wake;
  }
  ASSERT_TRUE(injected);
  EXPECT_GE(timer.overruns(), 1);
  EXPECT_GE(timer.missed_slots(), 3);
  // Every slot of the window was either woken for or counted as missed, none twice. (Slots the
  // final, out-of-window wake skipped count only where they lie inside the window.)
  const std::int64_t final_skip_start_ns = wake.deadline_ns - wake.missed_slots * kPeriodNs;
  const std::int64_t final_missed_in_window = std::clamp<std::int64_t>(
      (window_end_ns - final_skip_start_ns) / kPeriodNs, 0, wake.missed_slots);
  const std::int64_t missed_in_window =
      timer.missed_slots() - wake.missed_slots + final_missed_in_window;
  EXPECT_EQ(wakes + missed_in_window, kWindowSlots);
  EXPECT_LE(wakes, kWindowSlots - 3);
}

}  // namespace
}  // namespace bldc::rt
