#include "can_inverter_server.hpp"

#include <fmt/core.h>
#include <time.h>  // NOLINT(modernize-deprecated-headers): POSIX nanosleep, not in <ctime>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "bldc/rt/clock.hpp"

namespace bldc::plant::app {
namespace {

using transport::CanStatus;
using wire::CanFrame;

/// Bound on a send waiting for room in the transmit queue.
constexpr std::int64_t kSendTimeoutNs = 2 * rt::kNsPerMs;
/// Frames taken per real-time period at most (the rest waits a period).
constexpr int kMaxFramesPerPeriod = 64;
/// Largest alive-counter jump of the drive's Commands still accepted.
constexpr std::uint8_t kCommandMaxDelta = 2;

std::uint8_t CheckedNodeId(int node_id) {
  if (node_id < 0 || node_id > wire::kInverterMaxNodeId) {
    throw std::invalid_argument("--node-id must be in [0, 15], got " + std::to_string(node_id));
  }
  return static_cast<std::uint8_t>(node_id);
}

bool IsInterfaceGone(CanStatus s) noexcept {
  return s == CanStatus::kNoInterface || s == CanStatus::kIoError;
}

}  // namespace

CanInverterServer::CanInverterServer(const PlantAppOptions& options, transport::CanBus& bus,
                                     TruthQueue* telemetry)
    : loop_(options, telemetry),
      bus_(bus),
      node_id_(CheckedNodeId(options.node_id)),
      heartbeat_ns_(static_cast<std::int64_t>(std::llround(options.heartbeat_ms * 1e6))),
      start_ns_(rt::MonotonicNowNs()),
      next_heartbeat_ns_(start_ns_),
      command_rx_(kCommandMaxDelta, std::numeric_limits<std::int64_t>::max()) {}

std::string CanInverterServer::SummaryLine() const {
  const PlantLoopSummary& s = loop_.Summary();
  return loop_.SummaryLine(fmt::format(
      "CAN node {}: {} commands ({} sync requests), {} rejected by E2E, {} feedbacks, {} fault "
      "frames, {} heartbeats sent, {} send failures, {} encode failures, {} bus-off events, {} "
      "watchdog trips, {} over-current trips, {} telemetry drops, ",
      node_id_, counters_.commands, counters_.sync_requests, counters_.e2e_rejected,
      counters_.feedbacks_sent, counters_.fault_frames_sent, counters_.heartbeats_sent,
      counters_.send_failures, counters_.encode_failures, counters_.bus_off_events,
      s.watchdog_trips, s.over_current_trips, s.telemetry_drops));
}

void CanInverterServer::SendFrame(const CanFrame& f) noexcept {
  const CanStatus s = bus_.Send(f, rt::MonotonicNowNs() + kSendTimeoutNs);
  if (s != CanStatus::kOk && s != CanStatus::kErrorPassive) {
    ++counters_.send_failures;
    OnBusStatus(s);
  }
}

void CanInverterServer::OnBusStatus(CanStatus s) noexcept {
  if (s == CanStatus::kBusOff) {
    if (!bus_off_) ++counters_.bus_off_events;
    bus_off_ = true;
    loop_.Stage().Reset();  // off the bus, no set-points can arrive: the safe state
  } else if (IsInterfaceGone(s)) {
    loop_.Stage().Reset();
    loop_.Finish("CAN interface lost", 1);
  }
}

std::uint32_t CanInverterServer::SampleTime_us(const StageSample& x) noexcept {
  const double t_us = std::round(x.measured.t_s * 1e6);
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(static_cast<std::int64_t>(t_us)) &
                                    0xFFFF'FFFFu);
}

std::int64_t CanInverterServer::BasisPeriod(std::uint32_t basis_time_us) const noexcept {
  // The Feedback clock wraps: the age is the unsigned difference (a basis from the future is
  // a huge age, and refused as stale).
  const StageSample& x = loop_.Stage().Latest();
  const std::uint32_t age_us = SampleTime_us(x) - basis_time_us;
  const auto age_periods = static_cast<std::int64_t>(
      std::llround(static_cast<double>(age_us) / loop_.Options().period_us));
  return x.period - age_periods;
}

void CanInverterServer::SendFeedback() noexcept {
  const StageSample& x = loop_.Stage().Latest();
  wire::InverterFeedback m;
  m.alive_counter = feedback_counter_;
  m.bridge_enabled = x.bridge_on;
  m.i_A = x.measured.i_A;
  m.theta_rad = x.measured.theta_rad;
  m.omega_rad_s = x.measured.omega_rad_s;
  m.bus_V = loop_.Options().bus_V;
  m.u_V = x.u_V;
  m.status = loop_.Stage().StatusBits();
  m.sample_time_us = SampleTime_us(x);
  CanFrame f{};
  if (wire::Encode(m, node_id_, f) != wire::CanCodecStatus::kOk) {
    ++counters_.encode_failures;  // a value beyond its field (e.g. |i| > 327 A): not sent
    return;
  }
  ++feedback_counter_;
  SendFrame(f);
  ++counters_.feedbacks_sent;
  loop_.Stage().Reported();
}

void CanInverterServer::ReportFaults() noexcept {
  const std::uint32_t bits = loop_.Stage().StatusBits();
  if ((bits & ~reported_fault_bits_) != 0) {
    wire::InverterFault m;
    m.alive_counter = fault_counter_++;
    m.fault_bits = bits;
    CanFrame f{};
    wire::Encode(m, node_id_, f);
    SendFrame(f);
    ++counters_.fault_frames_sent;
  }
  reported_fault_bits_ = bits;
}

void CanInverterServer::CheckAndHousekeep(std::int64_t now_ns) noexcept {
  Housekeeping(now_ns, loop_.Stage().CheckWatchdog(now_ns));
}

void CanInverterServer::Housekeeping(std::int64_t now_ns, bool watchdog_tripped) noexcept {
  if (watchdog_tripped) ReportFaults();
  if (now_ns >= next_heartbeat_ns_) {
    wire::InverterHeartbeat hb;
    hb.alive_counter = heartbeat_counter_++;
    hb.state = loop_.Stage().StatusBits() != 0 ? 3 : (loop_.Stage().Latest().bridge_on ? 2 : 1);
    hb.uptime_ms = static_cast<std::uint32_t>(((now_ns - start_ns_) / rt::kNsPerMs) & 0xFFFF'FFFF);
    CanFrame f{};
    wire::Encode(hb, node_id_, f);
    SendFrame(f);
    ++counters_.heartbeats_sent;
    next_heartbeat_ns_ = std::max(next_heartbeat_ns_ + heartbeat_ns_, now_ns);
  }
}

bool CanInverterServer::OnFrame(const CanFrame& f, std::int64_t now_ns) noexcept {
  if (f.error_frame || f.extended ||
      f.id != wire::InverterCanId(wire::InverterMessage::kCommand, node_id_)) {
    return false;  // the kernel filter lets only our Command through; a fake bus may not
  }
  wire::InverterCommand c;
  const wire::CanCodecStatus decoded = wire::Decode(f, node_id_, c);
  if (decoded == wire::CanCodecStatus::kOk && c.sync_request) command_rx_.Reset();
  if (!wire::IsUsable(command_rx_.Check(decoded, c.alive_counter, f.rx_timestamp_ns, now_ns))) {
    ++counters_.e2e_rejected;
    return false;
  }
  ++counters_.commands;
  if (c.sync_request) {
    ++counters_.sync_requests;
    SendFeedback();  // the newest sample, unchanged: answers the probe
    return false;
  }
  if (!c.enable) loop_.Stage().ClearLatchedFaults();  // the drive's fault reset
  loop_.Stage().Apply(c.u_V, c.enable, c.mode, BasisPeriod(c.basis_time_us), now_ns);
  return true;
}

void CanInverterServer::Report(std::int64_t /*service_start_ns*/, bool /*wait*/) noexcept {
  SendFeedback();
  ReportFaults();
}

void CanInverterServer::Poll() noexcept {
  for (int k = 0; k < kMaxFramesPerPeriod && !loop_.done(); ++k) {
    CanFrame f{};
    const CanStatus s = bus_.Receive(f, rt::MonotonicNowNs());
    if (s != CanStatus::kOk) {
      if (s != CanStatus::kTimeout) OnBusStatus(s);
      break;
    }
    bus_off_ = false;
    if (OnFrame(f, rt::MonotonicNowNs())) loop_.StepAndReport(*this, 0, true);
  }
  CheckAndHousekeep(rt::MonotonicNowNs());
}

void CanInverterServer::ServeLockstep(std::int64_t /*now_ns*/, std::int64_t deadline_ns) noexcept {
  CanFrame f{};
  const CanStatus s = bus_.Receive(f, deadline_ns);
  const std::int64_t received_ns = rt::MonotonicNowNs();
  if (s == CanStatus::kOk) {
    bus_off_ = false;
    loop_.Stage().CheckWatchdog(received_ns);  // a set-point after a long gap still trips
    if (OnFrame(f, received_ns)) loop_.StepAndReport(*this, received_ns, true);
  } else if (s != CanStatus::kTimeout && s != CanStatus::kInvalidFrame) {
    OnBusStatus(s);
    if (s == CanStatus::kBusOff) {
      const timespec pause{0, 1'000'000};  // a bus-off bus returns at once: do not spin
      nanosleep(&pause, nullptr);
    }
  }
  CheckAndHousekeep(rt::MonotonicNowNs());
}

void CanInverterServer::TakeCommands(std::int64_t woke_ns) noexcept {
  for (int k = 0; k < kMaxFramesPerPeriod; ++k) {
    CanFrame f{};
    const CanStatus s = bus_.Receive(f, woke_ns);  // only what is queued
    if (s != CanStatus::kOk) {
      if (s != CanStatus::kTimeout && s != CanStatus::kInvalidFrame) OnBusStatus(s);
      break;
    }
    bus_off_ = false;
    OnFrame(f, rt::MonotonicNowNs());  // the newest set-point stays applied
  }
}

}  // namespace bldc::plant::app
