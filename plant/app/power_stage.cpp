#include "power_stage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace bldc::plant::app {
namespace {

bool AllFinite(const core::PhaseArray& u) noexcept {
  return std::all_of(u.begin(), u.end(), [](double v) { return std::isfinite(v); });
}

bldc_inv_guard_config GuardConfig(const PlantAppOptions& o) noexcept {
  bldc_inv_guard_config c{};
  c.hold_periods = static_cast<std::uint32_t>(
      std::clamp<std::int64_t>(o.hold_periods, 0, std::numeric_limits<std::uint32_t>::max()));
  c.watchdog_ns = o.Watchdog_ns();
  c.trip_current_A = o.trip_current_A;
  return c;
}

}  // namespace

PowerStage::PowerStage(const PlantAppOptions& options, TruthQueue* telemetry)
    : telemetry_(telemetry),
      plant_(MakePlantConfig(options)),
      period_s_(options.Period_s()),
      delay_(options.setpoint_delay_periods) {
  const bldc_inv_guard_config guard = GuardConfig(options);
  bldc_inv_guard_init(&guard_, &guard);
  TakeSample();  // t = 0: the first sample of the first noise window (as in RunScenario)
}

bool PowerStage::Apply(const core::PhaseArray& u_V, bool enable, wire::DriveModeCode mode,
                       std::int64_t basis_period, std::int64_t now_ns) noexcept {
  const bldc_inv_guard_verdict verdict =
      bldc_inv_guard_setpoint(&guard_, enable, sample_.period - basis_period, now_ns);
  if (verdict == BLDC_INV_GUARD_STALE) return false;
  if (mode != mode_) {
    mode_ = mode;
    restart_noise_ = true;  // before the sample that answers this set-point
  }
  if (!AllFinite(u_V)) {
    ++bad_setpoints_;
    bad_setpoint_ = true;
    OpenBridge();
    return true;
  }
  bad_setpoint_ = false;
  if (verdict != BLDC_INV_GUARD_CLOSE || integrator_failed_) {
    OpenBridge();  // at once, whatever the delay
    return true;
  }
  bridge_on_ = true;
  held_u_V_ = u_V;
  return true;
}

bool PowerStage::CheckWatchdog(std::int64_t now_ns) noexcept {
  if (!bldc_inv_guard_check_watchdog(&guard_, now_ns)) return false;
  OpenBridge();
  return true;
}

bool PowerStage::Step() noexcept {
  if (integrator_failed_) return false;
  // This Step covers the period after sample_.period, with the held set-point as old as it is
  // at that sample.
  if (bldc_inv_guard_check_lifetime(&guard_, bridge_on_)) OpenBridge();
  bldc_inv_guard_period(&guard_);
  acting_ = delay_.Advance(HeldSetpoint{held_u_V_, bridge_on_});
  if (telemetry_ != nullptr) {
    const core::MotorState x = plant_.TrueState();
    const TruthRecord r{sample_.period,         plant_.Time_s(),    x.i_A,
                        x.omega_rad_s,          x.theta_rad,        acting_.u_V,
                        plant_.LoadTorque_Nm(), plant_.TrueParams()};
    if (!telemetry_->TryPush(r)) ++telemetry_drops_;
  }
  // An open bridge opens the phases in the plant too: no current, the rotor coasts.
  if (plant_.bridge_enabled() != acting_.bridge_on) plant_.SetBridgeEnabled(acting_.bridge_on);
  const plant::Status st = plant_.Step(acting_.u_V, period_s_);
  if (st != plant::Status::kOk) {
    integrator_failed_ = true;
    plant_status_ = st;
    OpenBridge();
    return false;
  }
  if (restart_noise_) {
    plant_.RestartNoiseStatistics();
    restart_noise_ = false;
  }
  TakeSample();
  if (bldc_inv_guard_check_current_f64(&guard_, sample_.truth.i_A.data())) OpenBridge();
  sample_.period += 1;
  sample_.u_V = acting_.u_V;  // what was applied over the period (zero once a trip opened it)
  sample_.bridge_on = acting_.bridge_on;
  return true;
}

std::uint32_t PowerStage::StatusBits() const noexcept {
  std::uint32_t status = 0;
  if (bldc_inv_guard_watchdog_bit(&guard_)) status |= wire::kStatusWatchdogTripped;
  if (integrator_failed_) status |= wire::kStatusIntegratorFailed;
  if (bad_setpoint_) status |= wire::kStatusBadCommand;
  if (bldc_inv_guard_over_current(&guard_)) status |= wire::kStatusOverCurrent;
  return status;
}

StageCounters PowerStage::Counters() const noexcept {
  const bldc_inv_guard_counters& g = *bldc_inv_guard_get_counters(&guard_);
  StageCounters c{};
  c.setpoints = g.setpoints;
  c.bad_setpoints = bad_setpoints_;
  c.watchdog_trips = g.watchdog_trips;
  c.over_current_trips = g.over_current_trips;
  c.telemetry_drops = telemetry_drops_;
  c.coast_events = g.coast_events;
  c.coast_periods = g.coast_periods;
  c.stale_setpoints = g.stale_setpoints;
  return c;
}

void PowerStage::Reset() noexcept {
  OpenBridge();
  bldc_inv_guard_reset(&guard_);
}

void PowerStage::OpenBridge() noexcept {
  held_u_V_ = {0.0, 0.0, 0.0};
  bridge_on_ = false;
  delay_.Clear();
  acting_ = HeldSetpoint{};
}

void PowerStage::TakeSample() noexcept {
  const core::Measurement m = plant_.Sample();
  sample_.measured = m;
  sample_.truth = plant_.TrueState();
  sample_.tau_load_Nm = plant_.LoadTorque_Nm();
}

}  // namespace bldc::plant::app
