#pragma once
/// Validation of commands received over LCM before they reach the control loop: ranges and
/// sequence (ValidateCommand), then the command path's guard (CommandGate): a rate limit, a
/// maximum age, and arming for every command that energises the motor. Runs on the publisher
/// thread (may allocate: the reason is a string).

#include <string>

#include "bldc/core/drive_state_machine.hpp"
#include "bldc_lcm/drive_command_t.hpp"

namespace bldc::server {

struct CommandLimits {
  double max_speed_rad_s = 380.0;     ///< |ω*| of a constant reference
  double max_identification_s = 1.0;  ///< longest timed identification
  double max_control_s = 3600.0;      ///< longest timed control stage
  /// ARM opens a window this long in which energising commands are accepted [s]; 0: no arming
  /// needed (a bench where LCM is trusted: documented as unsafe on a shared network).
  double arm_window_s = 30.0;
  /// A command whose utime is older than this, or further ahead, is rejected [s]; 0: off.
  double max_age_s = 1.0;
  /// Token bucket over every message received: this many per second, bursts up to `burst`.
  double rate_limit_per_s = 20.0;
  int burst = 10;
};

/// Empty when valid, otherwise names the first bad field.
std::string ValidateCommandLimits(const CommandLimits& limits);

enum class CommandAction : std::uint8_t {
  kForward,  ///< hand `command` to the control loop
  kArm,      ///< arm the drive (CommandGate), nothing to forward
  kDisarm,   ///< disarm, and forward `command` (a STOP)
};

struct ValidatedCommand {
  bool accepted = false;
  std::string reason;          ///< why not (empty when accepted)
  core::DriveCommand command;  ///< valid when accepted
  CommandAction action = CommandAction::kForward;
};

/// Checks type, ranges and that seq increases (last_seq: the last accepted seq, -1 none).
ValidatedCommand ValidateCommand(const bldc_lcm::drive_command_t& msg, const CommandLimits& limits,
                                 std::int64_t last_seq);

/// True for the commands that can energise the motor and so need the drive armed.
bool Energises(core::CommandType type) noexcept;

/// The guard in front of ValidateCommand. Clock: the caller's CLOCK_REALTIME in µs (the senders'
/// utime is on the same clock: LCM stays on this host by default, ttl=0).
class CommandGate {
 public:
  explicit CommandGate(const CommandLimits& limits);
  /// Every message passes here first: empty when it may go on, else the reason (rate limit,
  /// age). Counts against the rate limit even when rejected.
  std::string Admit(const bldc_lcm::drive_command_t& msg, std::int64_t now_us);
  /// After ValidateCommand accepted it: arms / disarms, or rejects an energising command while
  /// disarmed (accepted becomes false with the reason). Returns the result to act on.
  ValidatedCommand Gate(ValidatedCommand v, std::int64_t now_us);
  bool Armed(std::int64_t now_us) const noexcept;

 private:
  CommandLimits limits_;
  double tokens_;
  std::int64_t last_refill_us_ = 0;
  std::int64_t armed_until_us_ = 0;
};

}  // namespace bldc::server
