#pragma once
/// Cycle records into LCM messages on the drive's channels (lcm_channels.hpp): every stepped
/// sample in batches of 20 (drive_samples_t), a decimated drive_state_t at state_rate_Hz, the
/// status (drive_status_t) on every state change and at 10 Hz, the identified parameters at
/// the state rate in IDENTIFY and once at the start of CONTROL (then, with the on-line
/// estimator running, its estimate at the state rate), link statistics at 10 Hz and
/// loop statistics at 1 Hz. Publisher thread only: it allocates (the status strings) and
/// publishes; the control thread hands it records through the server's queue.

#include <chrono>
#include <functional>
#include <memory>

#include "bldc/report/run_summary.hpp"
#include "bldc/rt/realtime_setup.hpp"
#include "bldc/server/command_intake.hpp"
#include "bldc/server/cycle_record.hpp"
#include "bldc/server/drive_server.hpp"

namespace lcm {
class LCM;
}

namespace bldc::server {

class TelemetryEncoder {
 public:
  /// Publishes on `lcm` (not owned, must outlive this; nullptr: encodes and publishes
  /// nothing). config must be valid (ValidateDriveServerConfig).
  TelemetryEncoder(const DriveServerConfig& config, lcm::LCM* lcm);
  ~TelemetryEncoder();
  TelemetryEncoder(const TelemetryEncoder&) = delete;
  TelemetryEncoder& operator=(const TelemetryEncoder&) = delete;

  /// One cycle, in sequence order: the status when the state changed; when the cycle stepped,
  /// its sample (a full batch is published), the decimated state and identified parameters.
  void Add(const CycleRecord& rec);

  /// The command channel's counters for the next status (the owner passes CommandIntake's).
  void SetCommandCounters(const CommandCounters& counters);

  /// Wall-clock driven messages, from the first record on: status and link statistics every
  /// 100 ms, loop statistics every second. `loop_timing` is called only when loop statistics
  /// are due (the percentiles cost a scan of the histograms).
  void Periodic(std::chrono::steady_clock::time_point now, const rt::RealtimeReport& rt,
                const std::function<report::LoopTiming()>& loop_timing);

  /// The partial batch, the final status and link statistics (once a record was seen), and
  /// the final loop statistics.
  void Finish(const report::LoopTiming& loop, const rt::RealtimeReport& rt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::server
