#pragma once
/// Runs the on-line estimator of CONTROL (core::OnlineEstimator) over the samples of a recorded
/// control stage, offline, as the drive ran it: started on the estimate control started on,
/// moved to the refined estimate at the sample the drive applied it, fed each sample's
/// currents, angle, held voltages and τu. Pure: core only, no LCM (control_log.hpp's structs
/// are plain data).

#include <optional>
#include <string>
#include <vector>

#include "bldc/core/identified_params.hpp"
#include "bldc/core/online_estimator.hpp"
#include "bldc/replay/control_log.hpp"
#include "bldc/replay/logged_sample.hpp"
#include "bldc/replay/replay_identification.hpp"

namespace bldc::replay {

struct OnlineReplayConfig {
  /// The estimator's settings (the drive's: ControlCoreConfig::online_estimator, with
  /// encoder_count_rad set from the sensor, as ControlCore sets it).
  core::OnlineEstimatorConfig estimator{};
  /// The drive's control period [s]; 0: the median step of the samples.
  double period_s = 0.0;
  /// The voltages held over each period: the power stage's report where the log has it (as
  /// the drive), else the previous sample's command.
  VoltageSource voltage = VoltageSource::kApplied;
  /// An estimate control starts on is checked as the drive checks it (ControlCore); one that
  /// fails leaves the estimator stopped until an applied refined estimate starts it.
  core::PlausibilityBounds bounds{};
  /// Keep the estimate after every sample in OnlineReplayResult::trace.
  bool keep_trace = false;
};

/// Empty when valid, else a message naming the bad setting.
std::string ValidateOnlineReplayConfig(const OnlineReplayConfig& config);

/// An estimate handed to the estimator before the sample at sample_t_s is used: the one
/// control started on (the stage's first sample) or a refined one the drive applied.
struct OnlineRebase {
  double sample_t_s = 0.0;
  core::IdentifiedParams estimate{};
};

struct OnlineReplayPoint {
  double t_s = 0.0;           ///< the sample's time on the drive's time base [s]
  double stage_time_s = 0.0;  ///< control time [s]
  core::OnlineEstimate estimate{};
};

struct OnlineReplayResult {
  core::OnlineEstimate estimate{};  ///< after the last sample
  int samples_used = 0;             ///< samples fed while the estimator ran
  int commanded_fallbacks = 0;      ///< samples without an applied-voltage report
  int rebases_applied = 0;          ///< of `rebases`, the ones handed to the estimator
  /// Control time at which the estimator started; empty when it never did.
  std::optional<double> started_s;
  std::vector<OnlineReplayPoint> trace;  ///< every sample from the start on, when keep_trace
};

/// Feeds `samples` (one control stage, in order, the first being its origin) to an
/// OnlineEstimator: it starts at the first rebase whose estimate is plausible (Start), later
/// rebases move it (Rebase), each before its sample, exactly where ControlCore calls them; a
/// rebase at a time no sample has is not applied. Throws std::invalid_argument for an invalid
/// config or no samples.
OnlineReplayResult ReplayOnline(const std::vector<LoggedSample>& samples,
                                const std::vector<OnlineRebase>& rebases,
                                const OnlineReplayConfig& config);

/// The estimates a control stage's log gives the replay: the estimate at the stage's first
/// sample (control's start) and every refined one the drive applied, in order.
std::vector<OnlineRebase> RebasesOf(const std::vector<LoggedSample>& samples,
                                    const std::vector<ControlEstimate>& estimates);

}  // namespace bldc::replay
