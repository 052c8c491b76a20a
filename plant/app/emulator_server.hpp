#pragma once
/// The emulator socket as a PlantTransport: the SUNDIALS plant (PlantLoop) behind an AF_UNIX
/// SOCK_SEQPACKET socket, speaking the wire's emulator protocol to one drive at a time.
///
/// On connect: Hello, then the Sample at the current plant time (t = 0 on a fresh plant).
///
/// Lockstep: each Command is applied (zero voltage unless enabled), the plant steps exactly one
/// period and the Sample taken at its end answers the command. Nothing advances between
/// commands, so runs reproduce src/sim/scenario.cpp's RunScenario sample for sample.
///
/// Real time: each period of the PlantLoop drains the queued commands (the newest wins), steps
/// one period with the held voltage and sends the Sample without blocking (a full socket drops
/// it and counts). The clock starts with the first connection; after a
/// disconnect the plant runs on with zero voltage until a drive connects again.
///
/// The power stage (held voltage, bridge, watchdog, over-current trip, SNR window restarts)
/// is PowerStage, shared with the CAN virtual inverter; the watchdog re-arms per connection
/// and an over-current trip latches until the next connection.
///
/// Stall absorbing (real time, --stall-absorb-periods N > 0; the wire's rule in
/// emulator_protocol.hpp): once a drive has sent a Command, N periods in a row without a new
/// one hold the simulated time — no step, no Sample, no watchdog, the bridge as it was —
/// until a Command arrives (or --stall-limit-ms passes: then the watchdog acts as without
/// absorbing); a period woken N or more periods late is the emulator's own stall (the time it
/// missed was never simulated). The next Sample carries kSampleAfterStall and the time held.
/// A closed socket still disconnects at once.
///
/// --inject: measurement and frame faults in the Samples sent (for the drive's fault tests).
///
/// Integrator failure: the bit kStatusIntegratorFailed answers, zero voltage is held and Run()
/// returns 1. Threading: Run() on the thread that becomes the plant loop; the loop never
/// allocates, logs or throws; telemetry leaves through the TruthQueue.

#include <array>
#include <cstdint>
#include <string>

#include "bldc/transport/lockstep_ring.hpp"
#include "bldc/transport/unix_seqpacket.hpp"
#include "bldc/wire/emulator_protocol.hpp"
#include "plant_app_options.hpp"
#include "plant_loop.hpp"
#include "truth_publisher.hpp"

namespace bldc::plant::app {

/// The emulator socket's own counters.
struct EmulatorCounters {
  std::uint64_t connections = 0;
  std::uint64_t commands = 0;         ///< valid Commands received
  std::uint64_t send_drops = 0;       ///< Samples not sent (socket full / send timeout)
  std::uint64_t protocol_errors = 0;  ///< malformed or unexpected frames received
  std::uint64_t injected = 0;         ///< --inject faults applied
  /// Real time, stall absorbing: host stalls over which the simulated time was held, by
  /// cause (the drive silent; the emulator's own period woken late), their total and longest
  /// held time, and the drive silences that outlasted stall_limit (then the watchdog acts).
  std::uint64_t drive_stalls = 0;
  std::uint64_t own_stalls = 0;
  std::int64_t stall_total_ns = 0;
  std::int64_t stall_max_ns = 0;
  std::uint64_t stalls_beyond_limit = 0;
};

/// What a run did, for the exit summary.
struct EmulatorServerSummary : PlantLoopSummary, EmulatorCounters {};

class EmulatorServer final : public PlantTransport {
 public:
  /// Builds the plant from the options, binds the socket and takes the sample at t = 0.
  /// Throws std::invalid_argument (bad plant config) or std::runtime_error (socket) with a
  /// message naming the bad value. telemetry may be null (no LCM); it must outlive the server.
  EmulatorServer(const PlantAppOptions& options, TruthQueue* telemetry);

  /// Runs the PlantLoop over this socket (PlantLoop::Run): serves drives until SIGINT/SIGTERM
  /// (rt::StopRequested), a shutdown Command, --max-periods or an integrator failure. Returns
  /// the exit code.
  int Run() { return loop_.Run(*this); }

  EmulatorServerSummary Summary() const noexcept { return {loop_.Summary(), counters_}; }
  /// One line for stderr: periods, drops, watchdog trips, ...
  std::string SummaryLine() const;

 private:
  // PlantTransport: called by loop_ on the plant-loop thread.
  void ServeLockstep(std::int64_t now_ns, std::int64_t deadline_ns) noexcept override;
  bool StartRealtime() noexcept override;
  void TakeCommands(std::int64_t woke_ns) noexcept override;
  void Report(std::int64_t service_start_ns, bool wait) noexcept override;
  bool HoldTime(std::int64_t now_ns, const rt::WakeInfo& wake) noexcept override;
  void NoteStall(std::int64_t held_ns) noexcept;
  void ResetStalls() noexcept;

  bool WaitForDrive() noexcept;
  void Greet() noexcept;
  void DrainCommands(std::int64_t now_ns) noexcept;
  void ApplyCommand(const wire::CommandFrame& c, std::int64_t now_ns) noexcept;
  void Disconnect() noexcept;
  transport::SocketStatus SendSample(std::int64_t service_start_ns, bool wait) noexcept;
  /// --inject: measurement faults into sample_ (before encoding), the frame fault to apply.
  void InjectIntoSample() noexcept;
  const Injection* FrameInjection() const noexcept;

  PlantLoop loop_;
  transport::SeqpacketListener listener_;
  transport::SeqpacketSocket drive_;
  transport::LockstepRing ring_;  // lockstep: offered with each Hello (closed: not offered)
  bool via_ring_ = false;         // the drive took the ring: frames go through it
  bool connected_ = false;
  double period_s_;
  std::int64_t period_ns_;
  std::int64_t watchdog_ns_;
  std::int64_t spin_ns_;
  std::uint64_t last_command_seq_ = 0;  // newest Command of this connection
  std::int64_t stall_absorb_periods_;   // 0: no absorbing
  std::int64_t stall_limit_ns_;
  std::int64_t last_command_ns_ = 0;      // when the newest Command was applied
  std::int64_t silent_periods_ = 0;       // periods since then without a new Command
  std::int64_t last_stepped_ns_ = 0;      // wake-up of the newest stepped period (0: none yet)
  bool holding_ = false;                  // the current period is held
  bool held_since_step_ = false;          // a period was held since the newest step
  bool gave_up_ = false;                  // the silence outlasted the limit: no holding until
                                          // the next Command
  std::int64_t unreported_stall_ns_ = 0;  // held time the next Sample reports
  std::uint64_t connection_stalls_ = 0;   // stalls absorbed on this connection
  bool stuck_ = false;                    // --inject stuck: reporting stuck_measured_ from now on
  core::Measurement stuck_measured_{};

  wire::SampleFrame sample_{};  // the newest Sample as sent
  wire::SampleBuffer sample_tx_{};
  wire::HelloBuffer hello_tx_{};
  std::array<std::byte, wire::kMaxFrameBytes + 1> rx_{};

  EmulatorCounters counters_{};
};

}  // namespace bldc::plant::app
