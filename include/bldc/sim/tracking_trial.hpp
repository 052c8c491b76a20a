#pragma once
/// One seed of the tracking benchmark (bldc-track-bench, scripts/bench track): a motor that
/// changes while the drive controls it. The drive identifies the paper's motor (50 ms, as the
/// paper) and then follows the paper's reference, started over every second, for five seconds
/// while the plant's parameters change (TrackingTimeline). The seed runs four times, each with
/// the same identification: the cascade following the on-line estimator, the same without its
/// excitation, on the estimate frozen after the identification, and given the plant's true
/// parameters at every sample. Each run is scored against the plant's truth as it goes
/// (ScenarioConfig::on_sample; no trace is kept).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "bldc/core/motor_params.hpp"
#include "bldc/core/output_error_fit.hpp"
#include "bldc/core/parameter_schedule.hpp"
#include "bldc/report/run_summary.hpp"

namespace bldc::sim {

/// What changes when, in control time [s]: 0 is control's first sample, the plant's time is
/// this plus the identification's length. The reference is the paper's (300 rad/s over
/// [0, 0.25), 100 rad/s over [0.25, 0.5), the sine from 0.5 on), started over every repeat_s.
struct TrackingTimeline {
  double control_s = 5.0;
  double repeat_s = 1.0;
  /// Scoring starts here: the refined estimate is in use (taken 40 ms into control, blended in
  /// over 5 ms) and the cascade follows the reference.
  double score_from_s = 0.05;
  /// Rs ramps from ×1 to ×rs_factor over [rs_ramp_start_s, rs_ramp_start_s + rs_ramp_s] (the
  /// copper heating by 75 K) and holds; scored before the ramp and from rs_settle_s after its
  /// start on.
  double rs_ramp_start_s = 1.0;
  double rs_ramp_s = 1.0;
  double rs_factor = 1.3;
  double rs_settle_s = 0.2;
  /// J steps to j_factor[k] × its nominal value at j_step_s[k]: +50 % at constant speed
  /// (100 rad/s), back to nominal in the sine (the payload set down: a second +50 % on top
  /// would leave the on-line estimator's plausible range, 1.8× the value control started on),
  /// +50 % again in the sine. Scored before the first step and from j_settle_s after each step
  /// to the next.
  std::array<double, 3> j_step_s{2.30, 2.75, 3.75};
  std::array<double, 3> j_factor{1.5, 1.0, 1.5};
  double j_settle_s = 0.1;
  /// The active load steps by load_step_Nm (added to the paper's 0.01 N·m) at load_step_s
  /// (constant 100 rad/s); the on-line τL is scored from load_settle_s after it.
  double load_step_s = 4.30;
  double load_step_Nm = 0.02;
  double load_settle_s = 0.1;
};

/// The timeline's changes as the plant's schedule, in plant time (control time +
/// identification_s).
core::ParameterSchedule TrackingSchedule(const TrackingTimeline& timeline, double identification_s);

/// The speed-error windows in control time: the paper's three (report::PaperTrackingWindows) in
/// every pass of the reference.
std::vector<report::TrackingWindow> TrackingWindows(const TrackingTimeline& timeline);

/// The runs of a seed.
enum class TrackingRun : std::uint8_t {
  kOnline = 0,              ///< identification.online, with its excitation
  kOnlineNoExcitation = 1,  ///< the same with online_excitation off: what the excitation costs
  kFrozen = 2,              ///< online off: the first identification's estimate for ever
  kTruth = 3,               ///< given the plant's true parameters at every sample
};
inline constexpr std::size_t kTrackingRuns = 4;
/// "online", "online-noexc", "frozen", "truth".
const char* ToString(TrackingRun run) noexcept;

/// What one run gave. Parameter errors are relative, max |estimate − truth| / truth over the
/// scored times (TrackingTimeline), of the parameters the run controls on: the on-line
/// estimate (the on-line runs), the estimate in use (frozen), the parameters in use (truth: 0).
/// NaN: no scored sample (the run ended before).
struct TrackingOutcome {
  bool controlled = false;  ///< control started
  std::string fault;        ///< the drive's first fault with its time; empty: none
  /// Rs, L, ep, J (index as core::MotorParams' fields). L and ep from score_from_s on.
  std::array<double, 4> max_rel_error{};
  /// J from j_settle_s after each step to the next step (or the end), one per step.
  std::array<double, 3> j_step_max_rel_error{};
  /// |on-line τL − true τL| from load_settle_s after the load step [N·m]; NaN: not on line.
  double tau_load_max_error_Nm = 0.0;
  /// |ΔT the drive reports − true ΔT| [K], the true ΔT = (Rs/Rs_nominal − 1)/α, scored as Rs.
  double winding_max_error_K = 0.0;
  std::vector<double> rms_rad_s;  ///< RMS true speed error per TrackingWindows(); NaN: not reached
  double peak_true_current_A = 0.0;    ///< max |ik| of the true currents in control
  double peak_true_current_t_s = 0.0;  ///< the control time of that peak [s]
  /// Shares of the control samples in which the on-line estimator asked for its zero-torque
  /// current (Rs, L) and for its dither on Ip (J).
  double zero_torque_fraction = 0.0;
  double dither_fraction = 0.0;
  std::int64_t control_samples = 0;
};

struct TrackingTrialConfig {
  TrackingTimeline timeline{};
  double period_s = 1e-4;
  double snr_db = 20.0;  ///< noise on i and ω, NOTES.md's definition; +∞: noise-free
  std::uint64_t seed = 1;
  std::int64_t encoder_counts_per_rev = core::kDefaultEncoderCountsPerRev;  ///< 0: exact angle
  /// false: TrackingRun::kOnlineNoExcitation is not run (its outcome stays empty).
  bool excitation_run = true;
};

struct TrackingTrialResult {
  core::MotorParams nominal{};
  std::array<TrackingOutcome, kTrackingRuns> runs{};  ///< by TrackingRun
  std::array<bool, kTrackingRuns> ran{};
};

/// Runs the seed's runs. Throws std::invalid_argument on a bad configuration.
TrackingTrialResult RunTrackingTrial(const TrackingTrialConfig& config);

}  // namespace bldc::sim
