#pragma once
/// The drive's publisher thread: every cycle record becomes LCM messages (batched samples,
/// decimated state, status on change, identified parameters, loop and link statistics), LCM
/// commands are validated and handed to the control loop, and the run is scored. Never runs on
/// the control thread.

#include <functional>
#include <memory>
#include <optional>

#include "bldc/drive/cycle_record.hpp"
#include "bldc/drive/drive_server.hpp"
#include "bldc/drive/fault_text.hpp"
#include "bldc/report/run_summary.hpp"
#include "bldc/rt/latency_histogram.hpp"

namespace bldc::drive {

/// LCM channel names.
inline constexpr const char* kChannelSamples = "BLDC_DRIVE_SAMPLES";
inline constexpr const char* kChannelState = "BLDC_DRIVE_STATE";
inline constexpr const char* kChannelStatus = "BLDC_DRIVE_STATUS";
inline constexpr const char* kChannelIdentified = "BLDC_IDENTIFIED_PARAMS";
inline constexpr const char* kChannelLoopStats = "BLDC_LOOP_STATS";
inline constexpr const char* kChannelLinkStats = "BLDC_LINK_STATS";
inline constexpr const char* kChannelCommand = "BLDC_DRIVE_COMMAND";
inline constexpr const char* kChannelCommandReply = "BLDC_DRIVE_COMMAND_REPLY";

class TelemetryPublisher {
 public:
  /// Opens LCM (unless disabled). Throws std::runtime_error when the URL cannot be opened.
  TelemetryPublisher(const DriveServerConfig& config, std::optional<core::MotorParams> truth);
  ~TelemetryPublisher();
  TelemetryPublisher(const TelemetryPublisher&) = delete;
  TelemetryPublisher& operator=(const TelemetryPublisher&) = delete;

  /// Called with every command that passed validation (on this thread).
  void OnCommand(std::function<void(const core::DriveCommand&)> sink);
  void Consume(const CycleRecord& rec);
  /// Waits up to timeout_s for LCM traffic (commands) or sleeps.
  void Idle(double timeout_s);
  /// Wall-clock driven messages: status 10 Hz, link statistics 10 Hz, loop statistics 1 Hz.
  void Periodic(std::int64_t overruns, std::int64_t missed_slots, std::int64_t dropped,
                const rt::RealtimeReport& rt);
  /// Flushes the partial batch and publishes the final status and statistics.
  void Finish(std::int64_t overruns, std::int64_t missed_slots, std::int64_t dropped,
              const rt::RealtimeReport& rt);

  report::RunSummary Summary() const;
  core::Fault FirstFault() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::drive
