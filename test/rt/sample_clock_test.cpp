#include "bldc/rt/sample_clock.hpp"

#include <gtest/gtest.h>

#include <cstdint>

namespace bldc::rt::sample_clock_test {
namespace {

constexpr std::int64_t kPeriodNs = 100'000;
constexpr std::int64_t kOffsetNs = 7'000'000'000;  // the two clocks' origins and the transport

TEST(SampleClock, AnOnTimeStreamHasNoLatenessAndPredictsTheNextSample) {
  SampleClock clock(kPeriodNs, 10);
  for (std::int64_t k = 0; k < 50; ++k) {
    EXPECT_EQ(clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs, false), 0);
    EXPECT_EQ(clock.NextDue_ns(), kOffsetNs + (k + 1) * kPeriodNs);
  }
  EXPECT_EQ(clock.late_periods(), 0);
}

TEST(SampleClock, LatenessIsMeasuredAboveTheFloorOfThePreviousBlock) {
  SampleClock clock(kPeriodNs, 10);
  for (std::int64_t k = 0; k < 10; ++k)
    clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs, false);
  // Jitter of 3 µs on every sample of the next block, one sample 250 µs late.
  for (std::int64_t k = 10; k < 20; ++k) {
    const std::int64_t late_ns = k == 15 ? 250'000 : 3'000;
    EXPECT_EQ(clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs + late_ns, false), late_ns);
    if (k == 15) {
      EXPECT_EQ(clock.late_periods(), 2);
    }
  }
  EXPECT_EQ(clock.late_periods(), 0);
  // The floor of that block is 3 µs higher: the stage's clock runs that much behind now.
  EXPECT_EQ(clock.Observe(20 * kPeriodNs, kOffsetNs + 20 * kPeriodNs + 3'000, false), 0);
}

TEST(SampleClock, TheFirstBlockTakesTheSmallestOffsetSoFar) {
  SampleClock clock(kPeriodNs, 100);
  EXPECT_EQ(clock.Observe(0, kOffsetNs + 40'000, false), 0);             // the floor starts here
  EXPECT_EQ(clock.Observe(kPeriodNs, kOffsetNs + kPeriodNs, false), 0);  // lower: the new floor
  EXPECT_EQ(clock.Observe(2 * kPeriodNs, kOffsetNs + 2 * kPeriodNs + 40'000, false), 40'000);
}

TEST(SampleClock, FollowsADriftBetweenTheClocksWithinTwoBlocks) {
  SampleClock clock(kPeriodNs, 100);
  std::int64_t worst_late_ns = 0;
  for (std::int64_t k = 0; k < 2000; ++k) {
    const std::int64_t drift_ns = k * 5;  // 50 ppm: the stage's clock slow against ours
    const std::int64_t late_ns =
        clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs + drift_ns, false);
    if (k >= 200) worst_late_ns = std::max(worst_late_ns, late_ns);
  }
  EXPECT_LE(worst_late_ns, 2 * 100 * 5);  // two blocks of drift, no more
}

TEST(SampleClock, ARebaseTakesTheFloorAfreshAfterTheStageHeldItsTime) {
  SampleClock clock(kPeriodNs, 10);
  for (std::int64_t k = 0; k < 30; ++k)
    clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs, false);
  // The stage held its time for 80 ms: its samples arrive 80 ms later against their time.
  constexpr std::int64_t kHeldNs = 80'000'000;
  EXPECT_EQ(clock.Observe(30 * kPeriodNs, kOffsetNs + 30 * kPeriodNs + kHeldNs, true), 0);
  EXPECT_EQ(clock.Observe(31 * kPeriodNs, kOffsetNs + 31 * kPeriodNs + kHeldNs, false), 0);
  EXPECT_EQ(clock.NextDue_ns(), kOffsetNs + 32 * kPeriodNs + kHeldNs);
  // Without the rebase the same samples read as 800 periods late.
  SampleClock unaware(kPeriodNs, 10);
  for (std::int64_t k = 0; k < 30; ++k)
    unaware.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs, false);
  unaware.Observe(30 * kPeriodNs, kOffsetNs + 30 * kPeriodNs + kHeldNs, false);
  EXPECT_EQ(unaware.late_periods(), 800);
}

TEST(SampleClock, AStageClockThatSlipsAPeriodIsFollowedAfterAFewSamples) {
  SampleClock clock(kPeriodNs, 100);
  for (std::int64_t k = 0; k < 200; ++k)
    clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs, false);
  // The stage overslept a period and stepped no time for it: every sample comes a period later.
  std::int64_t late_ns = 0;
  for (std::int64_t k = 200; k < 200 + SampleClock::kSlipSamples; ++k) {
    late_ns = clock.Observe(k * kPeriodNs, kOffsetNs + (k + 1) * kPeriodNs, false);
  }
  EXPECT_EQ(late_ns, 0) << "the slip is taken from the last of kSlipSamples late samples on";
  EXPECT_EQ(clock.Observe(300 * kPeriodNs, kOffsetNs + 301 * kPeriodNs + 4'000, false), 4'000);
}

TEST(SampleClock, ABacklogWorkedOffIsNoSlip) {
  SampleClock clock(kPeriodNs, 100);
  for (std::int64_t k = 0; k < 200; ++k)
    clock.Observe(k * kPeriodNs, kOffsetNs + k * kPeriodNs, false);
  // The loop was away 3 ms: samples 200..230 waited and are taken 2 µs apart.
  constexpr std::int64_t kBackNs = kOffsetNs + 230 * kPeriodNs;
  for (std::int64_t k = 200; k <= 230; ++k)
    clock.Observe(k * kPeriodNs, kBackNs + (k - 200) * 2'000, false);
  // Caught up, on time again: no lateness left over from the backlog.
  EXPECT_LE(clock.Observe(232 * kPeriodNs, kOffsetNs + 232 * kPeriodNs, false), 0);
  EXPECT_EQ(clock.Observe(233 * kPeriodNs, kOffsetNs + 233 * kPeriodNs + 5'000, false), 5'000);
}

TEST(SampleClock, NothingIsDueBeforeTheFirstSample) {
  const SampleClock clock(kPeriodNs);
  EXPECT_EQ(clock.NextDue_ns(), 0);
  EXPECT_EQ(clock.late_periods(), 0);
}

TEST(SampleCadence, WaitsForEachSampleUntilHalfAPeriodPastItsDueTime) {
  constexpr std::int64_t kStartNs = 1'000'000'000;
  SampleCadence cadence(kPeriodNs, kStartNs);
  EXPECT_EQ(cadence.deadline_ns(), kStartNs + kPeriodNs + kPeriodNs / 2);
  const SampleCadence::Cycle c = cadence.OnSample(0, kStartNs + 20'000, false, false);
  EXPECT_EQ(c.late_ns, 0);
  EXPECT_EQ(c.missed_slots, 0);
  EXPECT_EQ(cadence.deadline_ns(), kStartNs + 20'000 + kPeriodNs + kPeriodNs / 2);
}

TEST(SampleCadence, ASilenceRunsOneCycleAPeriodAndSkipsWhatTheLoopOverslept) {
  SampleCadence cadence(kPeriodNs, 0);
  cadence.OnSample(0, 0, false, false);  // the next is due at 100 µs, waited for until 150 µs
  SampleCadence::Cycle c = cadence.OnSilence(151'000);
  EXPECT_EQ(c.late_ns, 1'000);
  EXPECT_EQ(c.missed_slots, 0);
  EXPECT_EQ(cadence.deadline_ns(), 250'000);
  c = cadence.OnSilence(250'000 + 3 * kPeriodNs + 10'000);  // the loop itself was 3 periods late
  EXPECT_EQ(c.missed_slots, 3);
  EXPECT_EQ(cadence.deadline_ns(), 250'000 + 4 * kPeriodNs);
  EXPECT_EQ(cadence.late_cycles(), 1);
  EXPECT_EQ(cadence.missed_slots(), 3);
}

TEST(SampleCadence, ABacklogCountsAsOneLateCycleNotOnePerSample) {
  SampleCadence cadence(kPeriodNs, 0);
  for (std::int64_t k = 0; k < 10; ++k)
    cadence.OnSample(k * kPeriodNs, k * kPeriodNs, false, false);
  // The loop was away for 5 periods: samples 10..15 wait for it and are taken at once.
  constexpr std::int64_t kBackAtNs = 15 * kPeriodNs + 5'000;
  for (std::int64_t k = 10; k <= 15; ++k) {
    const SampleCadence::Cycle c =
        cadence.OnSample(k * kPeriodNs, kBackAtNs + (k - 10) * 1'000, false, true);
    EXPECT_EQ(c.missed_slots, k == 10 ? 5 : 0);
  }
  EXPECT_EQ(cadence.late_cycles(), 1);
  EXPECT_EQ(cadence.missed_slots(), 5);
}

TEST(SampleCadence, ASampleTheStageSentLateIsNoOverrunOfTheLoop) {
  SampleCadence cadence(kPeriodNs, 0);
  for (std::int64_t k = 0; k < 10; ++k)
    cadence.OnSample(k * kPeriodNs, k * kPeriodNs, false, false);
  // Sample 10 comes 3 periods late while the loop waits for it.
  const SampleCadence::Cycle c = cadence.OnSample(10 * kPeriodNs, 13 * kPeriodNs, false, false);
  EXPECT_EQ(c.late_ns, 3 * kPeriodNs);
  EXPECT_EQ(c.missed_slots, 0);
  EXPECT_EQ(cadence.late_cycles(), 0);
}

}  // namespace
}  // namespace bldc::rt::sample_clock_test
