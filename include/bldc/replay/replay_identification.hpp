#pragma once
/// Runs the on-line identifiers of ControlCore over the samples of a recorded identification
/// stage, offline and with settings of one's own. Pure: core only, no LCM.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bldc/core/control_core.hpp"
#include "bldc/replay/logged_sample.hpp"

namespace bldc::replay {

/// Which voltage the electrical identifier integrates over each period (eq. (11)).
enum class VoltageSource : std::uint8_t {
  kApplied,    ///< the power stage's report (u_applied_V), where the log has it; else commanded
  kCommanded,  ///< the previous sample's command u_V (what a drive without the report uses)
};

struct ReplayConfig {
  /// Identifier settings; the defaults are bldc-drive's (phase 1 only: --all-phases there).
  core::ElectricalIdentifierConfig electrical{};
  core::MechanicalIdentifierConfig mechanical{};
  /// Use the samples with stage time ≤ window_s [s]; 0: the whole logged stage.
  double window_s = 0.0;
  VoltageSource voltage = VoltageSource::kApplied;
  /// Keep the estimate after every sample in ReplayResult::trace.
  bool keep_trace = false;
  /// kOutputError: the window's algebraic estimate is then refined by the output-error fit, as
  /// the drive refines it when control starts (identification.estimator).
  core::Estimator estimator = core::Estimator::kOutputError;
  core::OutputErrorConfig fit{};
};

/// Empty when valid, else a message naming the bad setting.
std::string ValidateReplayConfig(const ReplayConfig& config);

struct ReplayPoint {
  double stage_time_s = 0.0;
  core::IdentifiedParams estimate{};
};

struct ReplayResult {
  /// After the last sample used (as at control start); refined when the estimator is
  /// kOutputError, the algebraic estimate is plausible (as the drive needs to start control)
  /// and the fit succeeds.
  core::IdentifiedParams estimate{};
  std::optional<core::MotorParams> algebraic;  ///< the algebraic estimate, when refined
  int samples_used = 0;
  double last_stage_time_s = 0.0;  ///< stage time of the last sample used [s]
  int commanded_fallbacks = 0;     ///< samples without an applied-voltage report
  std::vector<ReplayPoint> trace;  ///< filled when keep_trace
};

/// Feeds samples (one identification stage, in order, the first being the stage's origin) to
/// a ControlCore in IDENTIFY, exactly as the drive does, and returns its estimate. The voltage
/// of each period is the one `config.voltage` selects, so ControlCore's own excitation output
/// is never used. Throws std::invalid_argument for an invalid config, no samples, or a window
/// longer than the logged stage.
ReplayResult ReplayIdentification(const std::vector<LoggedSample>& samples,
                                  const ReplayConfig& config);

}  // namespace bldc::replay
