#pragma once
/// The emulated power stage behind both of bldc-plant's transports (the emulator socket and a
/// CAN bus): the SUNDIALS plant, the voltage held over each period, the bridge, and the
/// inverter's own protections — a command watchdog, an over-current trip that latches, and
/// zero voltage for a non-finite set-point — plus the SNR window restart on a change of the
/// drive's mode. The transports only move frames; what the "inverter" does lives here once.
///
/// Noise statistics: a set-point whose mode differs from the previous one restarts the SNR
/// window (plant::NoiseModel) before the sample that answers it, so a stage's first command
/// (computed from the stage's first sample) starts the window with the stage's second sample,
/// exactly as src/sim/scenario.cpp's RunScenario does: same seed, same samples.
///
/// Watchdog (wall clock): once a set-point has arrived, none for watchdog_ms holds zero
/// voltage with the bridge off and reports kStatusWatchdogTripped until a set-point arrives
/// again (the first report after that still carries the bit, so a lockstep drive learns of it).
///
/// Set-point lifetime (periods): every set-point names its basis, the period of the sample it
/// was computed from. It may drive the bridge over the hold_periods periods that follow that
/// sample and no longer: one that arrives older than that is refused (stale_setpoints: a
/// drive that stalled between its read and its write would apply a voltage computed for a
/// rotor angle long gone — 182 V across a winding whose back-EMF had moved on ran 8 A per
/// period in the soak), and one that is not renewed in time opens the bridge — the phases
/// float, no current, the rotor coasts — until the next usable set-point closes it again.
/// Neither is latched nor a status bit: a late drive in real time, counted (coast_events,
/// coast_periods, stale_setpoints). A coasted period is reported as zero volts with the bridge
/// off, as for any open bridge.
///
/// Threading: the plant-loop thread only; nothing here allocates, logs or throws after
/// construction. Telemetry leaves through the TruthQueue.

#include <cstdint>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/plant/motor_plant.hpp"
#include "bldc/wire/power_stage_codes.hpp"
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
  std::int64_t WatchdogDeadline_ns() const noexcept;
  /// The emulator itself was descheduled for `stall_ns` (its time held over it): the command
  /// watchdog does not count that time against the drive. Only the stall absorbing calls it.
  void ExcuseOwnStall(std::int64_t stall_ns) noexcept;
  /// Steps one period with the held voltage and samples. False when the integrator failed:
  /// zero is held from then on and Latest() keeps the last good sample.
  bool Step() noexcept;

  /// kStatus* bits for the next report; Reported() once a report carrying them was sent.
  std::uint32_t StatusBits() const noexcept;
  void Reported() noexcept { watchdog_unreported_ = false; }
  /// The drive is gone or asked for a reset: zero voltage, bridge off, watchdog disarmed,
  /// the over-current latch cleared.
  void Reset() noexcept;
  /// Clears the over-current latch only (a CAN inverter's fault reset: a disabled Command).
  void ClearLatchedFaults() noexcept { over_current_ = false; }

  const StageSample& Latest() const noexcept { return sample_; }
  bool failed() const noexcept { return integrator_failed_; }
  plant::Status plant_status() const noexcept { return plant_status_; }
  const StageCounters& Counters() const noexcept { return counters_; }
  const MotorPlant& Plant() const noexcept { return plant_; }
  double Period_s() const noexcept { return period_s_; }

 private:
  void TakeSample() noexcept;

  TruthQueue* telemetry_;
  MotorPlant plant_;
  double period_s_;
  std::int64_t watchdog_ns_;
  double trip_current_A_;
  std::int64_t hold_periods_;  // 0: a set-point is held until the next

  core::PhaseArray held_u_V_{0.0, 0.0, 0.0};  // applied over the coming period
  bool bridge_on_ = false;
  std::int64_t last_setpoint_ns_ = 0;
  bool watchdog_armed_ = false;
  bool tripped_ = false;
  bool watchdog_unreported_ = false;
  bool over_current_ = false;
  bool bad_setpoint_ = false;
  bool integrator_failed_ = false;
  std::int64_t held_basis_ = 0;  // basis period of the held set-point
  bool coasting_ = false;
  plant::Status plant_status_ = plant::Status::kOk;
  wire::DriveModeCode mode_ = wire::DriveModeCode::kIdle;  // of the last set-point
  bool restart_noise_ = false;
  StageSample sample_{};
  StageCounters counters_{};
};

}  // namespace bldc::plant::app
