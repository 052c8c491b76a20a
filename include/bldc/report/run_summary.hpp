#pragma once
/// The summary of one run of the paper's experiment — identification, tracking errors, peaks,
/// loop timing, faults — built the same way by the in-process simulation (bldc-sim) and by the
/// drive server (bldc-drive), so the two can be compared number for number.

#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bldc/core/identified_params.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/core/winding_temperature.hpp"

namespace bldc::report {

/// Speed tracking error over the control-time window [from_s, to_s). A window without a
/// sample (the run ended or faulted before it) was not reached: its errors mean nothing and
/// are reported as such (null in the JSON, "—" in the table), never as 0.
struct TrackingWindow {
  double from_s = 0.0;
  double to_s = 0.0;
  double rms_rad_s = 0.0;      ///< meaningful only when reached()
  double max_abs_rad_s = 0.0;  ///< meaningful only when reached()
  std::int64_t samples = 0;
  bool reached() const noexcept { return samples > 0; }
};

/// The paper's windows in control time: [0.15, 0.25), [0.40, 0.50), [0.60, 1.0).
std::vector<TrackingWindow> PaperTrackingWindows();

/// Accumulates tracking errors and peaks sample by sample. Not real-time (the windows are a
/// vector); the drive feeds it from its publisher thread.
class SummaryAccumulator {
 public:
  SummaryAccumulator();
  /// One sample. control: the drive was in CONTROL; stage_time_s: control time; omega_rad_s,
  /// i_A: the true values when known (else measured); u_V: the commanded voltages.
  void Add(bool control, double stage_time_s, double omega_rad_s, double omega_ref_rad_s,
           const core::PhaseArray& u_V, const core::PhaseArray& i_A);
  std::vector<TrackingWindow> Windows() const;
  double peak_abs_u_V() const { return peak_u_V_; }
  double peak_abs_i_A() const { return peak_i_A_; }
  double peak_abs_i_control_A() const { return peak_i_control_A_; }
  std::int64_t samples() const { return samples_; }

 private:
  std::vector<TrackingWindow> windows_;
  std::vector<double> sum_sq_;
  double peak_u_V_ = 0.0, peak_i_A_ = 0.0, peak_i_control_A_ = 0.0;
  std::int64_t samples_ = 0;
};

struct Percentiles {
  double p50 = 0.0, p99 = 0.0, p999 = 0.0, max = 0.0;
};

struct LoopTiming {
  double period_us = 0.0;
  std::string timing;  ///< "in-process", "lockstep" or "realtime"
  std::int64_t cycles = 0;
  std::int64_t overruns = 0;      ///< real time: cycles that fell behind the sample clock
  std::int64_t missed_slots = 0;  ///< the periods they fell behind by
  /// Real time: each cycle's start after its sample was due on the power stage's clock (the
  /// loop's phase error), or after its deadline when no sample came.
  Percentiles wake_latency_us{};
  Percentiles compute_us{};
  std::int64_t telemetry_dropped = 0;
  std::int64_t samples_published = 0;  ///< drive samples put into BLDC_DRIVE_SAMPLES batches
};

/// The drive's link to its power stage at the end of the run (LinkHealth).
struct LinkSummary {
  std::string driver;  ///< "emulator" or "can"
  std::int64_t commands_sent = 0;
  std::int64_t samples_received = 0;
  std::int64_t timeouts = 0;
  std::int64_t protocol_errors = 0;
  std::int64_t e2e_failures = 0;
  std::int64_t frames_lost = 0;
  std::int64_t coasted_samples = 0;  ///< the power stage coasted a late set-point's period
  /// Host stalls the emulator absorbed (held its time over), their total and longest [ms].
  std::int64_t stalls_absorbed = 0;
  double stall_held_total_ms = 0.0;
  double stall_held_max_ms = 0.0;
  double round_trip_mean_us = 0.0;
  double round_trip_max_us = 0.0;
};

/// What arrived on the drive's command channel (LCM) over the run.
struct CommandSummary {
  std::int64_t received = 0;
  std::int64_t undecodable = 0;  ///< not a drive_command_t: counted and dropped
};

struct FaultRecord {
  std::string name;
  std::string reason;
  double value = 0.0;
  double t_s = 0.0;
};

struct RunSummary {
  std::string mode;                              ///< "in-process", "emulator", "can"
  std::optional<core::MotorParams> true_params;  ///< when the emulator provides them
  core::IdentifiedParams estimate{};
  /// The algebraic estimate control started on, when a refined one replaced it (estimate).
  std::optional<core::MotorParams> algebraic;
  double identification_s = 0.0;
  std::vector<TrackingWindow> tracking;
  bool tracking_on_true_speed = false;
  double peak_abs_u_V = 0.0;
  double peak_abs_i_A = 0.0;
  double peak_abs_i_control_A = 0.0;
  LoopTiming loop{};
  LinkSummary link{};
  CommandSummary commands{};
  std::vector<FaultRecord> faults;
  /// The winding's temperature from the estimate of Rs at the end of the run.
  core::WindingTemperatureEstimate winding{};
};

/// Fills the tracking and peak fields from an accumulator.
void TakeTracking(const SummaryAccumulator& acc, RunSummary& summary);

/// The JSON of the issue: identification.{true,estimated}{Rs_Ohm,L_H,ep_Nm_A,J_kgm2},
/// tracking[{from_s,to_s,rms_rad_s,max_abs_rad_s,samples}] (the errors null when not reached),
/// peaks{abs_u_V,abs_i_A},
/// loop{period_us,cycles,overruns,wake_latency_us{p50,p99,p999,max},compute_us{p50,p99,max}},
/// link{driver,commands_sent,samples_received,timeouts,protocol_errors,e2e_failures,
/// frames_lost,coasted_samples,stalls_absorbed,stall_held_total_ms,stall_held_max_ms,
/// round_trip_mean_us,round_trip_max_us},
/// commands{received,undecodable}, faults[],
/// winding{valid,Rs_Ohm,reference_Rs_Ohm,rise_K,temperature_C,sigma_K,current_limit_factor,
/// over_temperature}.
nlohmann::json ToJson(const RunSummary& summary);

/// Relative errors estimate/truth − 1 in the order Rs, L, ep, J.
std::array<double, 4> RelativeErrors(const core::MotorParams& estimate,
                                     const core::MotorParams& truth);

/// The human-readable table (true vs identified, tracking windows, peaks, loop).
std::string FormatSummaryTable(const RunSummary& summary);

}  // namespace bldc::report
