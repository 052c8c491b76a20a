#include "bldc/rt/periodic_timer.hpp"

#include "bldc/core/check.hpp"
#include "bldc/rt/clock.hpp"

namespace bldc::rt {

SlotPlan PlanNextSlot(std::int64_t deadline_ns, std::int64_t now_ns,
                      std::int64_t period_ns) noexcept {
  const std::int64_t late_ns = now_ns - deadline_ns;
  if (late_ns < period_ns) return {deadline_ns, 0};
  // Slots deadline + k·period for k = 0 .. late/period are not in the future: skip them all.
  const std::int64_t missed = late_ns / period_ns + 1;
  return {deadline_ns + missed * period_ns, missed};
}

PeriodicTimer::PeriodicTimer(std::int64_t period_ns) noexcept : period_ns_(period_ns) {
  BLDC_CHECK(period_ns > 0, "PeriodicTimer needs a positive period");
}

void PeriodicTimer::Start(std::int64_t first_deadline_ns) noexcept {
  next_deadline_ns_ = first_deadline_ns;
  overruns_ = 0;
  missed_slots_ = 0;
  started_ = true;
}

WakeInfo PeriodicTimer::WaitNext() noexcept {
  if (!started_) Start(MonotonicNowNs() + period_ns_);
  const SlotPlan plan = PlanNextSlot(next_deadline_ns_, MonotonicNowNs(), period_ns_);
  if (plan.missed_slots > 0) {
    ++overruns_;
    missed_slots_ += plan.missed_slots;
  }
  SleepUntilNs(plan.deadline_ns);
  WakeInfo info;
  info.deadline_ns = plan.deadline_ns;
  info.woke_ns = MonotonicNowNs();
  info.latency_ns = info.woke_ns - plan.deadline_ns;
  info.missed_slots = plan.missed_slots;
  next_deadline_ns_ = plan.deadline_ns + period_ns_;
  return info;
}

}  // namespace bldc::rt
