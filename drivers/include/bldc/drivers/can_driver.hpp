#pragma once
/// The Driver for an inverter on a CAN FD bus (docs/inverter_protocol.md) over the CanBus seam:
/// SocketCanBus on hardware, FakeCanBus in tests. The frame codec is
/// bldc/wire/can_inverter_protocol.hpp.

#include <cstdint>
#include <memory>
#include <string_view>

#include "bldc/core/timing.hpp"
#include "bldc/drivers/driver.hpp"
#include "bldc/drivers/link_bookkeeping.hpp"
#include "bldc/transport/can_bus.hpp"
#include "bldc/wire/can_inverter_protocol.hpp"

namespace bldc::drivers {

struct CanDriverConfig {
  std::uint8_t node_id = 0;  ///< the inverter's node id, 0..kInverterMaxNodeId
  /// kLockstep: Read waits for the Feedback answering the last Write (a lockstep virtual
  /// inverter, or an inverter that samples on command). kRealtime (the inverter's sample
  /// clock): Read returns the next Feedback in arrival order, waiting for it until its
  /// deadline, kNoNewSample when none came by then.
  core::Timing timing = core::Timing::kLockstep;
  /// Open() sends a sync request and waits this long for the inverter's Feedback [ns].
  std::int64_t open_timeout_ns = 1'000'000'000;
  /// Longest wait for the Feedback answering a Write, per control period [ns]; Read waits until
  /// the earlier of its deadline and now + reply_timeout_ns.
  std::int64_t reply_timeout_ns = 1'000'000;
  /// How long Write waits for room in the transmit queue [ns].
  std::int64_t send_timeout_ns = 100'000;
  /// This many E2E failures in a row (corrupted, repeated, out of sequence, misaddressed
  /// frames of this node) make Read return kE2eFailure; a usable frame resets the run.
  std::uint32_t max_e2e_failures = 3;
  /// Largest alive-counter jump still accepted (frames lost in between).
  std::uint8_t e2e_max_delta = 2;
  /// No usable frame (Feedback or Heartbeat) from the node for this long turns a Read timeout
  /// into kLinkLost [ns]; 0 = off.
  std::int64_t watchdog_ns = 100'000'000;
};

/// Counters beyond LinkHealth (telemetry, tests).
struct CanDriverStats {
  std::uint64_t frames_ignored = 0;       ///< frames with another ID (other nodes, messages)
  std::uint64_t e2e_failures = 0;         ///< frames of this node rejected by the E2E check
  std::uint64_t heartbeats_received = 0;  ///< usable Heartbeats
  std::uint8_t last_heartbeat_state = 0;  ///< inverter state from the newest Heartbeat
  std::uint64_t peer_faults = 0;          ///< Fault frames and Feedbacks with status bits
  std::uint64_t round_trips = 0;          ///< Write → Feedback round trips measured
  double round_trip_sum_us = 0.0;         ///< their sum [µs]
  std::uint64_t send_failures = 0;        ///< Writes the bus refused (full, bus-off)
  wire::E2eCounters feedback_e2e{};       ///< the Feedback receiver's E2E counters
};

/// Client side of the inverter link. Open() probes the node: a sync-request Command (no
/// set-point) must be answered by a Feedback within open_timeout_ns; in lockstep that Feedback
/// is the first Read's sample. Write sends one Command (enable flag from Enable/Disable, alive
/// counter +1 per frame). Lockstep Read receives until the next usable Feedback of this node;
/// real-time Read receives until the next usable Feedback too, every Feedback once and in
/// order (a gap in its alive counter is counted in LinkHealth::frames_lost), taking at most 64
/// frames per call so that one Read stays bounded. Either fills out (measurement.t_s from the
/// inverter's sample time, unwrapped; the applied voltages as u_applied_V). Frames with other IDs
/// are ignored; Heartbeats are noted; a Fault frame returns kPeerFault with its bits in
/// out.peer_status (out.measurement is left as it was). kTimeout at the deadline, kBusOff when the
/// controller is bus-off, kLinkLost when the interface is gone (or the watchdog expired),
/// kE2eFailure after max_e2e_failures consecutive E2E failures.
///
/// The E2E check does not test frame age: bus time stamps are on the bus's own clock; the
/// reply timeout bounds how old an answer can be instead.
///
/// Threading: Open() at start-up; everything else from the one real-time thread. All calls but
/// Open() are noexcept and allocation-free. A borrowed bus must outlive the driver.
class CanDriver final : public Driver {
 public:
  CanDriver(transport::CanBus& bus, CanDriverConfig config) noexcept;
  /// The same, owning the bus (bldc-drive: the SocketCanBus lives as long as the driver).
  CanDriver(std::unique_ptr<transport::CanBus> bus, CanDriverConfig config) noexcept;

  /// Checks the node id and the bus (not bus-off, interface present) and drains frames queued
  /// before start. Throws std::runtime_error naming what failed.
  void Open() override;
  DriverStatus Enable() noexcept override;
  /// Clears the enable flag and sends a zero-voltage disabled Command at once.
  DriverStatus Disable() noexcept override;
  DriverStatus Write(const core::PhaseArray& u_V, DriveModeCode mode) noexcept override;
  DriverStatus Read(Feedback& out, std::int64_t deadline_ns) noexcept override;
  LinkHealth Health() const noexcept override;
  std::string_view Name() const noexcept override { return "can"; }

  CanDriverStats Stats() const noexcept;

 private:
  DriverStatus SendCommand(const core::PhaseArray& u_V, DriveModeCode mode) noexcept;
  DriverStatus OnE2eFailure() noexcept;
  /// A usable frame from the inverter: resets the E2E failure run and the silence watchdog.
  void OnUsableFrame(std::int64_t now_ns) noexcept;
  DriverStatus Deliver(const wire::InverterFeedback& m, Feedback& out,
                       std::int64_t now_ns) noexcept;
  DriverStatus LinkLost() noexcept;
  /// kBusOff for a bus-off bus, kLinkLost for an interface that is gone or failing.
  DriverStatus LinkFailure(transport::CanStatus s) noexcept;
  void NoteRoundTrip(std::int64_t now_ns) noexcept;
  /// One received frame of this node's IDs: kOk and got_feedback when it was a usable
  /// Feedback (into fb), kOk when it was absorbed (heartbeat, ignored, tolerated E2E failure),
  /// otherwise the status Read must return.
  DriverStatus Handle(const wire::CanFrame& f, std::int64_t now_ns, wire::InverterFeedback& fb,
                      bool& got_feedback, Feedback& out) noexcept;
  DriverStatus ReadLockstep(Feedback& out, std::int64_t deadline_ns) noexcept;
  DriverStatus ReadNext(Feedback& out, std::int64_t deadline_ns) noexcept;

  std::unique_ptr<transport::CanBus> owned_bus_;  // null when the bus is borrowed
  transport::CanBus& bus_;
  CanDriverConfig config_;
  wire::E2eReceiver feedback_rx_;
  wire::E2eReceiver heartbeat_rx_;
  wire::E2eReceiver fault_rx_;
  bool open_ = false;
  std::uint8_t alive_counter_ = 0;
  std::uint32_t consecutive_e2e_failures_ = 0;
  bool write_pending_ = false;      // a Write whose Feedback has not arrived yet
  bool have_probe_sample_ = false;  // Open()'s Feedback, not yet handed to Read
  wire::InverterFeedback probe_sample_{};
  std::int64_t last_write_ns_ = 0;
  std::int64_t last_rx_ns_ = 0;  // newest usable frame of this node (watchdog)
  bool have_sample_time_ = false;
  std::uint32_t last_sample_time_us_ = 0;
  std::int64_t sample_time_wraps_ = 0;
  LinkBookkeeping link_;
  CanDriverStats stats_{};  // round_trips, round_trip_sum_us and feedback_e2e filled by Stats()
};

}  // namespace bldc::drivers
