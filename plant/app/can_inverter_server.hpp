#pragma once
/// bldc-plant as a virtual inverter, a PlantTransport: the PlantLoop's PowerStage on a CAN FD
/// bus, speaking the inverter's side of docs/inverter_protocol.md, so the drive's CanDriver can be
/// brought up against it before any motor is wired (on a bench, or in CI on a VM's vcan0).
///
/// Receives only its node's Command ID; each Command is E2E-checked (CRC with the data ID,
/// alive counter) and a rejected one is counted and never acted on. A sync request (the
/// drive's start-up probe) starts a new E2E session and is answered with a Feedback of the
/// newest sample; it is no set-point and does not arm the watchdog.
///
/// Lockstep: each set-point is applied, the plant steps exactly one period and the Feedback
/// sampled at its end answers it. Real time: each period of the PlantLoop takes the queued
/// Commands (the newest set-point wins), steps, and sends one Feedback whether or not a drive
/// is there (a cyclic inverter).
///
/// Protection: the PowerStage's watchdog (no valid set-point within --watchdog-ms: zero
/// voltage, bridge off) and over-current trip. Each new fault condition sends a Fault frame
/// with the Feedback's status bits, once; the bits stay in every Feedback while they hold.
/// An over-current trip latches until a disabled Command arrives (the drive's fault reset).
/// A Heartbeat (state 1 ready, 2 running, 3 fault; uptime) every --heartbeat-ms.
///
/// Threading: Run() or Poll() on the plant-loop thread; neither allocates, logs or throws.

#include <cstdint>

#include "bldc/transport/can_bus.hpp"
#include "bldc/wire/can_inverter_protocol.hpp"
#include "plant_app_options.hpp"
#include "plant_loop.hpp"
#include "power_stage.hpp"
#include "truth_publisher.hpp"

namespace bldc::plant::app {

/// The virtual inverter's own counters.
struct CanInverterCounters {
  std::uint64_t commands = 0;  ///< usable Commands (set-points and sync requests)
  std::uint64_t sync_requests = 0;
  std::uint64_t e2e_rejected = 0;  ///< Commands of this node rejected by the E2E check
  std::uint64_t feedbacks_sent = 0;
  std::uint64_t fault_frames_sent = 0;
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t send_failures = 0;    ///< frames the bus refused (full, bus-off)
  std::uint64_t encode_failures = 0;  ///< samples that do not fit the Feedback's fields
  std::uint64_t bus_off_events = 0;
};

/// What a run did, for the exit summary.
struct CanInverterSummary : PlantLoopSummary, CanInverterCounters {};

class CanInverterServer final : public PlantTransport {
 public:
  /// The bus is not owned and must outlive the server; telemetry may be null. Throws
  /// std::invalid_argument for a bad plant configuration or node id.
  CanInverterServer(const PlantAppOptions& options, transport::CanBus& bus, TruthQueue* telemetry);

  /// Runs the PlantLoop on this bus (PlantLoop::Run): serves until SIGINT/SIGTERM,
  /// --max-periods, the interface going away, or an integrator failure. Returns the exit code.
  int Run() { return loop_.Run(*this); }
  /// Acts on every frame queued on the bus now (lockstep semantics), then checks the
  /// watchdog and the heartbeat: for single-threaded tests over FakeCanBus.
  void Poll() noexcept;

  CanInverterSummary Summary() const noexcept { return {loop_.Summary(), counters_}; }
  const PowerStage& Stage() const noexcept { return loop_.Stage(); }
  std::string SummaryLine() const;

 private:
  // PlantTransport: called by loop_ on the plant-loop thread.
  void ServeLockstep(std::int64_t now_ns, std::int64_t deadline_ns) noexcept override;
  std::int64_t NextDeadline_ns() const noexcept override { return next_heartbeat_ns_; }
  void TakeCommands(std::int64_t woke_ns) noexcept override;
  /// Sends a Fault frame when the watchdog tripped, and the Heartbeat when it is due.
  void Housekeeping(std::int64_t now_ns, bool watchdog_tripped) noexcept override;
  /// Sends the Feedback, and a Fault frame for each new fault condition.
  void Report(std::int64_t service_start_ns, bool wait) noexcept override;

  /// One received frame: true when it was a usable set-point (applied to the stage).
  bool OnFrame(const wire::CanFrame& f, std::int64_t now_ns) noexcept;
  void OnBusStatus(transport::CanStatus s) noexcept;
  /// The watchdog check and Housekeeping at now_ns (lockstep and Poll).
  void CheckAndHousekeep(std::int64_t now_ns) noexcept;
  /// The Feedback clock of a sample: plant time in µs, wrapped to 32 bits.
  static std::uint32_t SampleTime_us(const StageSample& x) noexcept;
  /// The period of the sample a Command names by its Feedback time (basis_time_us).
  std::int64_t BasisPeriod(std::uint32_t basis_time_us) const noexcept;
  void SendFeedback() noexcept;
  void ReportFaults() noexcept;
  void SendFrame(const wire::CanFrame& f) noexcept;

  PlantLoop loop_;
  transport::CanBus& bus_;
  std::uint8_t node_id_;
  std::int64_t heartbeat_ns_;
  std::int64_t start_ns_;
  std::int64_t next_heartbeat_ns_;
  wire::E2eReceiver command_rx_;
  std::uint8_t feedback_counter_ = 0;
  std::uint8_t heartbeat_counter_ = 0;
  std::uint8_t fault_counter_ = 0;
  std::uint32_t reported_fault_bits_ = 0;
  bool bus_off_ = false;
  CanInverterCounters counters_{};
};

}  // namespace bldc::plant::app
