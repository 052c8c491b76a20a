#pragma once
/// The power stage's actuation delay as a line of set-points: what a period is driven by is the
/// set-point that was newest `delay_periods` periods earlier, as on hardware, where the voltage
/// computed from sample k is applied from the next PWM period on. Opening the bridge (the
/// drive's disable, a protection) is no set-point: it acts at once and empties the line.
/// Shared by bldc-plant's PowerStage and the in-process scenario, so that a delayed lockstep
/// run and an in-process run stay identical. Pure; noexcept, no allocation.

#include <array>
#include <cstddef>
#include <cstdint>

#include "bldc/core/phase_profiles.hpp"

namespace bldc::plant {

/// What drives the bridge over one period: zero voltage whenever it is open.
struct HeldSetpoint {
  core::PhaseArray u_V{0.0, 0.0, 0.0};
  bool bridge_on = false;
};

class SetpointDelayLine {
 public:
  /// The longest delay a line holds [periods].
  static constexpr std::int64_t kMaxDelayPeriods = 8;

  /// delay_periods in [0, kMaxDelayPeriods] (checked by the options' validators; clamped here).
  explicit SetpointDelayLine(std::int64_t delay_periods = 0) noexcept
      : delay_(static_cast<std::size_t>(
            delay_periods < 0
                ? 0
                : (delay_periods > kMaxDelayPeriods ? kMaxDelayPeriods : delay_periods))) {}

  std::int64_t delay_periods() const noexcept { return static_cast<std::int64_t>(delay_); }

  /// Once per stepped period: `newest` is the set-point held now; returns the one that drives
  /// this period (newest itself without delay; an open bridge while the line fills).
  HeldSetpoint Advance(const HeldSetpoint& newest) noexcept {
    if (delay_ == 0) return newest;
    const HeldSetpoint acting = line_[head_];
    line_[head_] = newest;
    head_ = (head_ + 1) % delay_;
    return acting;
  }

  /// The bridge opened: nothing queued may close it again.
  void Clear() noexcept {
    line_.fill(HeldSetpoint{});
    head_ = 0;
  }

 private:
  std::size_t delay_;
  std::size_t head_ = 0;
  std::array<HeldSetpoint, static_cast<std::size_t>(kMaxDelayPeriods)> line_{};
};

}  // namespace bldc::plant
