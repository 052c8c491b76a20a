#pragma once
/// Reads the control stages of an LCM log of a drive run (lcm-logger, e.g. `scripts/hil
/// --lcm-log FILE`): the samples the drive stepped in CONTROL, the estimates it published
/// there (the one control started on, the refined one, the on-line estimator's) and the plant's
/// truth, for replaying the on-line estimator.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bldc/core/identified_params.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/online_estimator.hpp"
#include "bldc/replay/logged_sample.hpp"
#include "bldc/server/lcm_channels.hpp"

namespace bldc::replay {

/// An estimate the drive published on BLDC_IDENTIFIED_PARAMS during a control stage, other than
/// the on-line estimator's: the one control started on, or the refined one arriving.
struct ControlEstimate {
  double sample_t_s = 0.0;  ///< the sample it follows (LoggedSample::t_s) [s]
  core::IdentifiedParams estimate{};
  bool refined = false;  ///< the output-error fit arriving (applied or refused)
  bool applied = false;  ///< refined and applied (REFINE_OK)
};

/// An on-line estimate the drive published (ESTIMATOR_ONLINE). Row counts and the index of an
/// implausible parameter are not on the wire (0).
struct PublishedOnline {
  double sample_t_s = 0.0;  ///< the sample it follows [s]
  core::OnlineEstimate estimate{};
};

/// The plant's truth at one sample (BLDC_PLANT_TRUTH).
struct TrueSample {
  double t_s = 0.0;
  core::MotorParams params{0.0, 0.0, 0.0, 0.0};
  double tau_load_Nm = 0.0;
};

/// One control stage: the consecutive CONTROL samples from a stage origin on.
struct ControlStage {
  std::vector<LoggedSample> samples;
  std::vector<ControlEstimate> estimates;  ///< in order
  std::vector<PublishedOnline> online;     ///< in order
  std::int64_t gaps = 0;  ///< periods missing between the samples (see LoggedStage::gaps)
};

struct ControlLog {
  std::vector<ControlStage> stages;
  std::vector<TrueSample> truth;  ///< BLDC_PLANT_TRUTH in time order (emulator runs)
  std::int64_t events = 0;
  std::int64_t sample_messages = 0;
  double period_s = 0.0;  ///< median sample step of the stages [s]

  /// The truth at drive time t_s: the truth sample within a quarter period of it, if any.
  std::optional<TrueSample> TruthAt(double t_s) const;
};

/// Reads the whole file. Throws std::runtime_error with a message naming the file and what is
/// wrong: cannot be opened, not an LCM log or empty, no NAME_DRIVE_SAMPLES (listing the
/// channels it has), a message that does not decode as its type, no CONTROL sample.
ControlLog ReadControlLog(const std::string& path,
                          std::string_view drive_name = server::kDefaultDriveName);

}  // namespace bldc::replay
