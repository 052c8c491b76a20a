#pragma once
/// Validation of commands received over LCM before they reach the control loop. Runs on the
/// publisher thread (may allocate: the reason is a string).

#include <string>

#include "bldc/core/drive_controller.hpp"
#include "bldc_lcm/drive_command_t.hpp"

namespace bldc::drive {

struct CommandLimits {
  double max_speed_rad_s = 380.0;      ///< |ω*| of a constant reference
  double max_identification_s = 1.0;   ///< longest timed identification
  double max_control_s = 3600.0;       ///< longest timed control stage
};

struct ValidatedCommand {
  bool accepted = false;
  std::string reason;          ///< why not (empty when accepted)
  core::DriveCommand command;  ///< valid when accepted
};

/// Checks type, ranges and that seq increases (last_seq: the last accepted seq, -1 none).
ValidatedCommand ValidateCommand(const bldc_lcm::drive_command_t& msg, const CommandLimits& limits,
                                 std::int64_t last_seq);

}  // namespace bldc::drive
