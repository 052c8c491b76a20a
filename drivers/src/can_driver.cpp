#include "bldc/drivers/can_driver.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "bldc/rt/clock.hpp"

namespace bldc::drivers {
namespace {

// Frame age is not checked (see the class comment): the receivers get an unbounded age.
constexpr std::int64_t kNoAgeLimit = std::numeric_limits<std::int64_t>::max();
constexpr int kMaxDrainOnOpen = 1024;
/// Frames one real-time Read takes at most while it waits for a Feedback (one Feedback and a
/// few heartbeats per period are normal): a flood of other frames cannot hold it longer.
constexpr int kMaxFramesPerRead = 64;

bool IsLinkFailure(transport::CanStatus s) noexcept {
  return s == transport::CanStatus::kBusOff || s == transport::CanStatus::kNoInterface ||
         s == transport::CanStatus::kIoError;
}

}  // namespace

CanDriver::CanDriver(std::unique_ptr<transport::CanBus> bus, CanDriverConfig config) noexcept
    : CanDriver(*bus, config) {
  owned_bus_ = std::move(bus);
}

CanDriver::CanDriver(transport::CanBus& bus, CanDriverConfig config) noexcept
    : bus_(bus),
      config_(config),
      feedback_rx_(config.e2e_max_delta, kNoAgeLimit),
      heartbeat_rx_(config.e2e_max_delta, kNoAgeLimit),
      fault_rx_(config.e2e_max_delta, kNoAgeLimit) {}

void CanDriver::Open() {
  const std::string node = "CAN inverter node " + std::to_string(config_.node_id);
  if (config_.node_id > wire::kInverterMaxNodeId) {
    throw std::runtime_error(node + ": node id out of range (0.." +
                             std::to_string(wire::kInverterMaxNodeId) + ")");
  }
  if (bus_.State() == transport::CanBusState::kBusOff) {
    throw std::runtime_error(node +
                             ": the CAN controller is bus-off (restart it: "
                             "ip link set <if> type can restart, or set restart-ms)");
  }
  // Drain what was queued before start; this also probes that the interface is there.
  for (int k = 0; k < kMaxDrainOnOpen; ++k) {
    wire::CanFrame f{};
    const transport::CanStatus s = bus_.Receive(f, rt::MonotonicNowNs());
    if (s == transport::CanStatus::kTimeout) break;
    if (IsLinkFailure(s)) {
      throw std::runtime_error(node + ": CAN bus unusable: " + ToString(s));
    }
  }
  feedback_rx_.Reset();
  heartbeat_rx_.Reset();
  fault_rx_.Reset();
  open_ = true;
  write_pending_ = false;
  have_probe_sample_ = false;
  consecutive_e2e_failures_ = 0;
  last_rx_ns_ = rt::MonotonicNowNs();
  link_.Reset();

  // The probe: a sync request (no set-point) that the inverter answers with a Feedback.
  wire::InverterCommand probe;
  probe.alive_counter = alive_counter_;
  probe.sync_request = true;
  wire::CanFrame tx{};
  Encode(probe, config_.node_id, tx);
  const std::int64_t sent_ns = rt::MonotonicNowNs();
  const transport::CanStatus sent = bus_.Send(tx, sent_ns + config_.send_timeout_ns);
  if (sent != transport::CanStatus::kOk && sent != transport::CanStatus::kErrorPassive) {
    open_ = false;
    throw std::runtime_error(node + ": cannot send the start-up probe: " + ToString(sent));
  }
  ++alive_counter_;
  link_.CountCommandSent();
  write_pending_ = true;
  last_write_ns_ = sent_ns;
  const std::int64_t deadline_ns = sent_ns + config_.open_timeout_ns;
  const std::uint32_t feedback_id =
      wire::InverterCanId(wire::InverterMessage::kFeedback, config_.node_id);
  for (;;) {
    wire::CanFrame f{};
    const transport::CanStatus s = bus_.Receive(f, deadline_ns);
    const std::int64_t now_ns = rt::MonotonicNowNs();
    if (IsLinkFailure(s)) {
      open_ = false;
      throw std::runtime_error(node +
                               ": CAN bus unusable while waiting for the inverter: " + ToString(s));
    }
    if (s == transport::CanStatus::kOk && !f.error_frame && !f.extended && f.id == feedback_id) {
      wire::InverterFeedback m;
      if (wire::IsUsable(
              wire::DecodeChecked(f, config_.node_id, feedback_rx_, f.rx_timestamp_ns, m))) {
        OnUsableFrame(now_ns);
        NoteRoundTrip(now_ns);
        probe_sample_ = m;
        // Lockstep: the loop's first sample. Polled: only the proof the node is there; by the
        // first Read newer Feedbacks are queued.
        have_probe_sample_ = config_.timing == core::Timing::kLockstep;
        link_.SetConnected(true);
        return;
      }
      ++stats_.e2e_failures;
    }
    if (now_ns >= deadline_ns) {
      open_ = false;
      throw std::runtime_error(fmt::format(
          "{}: no Feedback (ID 0x{:03X}) within {} ms of the start-up probe (Command ID "
          "0x{:03X}): is the inverter powered and on this bus, is the node id right, do the "
          "bit rates match, is the bus terminated?",
          node, feedback_id, config_.open_timeout_ns / 1'000'000,
          wire::InverterCanId(wire::InverterMessage::kCommand, config_.node_id)));
    }
  }
}

DriverStatus CanDriver::Enable() noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  link_.Enable();
  return DriverStatus::kOk;
}

DriverStatus CanDriver::Disable() noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  link_.Disable();
  return SendCommand(core::PhaseArray{0.0, 0.0, 0.0}, DriveModeCode::kIdle);
}

DriverStatus CanDriver::Write(const core::PhaseArray& u_V, DriveModeCode mode) noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  have_probe_sample_ = false;  // the answer to this Write is the sample wanted now
  return SendCommand(u_V, mode);
}

DriverStatus CanDriver::SendCommand(const core::PhaseArray& u_V, DriveModeCode mode) noexcept {
  wire::InverterCommand cmd;
  cmd.alive_counter = alive_counter_;
  cmd.enable = link_.enabled();
  cmd.mode = mode;
  cmd.basis_time_us = last_sample_time_us_;  // the Feedback the caller last saw
  for (std::size_t k = 0; k < 3; ++k) cmd.u_V[k] = u_V[k];
  wire::CanFrame f{};
  if (Encode(cmd, config_.node_id, f) != wire::CanCodecStatus::kOk) {
    return DriverStatus::kInvalidArgument;  // non-finite or beyond ±327.67 V
  }
  const std::int64_t now_ns = rt::MonotonicNowNs();
  const transport::CanStatus s = bus_.Send(f, now_ns + config_.send_timeout_ns);
  if (s == transport::CanStatus::kOk || s == transport::CanStatus::kErrorPassive) {
    ++alive_counter_;
    link_.CountCommandSent();
    write_pending_ = true;
    last_write_ns_ = now_ns;
    return DriverStatus::kOk;
  }
  ++stats_.send_failures;
  if (IsLinkFailure(s)) return LinkFailure(s);
  return s == transport::CanStatus::kTimeout ? DriverStatus::kTimeout
                                             : DriverStatus::kProtocolError;
}

DriverStatus CanDriver::LinkFailure(transport::CanStatus s) noexcept {
  link_.SetConnected(false);
  return s == transport::CanStatus::kBusOff ? DriverStatus::kBusOff : DriverStatus::kLinkLost;
}

DriverStatus CanDriver::LinkLost() noexcept {
  link_.SetConnected(false);
  return DriverStatus::kLinkLost;
}

void CanDriver::OnUsableFrame(std::int64_t now_ns) noexcept {
  consecutive_e2e_failures_ = 0;
  last_rx_ns_ = now_ns;
}

DriverStatus CanDriver::OnE2eFailure() noexcept {
  ++stats_.e2e_failures;
  link_.CountProtocolError();
  ++consecutive_e2e_failures_;
  if (config_.max_e2e_failures > 0 && consecutive_e2e_failures_ >= config_.max_e2e_failures) {
    consecutive_e2e_failures_ = 0;
    return DriverStatus::kE2eFailure;
  }
  return DriverStatus::kOk;  // keep receiving
}

DriverStatus CanDriver::Deliver(const wire::InverterFeedback& m, Feedback& out,
                                std::int64_t now_ns) noexcept {
  if (have_sample_time_ && m.sample_time_us < last_sample_time_us_) ++sample_time_wraps_;
  have_sample_time_ = true;
  last_sample_time_us_ = m.sample_time_us;
  const std::int64_t t_us =
      (sample_time_wraps_ << 32) + static_cast<std::int64_t>(m.sample_time_us);
  out.measurement.t_s = static_cast<double>(t_us) * 1e-6;
  for (std::size_t k = 0; k < 3; ++k) {
    out.measurement.i_A[k] = m.i_A[k];
    out.measurement.u_applied_V[k] = m.u_V[k];
  }
  out.measurement.omega_rad_s = m.omega_rad_s;
  out.measurement.theta_rad = m.theta_rad;
  out.measurement.u_applied_valid = true;
  out.sample_utime = rt::RealtimeNowUs();
  ++out.sequence;  // the inverter sends no sample counter: count the samples delivered
  out.peer_status = m.status;
  out.bridge_enabled = m.bridge_enabled;
  out.has_truth = false;
  link_.CountSample(m.bridge_enabled);
  NoteRoundTrip(now_ns);
  if (m.status != 0) {
    ++stats_.peer_faults;
    return DriverStatus::kPeerFault;
  }
  return DriverStatus::kOk;
}

void CanDriver::NoteRoundTrip(std::int64_t now_ns) noexcept {
  if (!write_pending_) return;
  const double rtt_us = static_cast<double>(now_ns - last_write_ns_) * 1e-3;
  link_.CountRoundTrip(rtt_us);
  write_pending_ = false;
}

DriverStatus CanDriver::Handle(const wire::CanFrame& f, std::int64_t now_ns,
                               wire::InverterFeedback& fb, bool& got_feedback,
                               Feedback& out) noexcept {
  const std::uint32_t feedback_id =
      wire::InverterCanId(wire::InverterMessage::kFeedback, config_.node_id);
  const std::uint32_t heartbeat_id =
      wire::InverterCanId(wire::InverterMessage::kHeartbeat, config_.node_id);
  const std::uint32_t fault_id =
      wire::InverterCanId(wire::InverterMessage::kFault, config_.node_id);
  if (f.error_frame || f.extended) {
    ++stats_.frames_ignored;  // not a frame of the inverter protocol
    return DriverStatus::kOk;
  }
  if (f.id == feedback_id) {
    wire::InverterFeedback m;
    if (wire::IsUsable(
            wire::DecodeChecked(f, config_.node_id, feedback_rx_, f.rx_timestamp_ns, m))) {
      OnUsableFrame(now_ns);
      link_.SetConnected(true);
      fb = m;
      got_feedback = true;
      return DriverStatus::kOk;
    }
    return OnE2eFailure();
  } else if (f.id == heartbeat_id) {
    wire::InverterHeartbeat m;
    if (wire::IsUsable(
            wire::DecodeChecked(f, config_.node_id, heartbeat_rx_, f.rx_timestamp_ns, m))) {
      OnUsableFrame(now_ns);
      ++stats_.heartbeats_received;
      stats_.last_heartbeat_state = m.state;
      return DriverStatus::kOk;
    }
    return OnE2eFailure();
  } else if (f.id == fault_id) {
    wire::InverterFault m;
    if (wire::IsUsable(wire::DecodeChecked(f, config_.node_id, fault_rx_, f.rx_timestamp_ns, m))) {
      OnUsableFrame(now_ns);
      ++stats_.peer_faults;
      out.peer_status = m.fault_bits;
      return DriverStatus::kPeerFault;
    }
    return OnE2eFailure();
  }
  ++stats_.frames_ignored;  // another node's, or a message this driver does not read
  return DriverStatus::kOk;
}

DriverStatus CanDriver::Read(Feedback& out, std::int64_t deadline_ns) noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  if (bus_.State() == transport::CanBusState::kBusOff)
    return LinkFailure(transport::CanStatus::kBusOff);
  if (have_probe_sample_) {  // the answer to the start-up probe: "command 0"
    have_probe_sample_ = false;
    return Deliver(probe_sample_, out, rt::MonotonicNowNs());
  }
  return config_.timing == core::Timing::kLockstep ? ReadLockstep(out, deadline_ns)
                                                   : ReadNext(out, deadline_ns);
}

DriverStatus CanDriver::ReadLockstep(Feedback& out, std::int64_t deadline_ns) noexcept {
  const std::int64_t until_ns =
      std::min(deadline_ns, rt::MonotonicNowNs() + config_.reply_timeout_ns);
  for (;;) {
    wire::CanFrame f{};
    const transport::CanStatus s = bus_.Receive(f, until_ns);
    const std::int64_t now_ns = rt::MonotonicNowNs();
    if (IsLinkFailure(s)) return LinkFailure(s);
    if (s == transport::CanStatus::kTimeout || s == transport::CanStatus::kInvalidFrame) {
      if (now_ns < until_ns) continue;  // a bus that does not wait (test::FakeCanBus): poll on
      link_.CountTimeout();
      if (config_.watchdog_ns > 0 && now_ns - last_rx_ns_ > config_.watchdog_ns) {
        return LinkLost();
      }
      return DriverStatus::kTimeout;
    }
    wire::InverterFeedback m;
    bool got = false;
    const DriverStatus h = Handle(f, now_ns, m, got, out);
    if (h != DriverStatus::kOk) return h;
    if (got) return Deliver(m, out, now_ns);
  }
}

DriverStatus CanDriver::ReadNext(Feedback& out, std::int64_t deadline_ns) noexcept {
  bool queued = true;  // every frame so far was waiting already
  for (int k = 0; k < kMaxFramesPerRead; ++k) {
    wire::CanFrame f{};
    transport::CanStatus s = queued ? bus_.Receive(f, 0) : transport::CanStatus::kTimeout;
    if (s == transport::CanStatus::kTimeout) {
      queued = false;
      s = bus_.Receive(f, deadline_ns);
    }
    const std::int64_t now_ns = rt::MonotonicNowNs();
    if (IsLinkFailure(s)) return LinkFailure(s);
    if (s == transport::CanStatus::kTimeout || s == transport::CanStatus::kInvalidFrame) {
      if (s == transport::CanStatus::kTimeout && now_ns >= deadline_ns) break;
      continue;  // a bus that does not wait (test::FakeCanBus): poll on
    }
    wire::InverterFeedback m;
    bool got = false;
    const DriverStatus h = Handle(f, now_ns, m, got, out);
    if (h != DriverStatus::kOk) return h;
    if (got) {
      out.waiting_at_read = queued;
      return Deliver(m, out, now_ns);
    }
  }
  const std::int64_t now_ns = rt::MonotonicNowNs();
  if (config_.watchdog_ns > 0 && now_ns - last_rx_ns_ > config_.watchdog_ns) return LinkLost();
  return DriverStatus::kNoNewSample;
}

LinkHealth CanDriver::Health() const noexcept {
  LinkHealth h = link_.Health();
  h.e2e_failures = stats_.e2e_failures;
  h.frames_lost = feedback_rx_.Counters().lost_frames;
  h.frames_ignored = stats_.frames_ignored;
  h.peer_faults = stats_.peer_faults;
  h.heartbeats = stats_.heartbeats_received;
  h.peer_state = stats_.last_heartbeat_state;
  const transport::CanBusCounters c = bus_.Counters();
  h.bus_state = static_cast<std::uint8_t>(bus_.State());
  h.bus_error_frames = c.error_frames;
  h.bus_off_events = c.bus_off_events;
  h.tx_error_count = c.tx_error_count;
  h.rx_error_count = c.rx_error_count;
  return h;
}

CanDriverStats CanDriver::Stats() const noexcept {
  CanDriverStats s = stats_;
  s.round_trips = link_.round_trips();
  s.round_trip_sum_us = link_.round_trip_sum_us();
  s.feedback_e2e = feedback_rx_.Counters();
  return s;
}

}  // namespace bldc::drivers
