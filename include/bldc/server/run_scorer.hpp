#pragma once
/// Scores a run of the drive from its cycle records: the run summary (identified parameters,
/// tracking errors and peaks — on the true speed and currents where the power stage reports
/// them —, loop timing, link counters), the first fault with its reason, and progress lines
/// every 0.1 s of sample time. Sees only cycle records, no LCM, so a test can feed it.
/// Publisher thread only (it allocates).

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>

#include "bldc/core/motor_params.hpp"
#include "bldc/report/run_summary.hpp"
#include "bldc/server/cycle_record.hpp"
#include "bldc/server/drive_server.hpp"

namespace bldc::server {

/// What the control thread counts beside the records.
struct LoopCounters {
  std::int64_t overruns = 0;           ///< periodic timer overruns
  std::int64_t missed_slots = 0;       ///< control periods skipped
  std::int64_t telemetry_dropped = 0;  ///< records the full queue refused
};

class RunScorer {
 public:
  /// truth: the parameters to score the estimate against (none: the summary has none). The
  /// FAULT line and the progress lines (config.progress) go to `log`. config must be valid.
  RunScorer(const DriveServerConfig& config, std::optional<core::MotorParams> truth,
            std::FILE* log = stderr);
  ~RunScorer();
  RunScorer(const RunScorer&) = delete;
  RunScorer& operator=(const RunScorer&) = delete;

  /// One cycle, in sequence order.
  void Add(const CycleRecord& rec);

  /// The loop timing so far: cycles, the counters, wake-latency (real time) and compute
  /// percentiles. A scan of the histograms (~0.1 ms): call it to report, not every cycle.
  report::LoopTiming Loop(const LoopCounters& counters) const;

  /// Ends the run: loop timing, the link's counters from the last record, tracking and peaks;
  /// records lost to a full queue become a `telemetry_dropped` fault. Call once, last.
  void Finish(const LoopCounters& counters);

  /// The summary: complete after Finish. Its faults[] empty means the run ended as asked.
  const report::RunSummary& Summary() const;
  /// The first fault latched (code kNone when none).
  const core::Fault& FirstFault() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::server
