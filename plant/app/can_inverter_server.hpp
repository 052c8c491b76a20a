#pragma once
/// bldc-plant as a virtual inverter, a PlantTransport: the inverter firmware library
/// (firmware/inverter, bldc_inv/inverter.h) run through a port onto the PlantLoop's
/// PowerStage, on a CAN FD bus, so the drive's CanDriver is brought up against the code a real
/// inverter runs (on a bench, or in CI on a VM's vcan0). Everything the inverter does with a
/// frame — the E2E check, the sync-request probe, the set-point lifetime and coast, the command
/// watchdog, the latched over-current trip and its reset, the Feedback, Fault and Heartbeat
/// frames — is the library's; this class moves frames, maps the library's port onto the
/// emulator and decides when periods happen.
///
/// The port: send → CanBus::Send (bounded wait); the clock → the monotonic clock; set_bridge →
/// PowerStage::Apply, the stage's guard configured off (the library runs its own, on the
/// measured currents); the sample → the stage's newest measurement (angle wrapped to
/// [0, 2π)) with the voltage and bridge that drove its period (the delay line's set-point, so
/// the Feedback is right with plant.setpoint_delay_periods), the plant time in µs as the sample
/// clock, an integrator failure as the hardware fault bit.
///
/// Lockstep: each set-point the library takes (applied, or refused as stale) steps the plant
/// exactly one period and the period's call sends the Feedback sampled at its end. Real time:
/// each period of the PlantLoop hands the queued Commands to the library, steps, and makes the
/// period's call (a cyclic inverter). Between periods the library's service call runs the
/// watchdog and the Heartbeat.
///
/// Threading: Run() or Poll() on the plant-loop thread; neither allocates, logs or throws.

#include <cstdint>

#include "bldc/transport/can_bus.hpp"
#include "bldc/wire/can_inverter_protocol.hpp"
#include "bldc_inv/inverter.h"
#include "plant_app_options.hpp"
#include "plant_loop.hpp"
#include "power_stage.hpp"
#include "truth_publisher.hpp"

namespace bldc::plant::app {

/// The virtual inverter's counters: the library's (bldc_inv_counters) and the bus's.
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

  CanInverterSummary Summary() const noexcept;
  const PowerStage& Stage() const noexcept { return loop_.Stage(); }
  std::string SummaryLine() const;

 private:
  // PlantTransport: called by loop_ on the plant-loop thread.
  void ServeLockstep(std::int64_t now_ns, std::int64_t deadline_ns) noexcept override;
  std::int64_t NextDeadline_ns() const noexcept override;
  void TakeCommands(std::int64_t woke_ns) noexcept override;
  /// The library's service call: the watchdog and the Heartbeat.
  void Housekeeping(std::int64_t now_ns, bool stage_watchdog_tripped) noexcept override;
  /// The library's period call: the Feedback of the sample just taken, Faults, the coast.
  void Report(std::int64_t service_start_ns, bool wait) noexcept override;
  void FillProtectionCounters(PlantLoopSummary& s) const noexcept override;

  /// One received frame: true when the library took it as a set-point (applied or refused as
  /// stale), which a lockstep drive waits on a period for.
  bool OnFrame(const wire::CanFrame& f) noexcept;
  void OnBusStatus(transport::CanStatus s) noexcept;
  /// Acts on a bus failure a send inside a library call met (never re-enters the library).
  void AfterLibraryCall() noexcept;

  // The port (bldc_inv_port), ctx = this.
  static bool PortSend(void* ctx, const bldc_inv_frame* frame);
  static std::uint64_t PortNow_us(void* ctx);
  static void PortSetBridge(void* ctx, const bldc_inv_bridge* bridge);
  static void PortReadSample(void* ctx, bldc_inv_sample* out);

  /// The options with the stage's guard off (no lifetime, watchdog or trip): the library's
  /// guard protects this inverter.
  static PlantAppOptions StageOptions(const PlantAppOptions& options);

  PlantLoop loop_;
  transport::CanBus& bus_;
  std::uint8_t node_id_;
  bldc_inv inverter_{};
  transport::CanStatus pending_bus_status_ = transport::CanStatus::kOk;
  bool bus_off_ = false;
  std::uint64_t bus_off_events_ = 0;
};

}  // namespace bldc::plant::app
