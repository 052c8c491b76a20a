#pragma once
/// The drive's command path from LCM: every drive_command_t on NAME_DRIVE_COMMAND passes the
/// gate (rate limit, age, arming) and the validation (command_validation.hpp), is answered on
/// NAME_DRIVE_COMMAND_REPLY, and when accepted goes to the sink (the control loop's
/// latest-value mailbox); a command the control loop refuses is answered from its cycle record.
/// A message on that channel that does not decode as a drive_command_t is counted
/// (CommandCounters: on the status and in the summary) and dropped unanswered: it carries no
/// seq to answer. Rejections and undecodable messages are logged to stderr, at most 5 lines a
/// second each (the rest counted in one line). Publisher thread only.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include "bldc/core/drive_state_machine.hpp"
#include "bldc/server/command_validation.hpp"
#include "bldc/server/cycle_record.hpp"
#include "bldc/server/lcm_channels.hpp"
#include "bldc_lcm/drive_command_t.hpp"

namespace lcm {
class LCM;
}

namespace bldc::server {

/// What arrived on the command channel so far.
struct CommandCounters {
  std::int64_t received = 0;     ///< every message, decodable or not
  std::int64_t undecodable = 0;  ///< not a drive_command_t (garbage, another type): dropped
};

class CommandIntake {
 public:
  /// Called with every command that passed validation and is not an ARM (publisher thread).
  using Sink = std::function<void(const core::DriveCommand&)>;

  /// Subscribes to the drive's command channel (NAME_DRIVE_COMMAND) on `lcm` (not owned, must
  /// outlive this; nullptr: no commands arrive and no replies are sent) and answers on
  /// channels.command_reply. limits must be valid (ValidateCommandLimits).
  CommandIntake(const CommandLimits& limits, const DriveChannels& channels, lcm::LCM* lcm,
                Sink sink);
  ~CommandIntake();
  CommandIntake(const CommandIntake&) = delete;
  CommandIntake& operator=(const CommandIntake&) = delete;

  /// One received message at now_us (CLOCK_REALTIME, µs): gate, validation, sink, reply.
  /// Nothing escapes it (it runs inside an LCM callback): a failure is logged to stderr.
  void Handle(const bldc_lcm::drive_command_t& msg, std::int64_t now_us);

  /// One received message as bytes at now_us: decoded here (not by LCM's typed handler, which
  /// prints a line per undecodable message), then Handle; undecodable ones are counted.
  void HandleBytes(const void* data, std::size_t size, std::int64_t now_us);

  CommandCounters Counters() const noexcept;

  /// Answers the command a cycle's control loop refused (in FAULT, or no plausible estimate).
  void Add(const CycleRecord& rec);

  /// Handles every message already received, without waiting.
  void Poll();

  /// Waits up to timeout_s [s] for a message and handles it; without LCM, sleeps timeout_s.
  void Wait(double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::server
