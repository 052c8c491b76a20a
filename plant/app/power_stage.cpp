#include "power_stage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bldc::plant::app {
namespace {

bool AllFinite(const core::PhaseArray& u) noexcept {
  return std::all_of(u.begin(), u.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

PowerStage::PowerStage(const PlantAppOptions& options, TruthQueue* telemetry)
    : telemetry_(telemetry),
      plant_(MakePlantConfig(options)),
      period_s_(options.Period_s()),
      watchdog_ns_(options.Watchdog_ns()),
      trip_current_A_(options.trip_current_A),
      hold_periods_(options.hold_periods) {
  TakeSample();  // t = 0: the first sample of the first noise window (as in RunScenario)
}

bool PowerStage::Apply(const core::PhaseArray& u_V, bool enable, wire::DriveModeCode mode,
                       std::int64_t basis_period, std::int64_t now_ns) noexcept {
  // Switching off is always timely: only a set-point that drives the bridge can be stale.
  const std::int64_t age = sample_.period - basis_period;
  if (enable && (age < 0 || (hold_periods_ > 0 && age >= hold_periods_))) {
    ++counters_.stale_setpoints;  // not acted on, and no sign of a timely drive: the watchdog
    return false;                 // runs on
  }
  ++counters_.setpoints;
  last_setpoint_ns_ = now_ns;
  held_basis_ = basis_period;
  coasting_ = false;
  watchdog_armed_ = watchdog_ns_ > 0;
  tripped_ = false;
  if (mode != mode_) {
    mode_ = mode;
    restart_noise_ = true;  // before the sample that answers this set-point
  }
  if (!AllFinite(u_V)) {
    ++counters_.bad_setpoints;
    bad_setpoint_ = true;
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
    return true;
  }
  bad_setpoint_ = false;
  const bool on = enable && !over_current_ && !integrator_failed_;
  bridge_on_ = on;
  held_u_V_ = on ? u_V : core::PhaseArray{0.0, 0.0, 0.0};
  return true;
}

bool PowerStage::CheckWatchdog(std::int64_t now_ns) noexcept {
  if (!watchdog_armed_ || tripped_ || now_ns - last_setpoint_ns_ <= watchdog_ns_) return false;
  tripped_ = true;
  watchdog_unreported_ = true;
  ++counters_.watchdog_trips;
  held_u_V_ = {0.0, 0.0, 0.0};
  bridge_on_ = false;
  return true;
}

void PowerStage::ExcuseOwnStall(std::int64_t stall_ns) noexcept {
  if (watchdog_armed_ && !tripped_ && stall_ns > 0) last_setpoint_ns_ += stall_ns;
}

std::int64_t PowerStage::WatchdogDeadline_ns() const noexcept {
  if (!watchdog_armed_ || tripped_) return std::numeric_limits<std::int64_t>::max();
  return last_setpoint_ns_ + watchdog_ns_ + 1;
}

bool PowerStage::Step() noexcept {
  if (integrator_failed_) return false;
  // This Step covers the period after sample_.period: the held set-point's age is that minus
  // its basis (0 for the set-point computed from the newest sample).
  if (hold_periods_ > 0 && sample_.period - held_basis_ >= hold_periods_ && bridge_on_) {
    coasting_ = true;
    ++counters_.coast_events;
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
  }
  if (coasting_) ++counters_.coast_periods;
  if (telemetry_ != nullptr) {
    const core::MotorState x = plant_.TrueState();
    const TruthRecord r{sample_.period, plant_.Time_s(),       x.i_A, x.omega_rad_s, x.theta_rad,
                        held_u_V_,      plant_.LoadTorque_Nm()};
    if (!telemetry_->TryPush(r)) ++counters_.telemetry_drops;
  }
  // An open bridge opens the phases in the plant too: no current, the rotor coasts.
  if (plant_.bridge_enabled() != bridge_on_) plant_.SetBridgeEnabled(bridge_on_);
  const plant::Status st = plant_.Step(held_u_V_, period_s_);
  if (st != plant::Status::kOk) {
    integrator_failed_ = true;
    plant_status_ = st;
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
    return false;
  }
  if (restart_noise_) {
    plant_.RestartNoiseStatistics();
    restart_noise_ = false;
  }
  TakeSample();
  if (trip_current_A_ > 0.0 && !over_current_) {
    for (const double i : sample_.truth.i_A) {
      if (std::abs(i) > trip_current_A_) over_current_ = true;
    }
    if (over_current_) ++counters_.over_current_trips;
  }
  if (over_current_) {
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
  }
  sample_.period += 1;
  sample_.u_V = held_u_V_;  // what was applied over the period (zero once a trip opened it)
  sample_.bridge_on = bridge_on_;
  return true;
}

std::uint32_t PowerStage::StatusBits() const noexcept {
  std::uint32_t status = 0;
  if (tripped_ || watchdog_unreported_) status |= wire::kStatusWatchdogTripped;
  if (integrator_failed_) status |= wire::kStatusIntegratorFailed;
  if (bad_setpoint_) status |= wire::kStatusBadCommand;
  if (over_current_) status |= wire::kStatusOverCurrent;
  return status;
}

void PowerStage::Reset() noexcept {
  held_u_V_ = {0.0, 0.0, 0.0};
  bridge_on_ = false;
  watchdog_armed_ = false;
  tripped_ = false;
  over_current_ = false;
  held_basis_ = sample_.period;
  coasting_ = false;
}

void PowerStage::TakeSample() noexcept {
  const core::Measurement m = plant_.Sample();
  sample_.measured = m;
  sample_.truth = plant_.TrueState();
  sample_.tau_load_Nm = plant_.LoadTorque_Nm();
}

}  // namespace bldc::plant::app
