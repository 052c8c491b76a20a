#pragma once
/// bldc-drive's process: a SCHED_FIFO control thread running DriveStateMachine against a Driver
/// at a fixed period, and a publisher thread that puts every signal on LCM (TelemetryEncoder),
/// takes commands from LCM (CommandIntake) and scores the run (RunScorer).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "bldc/config/bench_config.hpp"
#include "bldc/core/drive_state_machine.hpp"
#include "bldc/core/timing.hpp"
#include "bldc/drivers/driver.hpp"
#include "bldc/report/run_summary.hpp"
#include "bldc/rt/realtime_setup.hpp"
#include "bldc/server/command_validation.hpp"
#include "bldc/server/lcm_channels.hpp"

namespace bldc::server {

/// Real time: the control thread sleeps to absolute deadlines and polls the driver for its
/// newest sample. Lockstep: no sleeping, each cycle waits for the power stage's reply.
using Timing = core::Timing;

struct DriveServerConfig {
  core::DriveStateMachineConfig controller{};
  Timing timing = Timing::kRealtime;
  rt::RealtimeRequest realtime{};    ///< for the control thread
  bool require_rt = false;           ///< refused real-time set-up is an error, not a warning
  double lockstep_timeout_s = 0.05;  ///< a lockstep reply later than this is a fault
  /// The power stage's command watchdog as it announced it [s] (0: off or not announced):
  /// bounds how long a lockstep cycle may wait for the output-error fit.
  double peer_watchdog_s = 0.0;
  std::string lcm_url = config::BenchConfig{}.lcm_url;
  /// The drive's name: the prefix of its LCM channels (lcm_channels.hpp), on every status.
  std::string name = std::string(kDefaultDriveName);
  bool lcm_enabled = true;
  double state_rate_Hz = 100.0;  ///< decimated drive_state_t for lcm-spy
  CommandLimits command_limits{};
  /// Start this sequence at once (as if the command had arrived before the first sample).
  std::optional<core::DriveCommand> initial_command;
  bool exit_when_done = false;  ///< stop after a timed sequence ends
  bool exit_on_fault = false;   ///< stop (exit code 1) once a fault is latched and published
  double max_run_s = 0.0;       ///< stop after this much sample time (0: no limit)
  bool progress = false;        ///< print progress lines to stderr every 0.1 s of samples
  std::string driver_name = "emulator";
};

/// Empty when valid, otherwise names the first bad field.
std::string ValidateDriveServerConfig(const DriveServerConfig& config);

struct DriveRunResult {
  int exit_code = 0;  ///< 0: ended as asked; 1: a fault or refused set-up ended the run
  report::RunSummary summary;
  core::Fault fault{};
};

class DriveServer {
 public:
  /// The driver must be open (Open() succeeded) and is owned by the server from here on.
  DriveServer(const DriveServerConfig& config, std::unique_ptr<drivers::Driver> driver,
              std::optional<core::MotorParams> true_params);
  ~DriveServer();
  DriveServer(const DriveServer&) = delete;
  DriveServer& operator=(const DriveServer&) = delete;

  /// Runs until the sequence ends (exit_when_done), a fault (exit_on_fault), max_run_s, or
  /// SIGINT/SIGTERM (rt::StopRequested). Throws std::runtime_error when real-time set-up is
  /// refused under require_rt, or when LCM cannot be opened.
  DriveRunResult Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::server
