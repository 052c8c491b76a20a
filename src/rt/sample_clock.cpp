#include "bldc/rt/sample_clock.hpp"

#include <algorithm>
#include <limits>

#include "bldc/core/check.hpp"

namespace bldc::rt {

SampleClock::SampleClock(std::int64_t period_ns, std::int64_t block_samples) noexcept
    : period_ns_(period_ns), block_samples_(block_samples) {
  BLDC_CHECK(period_ns > 0, "SampleClock needs a positive period");
  BLDC_CHECK(block_samples > 0, "SampleClock needs a positive block length");
}

void SampleClock::StartFloor(std::int64_t offset_ns) noexcept {
  have_floor_ = true;
  full_block_seen_ = false;
  floor_ns_ = block_min_ns_ = offset_ns;
  block_count_ = 0;
  slip_count_ = 0;
}

std::int64_t SampleClock::Observe(std::int64_t stage_ns, std::int64_t cycle_ns,
                                  bool rebase) noexcept {
  const std::int64_t offset_ns = cycle_ns - stage_ns;
  if (rebase || !have_floor_) StartFloor(offset_ns);
  block_min_ns_ = std::min(block_min_ns_, offset_ns);
  // Until a whole block was seen, the floor is the smallest offset so far.
  if (!full_block_seen_) floor_ns_ = std::min(floor_ns_, offset_ns);
  std::int64_t late_ns = std::max<std::int64_t>(0, offset_ns - floor_ns_);
  if (late_ns < period_ns_) {
    slip_count_ = 0;
  } else {
    slip_min_ns_ = slip_count_ == 0 ? offset_ns : std::min(slip_min_ns_, offset_ns);
    if (++slip_count_ >= kSlipSamples) {  // the stage's clock slipped: a new floor from here
      StartFloor(slip_min_ns_);
      late_ns = offset_ns - floor_ns_;
    }
  }
  late_periods_ = late_ns / period_ns_;
  newest_stage_ns_ = stage_ns;
  if (++block_count_ >= block_samples_) {  // this block's floor serves the next one
    floor_ns_ = block_min_ns_;
    full_block_seen_ = true;
    block_min_ns_ = std::numeric_limits<std::int64_t>::max();
    block_count_ = 0;
  }
  return late_ns;
}

std::int64_t SampleClock::NextDue_ns() const noexcept {
  return have_floor_ ? newest_stage_ns_ + period_ns_ + floor_ns_ : 0;
}

SampleCadence::SampleCadence(std::int64_t period_ns, std::int64_t start_ns) noexcept
    : clock_(period_ns),
      period_ns_(period_ns),
      deadline_ns_(start_ns + period_ns + period_ns / 2) {}

SampleCadence::Cycle SampleCadence::Count(Cycle c) noexcept {
  if (c.missed_slots > 0) {
    ++late_cycles_;
    missed_slots_ += c.missed_slots;
  }
  return c;
}

SampleCadence::Cycle SampleCadence::OnSample(std::int64_t stage_ns, std::int64_t cycle_ns,
                                             bool rebase, bool waiting_at_read) noexcept {
  Cycle c;
  c.late_ns = clock_.Observe(stage_ns, cycle_ns, rebase);
  const std::int64_t behind = clock_.late_periods();
  if (waiting_at_read) c.missed_slots = std::max<std::int64_t>(0, behind - behind_periods_);
  behind_periods_ = behind;
  // The next sample is due a period after this one was taken (never earlier: NextDue_ns is at
  // most that), waited for half a period more. Not from the floor: an emulator's clock slips a
  // period whenever it oversleeps one, and the floor follows that only a block later.
  deadline_ns_ = cycle_ns + period_ns_ + period_ns_ / 2;
  return Count(c);
}

SampleCadence::Cycle SampleCadence::OnSilence(std::int64_t now_ns) noexcept {
  Cycle c;
  c.late_ns = std::max<std::int64_t>(0, now_ns - deadline_ns_);
  deadline_ns_ += period_ns_;
  if (deadline_ns_ <= now_ns) {  // woke a period or more late: skip to the next future slot
    c.missed_slots = (now_ns - deadline_ns_) / period_ns_ + 1;
    deadline_ns_ += c.missed_slots * period_ns_;
  }
  return Count(c);
}

}  // namespace bldc::rt
