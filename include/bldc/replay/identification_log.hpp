#pragma once
/// Reads the identification stages, the live estimates and the true parameters out of an LCM
/// log of a drive run (lcm-logger, e.g. `scripts/hil --lcm-log FILE`).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bldc/core/identified_params.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/replay/logged_sample.hpp"
#include "bldc/server/lcm_channels.hpp"

namespace bldc::replay {

/// One identification stage: the consecutive IDENTIFY samples from a stage origin on.
struct LoggedStage {
  std::vector<LoggedSample> samples;
  /// The estimate the drive published on BLDC_IDENTIFIED_PARAMS last before the next stage
  /// (for a completed stage: the one published at the start of control).
  std::optional<core::IdentifiedParams> live_estimate;
  bool ended_in_control = false;  ///< a CONTROL sample followed the stage
  /// Periods missing between consecutive samples (t_s steps over 1.5 nominal periods): samples
  /// the drive never got, or messages the log lost.
  std::int64_t gaps = 0;
};

struct IdentificationLog {
  std::vector<LoggedStage> stages;
  /// The first BLDC_PLANT_PARAMS (emulator runs): the truth at the start.
  std::optional<core::MotorParams> true_params;
  std::int64_t events = 0;           ///< events in the file
  std::int64_t sample_messages = 0;  ///< BLDC_DRIVE_SAMPLES messages
  double period_s = 0.0;             ///< median sample step of the stages [s]
};

/// Reads the whole file. Throws std::runtime_error with a message naming the file and what is
/// wrong: cannot be opened, not an LCM log or empty, no BLDC_DRIVE_SAMPLES (listing the
/// channels it has), a message that does not decode as its type, no IDENTIFY sample.
/// drive_name: the drive whose channels to read (NAME_DRIVE_SAMPLES, ...; lcm.name).
IdentificationLog ReadIdentificationLog(const std::string& path,
                                        std::string_view drive_name = server::kDefaultDriveName);

}  // namespace bldc::replay
