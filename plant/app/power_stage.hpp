#pragma once
/// The emulated power stage behind both of bldc-plant's transports (the emulator socket and a
/// CAN bus): the SUNDIALS plant, the voltage held over each period, the bridge, zero voltage for
/// a non-finite set-point, and the SNR window restart on a change of the drive's mode. The
/// inverter's protections — the set-point lifetime, the command watchdog, the latched
/// over-current trip — are the firmware library's guard (firmware/inverter, bldc_inv/guard.h),
/// the one implementation of them, fed here with the stage's periods, the wall clock in ns and
/// the plant's true currents. The CAN inverter runs its own guard inside the library (on the
/// measured currents) and builds the stage with these protections off (CanInverterServer).
///
/// Noise statistics: a set-point whose mode differs from the previous one restarts the SNR
/// window (plant::NoiseModel) before the sample that answers it, so a stage's first command
/// (computed from the stage's first sample) starts the window with the stage's second sample,
/// exactly as src/sim/scenario.cpp's RunScenario does: same seed, same samples.
///
/// Watchdog (wall clock, ns): once a set-point has arrived, none for watchdog_ms holds zero
/// voltage with the bridge off and reports kStatusWatchdogTripped until a set-point arrives
/// again (the first report after that still carries the bit, so a lockstep drive learns of it).
///
/// Set-point lifetime (periods): every set-point names its basis, the period of the sample it
/// was computed from; its age is the newest sample's period minus that. It may drive the bridge
/// over the hold_periods periods that follow that sample and no longer: one that arrives older
/// (or from a period not sampled yet) is refused, one not renewed in time opens the bridge —
/// the phases float, no current, the rotor coasts — until the next usable set-point. Neither
/// latches nor sets a status bit (a late drive in real time), both are counted. A coasted
/// period is reported as zero volts with the bridge off, as for any open bridge.
///
/// Over-current: the plant's true phase currents after each period; the latch holds until
/// Reset (a new connection).
///
/// Actuation delay (setpoint_delay_periods, plant::SetpointDelayLine): a set-point drives the
/// bridge from that many periods after the one it would drive without delay, as a hardware
/// inverter applies the voltage computed from sample k from the next PWM period on; in
/// lockstep (one period per set-point) the delay is exactly that. Opening the bridge — the
/// drive's disable, a coast, a watchdog or over-current trip, a bad set-point — acts at once.
/// The guard judges the newest set-point; the Sample reports what drove the period.
///
/// Threading: the plant-loop thread only; nothing here allocates, logs or throws after
/// construction. Telemetry leaves through the TruthQueue.

#include <cstdint>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/plant/motor_plant.hpp"
#include "bldc/plant/setpoint_delay.hpp"
#include "bldc/wire/power_stage_codes.hpp"
#include "bldc_inv/guard.h"
#include "plant_app_options.hpp"
#include "truth_publisher.hpp"

namespace bldc::plant::app {

/// The newest sample and what was held over the period ending at it.
struct StageSample {
  std::int64_t period = 0;  ///< periods stepped before this sample (0: the sample at t = 0)
  core::Measurement measured{};
  core::MotorState truth{};
  double tau_load_Nm = 0.0;
  core::PhaseArray u_V{0.0, 0.0, 0.0};  ///< voltage applied over the period ending here [V]
  bool bridge_on = false;               ///< the bridge at the end of that period
};

/// What the stage publishes: its own counters and the guard's.
struct StageCounters {
  std::uint64_t setpoints = 0;      ///< set-points applied
  std::uint64_t bad_setpoints = 0;  ///< non-finite voltages (zero held instead)
  std::uint64_t watchdog_trips = 0;
  std::uint64_t over_current_trips = 0;
  std::uint64_t telemetry_drops = 0;  ///< TruthQueue full
  std::uint64_t coast_events = 0;     ///< set-points that outlived hold_periods
  std::uint64_t coast_periods = 0;    ///< periods stepped with the bridge open for that
  std::uint64_t stale_setpoints = 0;  ///< refused: older than hold_periods, or from the future
};

class PowerStage {
 public:
  /// Builds the plant from the options and takes the sample at t = 0. Throws
  /// std::invalid_argument for a bad plant configuration. telemetry may be null.
  PowerStage(const PlantAppOptions& options, TruthQueue* telemetry);

  /// A set-point from the drive, received at now_ns and computed from the sample of period
  /// basis_period: held from now until the next one or the end of its lifetime (zero while the
  /// bridge is off: enable false, an over-current latch, or non-finite voltages). False when
  /// refused as stale (older than its lifetime, or from a period not sampled yet).
  bool Apply(const core::PhaseArray& u_V, bool enable, wire::DriveModeCode mode,
             std::int64_t basis_period, std::int64_t now_ns) noexcept;
  /// Trips the watchdog after watchdog_ms without a set-point. True when it tripped now.
  bool CheckWatchdog(std::int64_t now_ns) noexcept;
  /// When the watchdog trips if no set-point arrives (INT64_MAX when not armed) [ns].
  std::int64_t WatchdogDeadline_ns() const noexcept {
    return bldc_inv_guard_watchdog_deadline_ns(&guard_);
  }
  /// The emulator itself was descheduled for `stall_ns` (its time held over it): the command
  /// watchdog does not count that time against the drive. Only the stall absorbing calls it.
  void ExcuseOwnStall(std::int64_t stall_ns) noexcept {
    bldc_inv_guard_excuse_ns(&guard_, stall_ns);
  }
  /// Steps one period with the held voltage and samples. False when the integrator failed:
  /// zero is held from then on and Latest() keeps the last good sample.
  bool Step() noexcept;

  /// kStatus* bits for the next report; Reported() once a report carrying them was sent.
  std::uint32_t StatusBits() const noexcept;
  void Reported() noexcept { bldc_inv_guard_reported(&guard_); }
  /// The drive is gone or asked for a reset: zero voltage, bridge off, watchdog disarmed,
  /// the over-current latch cleared.
  void Reset() noexcept;

  const StageSample& Latest() const noexcept { return sample_; }
  bool failed() const noexcept { return integrator_failed_; }
  plant::Status plant_status() const noexcept { return plant_status_; }
  StageCounters Counters() const noexcept;
  const MotorPlant& Plant() const noexcept { return plant_; }
  double Period_s() const noexcept { return period_s_; }

 private:
  void TakeSample() noexcept;

  /// Opens the bridge: zero held from now on.
  void OpenBridge() noexcept;

  TruthQueue* telemetry_;
  MotorPlant plant_;
  double period_s_;

  core::PhaseArray held_u_V_{0.0, 0.0, 0.0};  // the newest set-point (zero: bridge open)
  bool bridge_on_ = false;
  SetpointDelayLine delay_;  // the newest set-point → the one that drives the period
  HeldSetpoint acting_{};    // what drove the period ending at the newest sample
  bool bad_setpoint_ = false;
  bool integrator_failed_ = false;
  plant::Status plant_status_ = plant::Status::kOk;
  wire::DriveModeCode mode_ = wire::DriveModeCode::kIdle;  // of the last set-point
  bool restart_noise_ = false;
  StageSample sample_{};
  bldc_inv_guard guard_{};  // the set-point lifetime, the watchdog, the over-current latch
  std::uint64_t bad_setpoints_ = 0;
  std::uint64_t telemetry_drops_ = 0;
};

}  // namespace bldc::plant::app
