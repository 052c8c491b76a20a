#include <gtest/gtest.h>

#include "bldc/rt/periodic_timer.hpp"

namespace bldc::rt {
namespace {

constexpr std::int64_t kPeriodNs = 100'000;
constexpr std::int64_t kDeadlineNs = 5'000'000;

TEST(PlanNextSlot, KeepsAFutureDeadline) {
  const SlotPlan plan = PlanNextSlot(kDeadlineNs, kDeadlineNs - 30'000, kPeriodNs);
  EXPECT_EQ(plan.deadline_ns, kDeadlineNs);
  EXPECT_EQ(plan.missed_slots, 0);
}

TEST(PlanNextSlot, RunsAtOnceWhenLateByLessThanAPeriod) {
  const SlotPlan plan = PlanNextSlot(kDeadlineNs, kDeadlineNs + kPeriodNs - 1, kPeriodNs);
  EXPECT_EQ(plan.deadline_ns, kDeadlineNs);
  EXPECT_EQ(plan.missed_slots, 0);
}

TEST(PlanNextSlot, SkipsToTheFirstFutureSlotWhenLateByExactlyOnePeriod) {
  const SlotPlan plan = PlanNextSlot(kDeadlineNs, kDeadlineNs + kPeriodNs, kPeriodNs);
  EXPECT_EQ(plan.missed_slots, 2);  // the deadline and the slot that is "now"
  EXPECT_EQ(plan.deadline_ns, kDeadlineNs + 2 * kPeriodNs);
}

TEST(PlanNextSlot, SkipsEveryPastSlotAfterALongOverrunAndStaysOnTheGrid) {
  const std::int64_t now_ns = kDeadlineNs + 2 * kPeriodNs + kPeriodNs / 2;  // 2.5 periods late
  const SlotPlan plan = PlanNextSlot(kDeadlineNs, now_ns, kPeriodNs);
  EXPECT_EQ(plan.missed_slots, 3);
  EXPECT_EQ(plan.deadline_ns, kDeadlineNs + 3 * kPeriodNs);
  EXPECT_GT(plan.deadline_ns, now_ns);
  EXPECT_LE(plan.deadline_ns - now_ns, kPeriodNs);
  EXPECT_EQ((plan.deadline_ns - kDeadlineNs) % kPeriodNs, 0);
}

}  // namespace
}  // namespace bldc::rt
