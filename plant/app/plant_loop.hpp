#pragma once
/// bldc-plant's one server loop, whatever carries the frames: the PowerStage stepped in lockstep
/// (one period per set-point, as fast as the drive answers) or in real time (a PeriodicTimer at
/// the period, the held voltage between set-points), the run's end (stop signal, --max-periods,
/// integrator failure) and its summary. A PlantTransport — the emulator socket (EmulatorServer)
/// or the virtual CAN inverter (CanInverterServer) — moves the frames and decides what a frame
/// means; what the power stage does with it lives in PowerStage.
///
/// Lockstep: until stopped, the loop hands the transport one wait, bounded by the stop poll, the
/// stage's watchdog deadline and the transport's own (NextDeadline_ns); a set-point the
/// transport applies is answered through StepAndReport: one period, then the sample.
///
/// Real time: StartRealtime once, then per period: TakeCommands (the newest set-point wins),
/// HoldTime (a held period ends there), the watchdog check, Housekeeping, one period stepped
/// and reported without blocking.
///
/// Threading: Run() on the thread that becomes the plant loop; neither the loop nor a
/// transport's hooks allocate, log or throw once it runs (telemetry leaves through the
/// TruthQueue).

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "bldc/plant/motor_plant.hpp"
#include "bldc/rt/clock.hpp"
#include "bldc/rt/periodic_timer.hpp"
#include "plant_app_options.hpp"
#include "power_stage.hpp"
#include "truth_publisher.hpp"

namespace bldc::plant::app {

/// What a run of the loop did, for the exit summary (the transport adds its own counters).
struct PlantLoopSummary {
  std::int64_t periods = 0;  ///< periods stepped
  std::uint64_t watchdog_trips = 0;
  std::uint64_t over_current_trips = 0;
  std::uint64_t telemetry_drops = 0;  ///< TruthQueue full
  std::uint64_t coast_events = 0;     ///< set-points that outlived --hold-periods (bridge coasted)
  std::uint64_t coast_periods = 0;    ///< periods coasted for that
  std::uint64_t stale_setpoints = 0;  ///< refused: older than --hold-periods
  std::uint64_t bad_commands = 0;     ///< non-finite voltages (zero held instead)
  std::int64_t overruns = 0;          ///< real time: periods that started ≥ 1 period late
  std::int64_t max_wake_latency_ns = 0;  ///< real time: worst timer wake-up latency
  Status plant_status = Status::kOk;     ///< the integrator failure, if any
  const char* exit_reason = "running";   ///< a literal: set on the loop, so no std::string
  int exit_code = 0;
};

/// What the loop asks of a transport. The loop calls these on its own thread only; none may
/// block beyond the deadline it is given, allocate, log or throw.
class PlantTransport {
 public:
  virtual ~PlantTransport() = default;

  /// Lockstep: waits for the drive until deadline_ns at most (now_ns: when the loop computed
  /// it) and acts on what arrived; a set-point is applied to the stage and answered with
  /// PlantLoop::StepAndReport(wait = true).
  virtual void ServeLockstep(std::int64_t now_ns, std::int64_t deadline_ns) noexcept = 0;
  /// Lockstep: the transport's own next deadline (e.g. a heartbeat) [ns]; INT64_MAX: none.
  virtual std::int64_t NextDeadline_ns() const noexcept {
    return std::numeric_limits<std::int64_t>::max();
  }
  /// Real time, before the first period (e.g. wait for a drive). False ends the run.
  virtual bool StartRealtime() noexcept { return true; }
  /// Real time, at the start of each period: takes what arrived by woke_ns and applies the
  /// newest set-point to the stage.
  virtual void TakeCommands(std::int64_t woke_ns) noexcept = 0;
  /// Real time, after TakeCommands at now_ns, for the period woken by `wake`: true holds the
  /// simulated time over this period (nothing stepped, reported or watched: an absorbed host
  /// stall, emulator_protocol.hpp). By default never: the CAN inverter's nets act as on a bench.
  virtual bool HoldTime(std::int64_t /*now_ns*/, const rt::WakeInfo& /*wake*/) noexcept {
    return false;
  }
  /// After each watchdog check at now_ns (watchdog_tripped: it tripped just now).
  virtual void Housekeeping(std::int64_t /*now_ns*/, bool /*watchdog_tripped*/) noexcept {}
  /// Sends the stage's newest sample to the drive: blocking (bounded) when wait, else not.
  /// service_start_ns: when the period's work began (the command's arrival, or the wake-up).
  virtual void Report(std::int64_t service_start_ns, bool wait) noexcept = 0;
  /// A transport that runs the inverter's protections itself (the CAN inverter's firmware
  /// library) puts its counters of them into s; by default they are the stage's.
  virtual void FillProtectionCounters(PlantLoopSummary& /*s*/) const noexcept {}
};

class PlantLoop {
 public:
  /// Longest single wait, so SIGINT / SIGTERM is noticed promptly [ns].
  static constexpr std::int64_t kStopPollNs = 50 * rt::kNsPerMs;

  /// Builds the PowerStage from the options. Throws std::invalid_argument for a bad plant
  /// configuration. telemetry may be null (no LCM); it must outlive the loop.
  PlantLoop(const PlantAppOptions& options, TruthQueue* telemetry);

  /// Applies --cpu / --priority to the calling thread (with --require-rt a refusal ends the
  /// run with 1), then runs lockstep or real time (--timing) over transport until a stop
  /// signal (rt::StopRequested), Finish, --max-periods or an integrator failure. Fills the
  /// summary and returns the exit code.
  int Run(PlantTransport& transport);

  /// Steps one period, has transport report the sample, then ends the run on an integrator
  /// failure (exit 1; returns false) or at --max-periods (exit 0).
  bool StepAndReport(PlantTransport& transport, std::int64_t service_start_ns, bool wait) noexcept;
  /// Ends the run (the loop stops at its next check); reason must be a string literal.
  void Finish(const char* reason, int exit_code) noexcept;
  bool done() const noexcept { return done_; }

  PowerStage& Stage() noexcept { return stage_; }
  const PowerStage& Stage() const noexcept { return stage_; }
  const PlantAppOptions& Options() const noexcept { return options_; }
  const PlantLoopSummary& Summary() const noexcept { return summary_; }

  /// The exit line for stderr: "bldc-plant: exit (reason): N periods, t = T s, rotor at w = W
  /// rad/s theta = TH rad, " (the true state of the newest sample), then link
  /// (the transport's counters, ending in ", "), then coasts, stale set-points, overruns and
  /// the worst wake latency.
  std::string SummaryLine(std::string_view link) const;

 private:
  void RunLockstep(PlantTransport& transport) noexcept;
  void RunRealtime(PlantTransport& transport) noexcept;

  PlantAppOptions options_;
  PowerStage stage_;
  bool done_ = false;
  PlantLoopSummary summary_{};
};

}  // namespace bldc::plant::app
