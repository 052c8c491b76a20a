#include "can_inverter_server.hpp"

#include <fmt/core.h>
#include <time.h>  // NOLINT(modernize-deprecated-headers): POSIX nanosleep, not in <ctime>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "bldc/rt/clock.hpp"
#include "bldc/rt/periodic_timer.hpp"
#include "bldc/rt/realtime_setup.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace bldc::plant::app {
namespace {

using transport::CanStatus;
using wire::CanFrame;

/// Longest single wait, so SIGINT / SIGTERM is noticed promptly.
constexpr std::int64_t kStopPollNs = 50 * rt::kNsPerMs;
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
    : options_(options),
      bus_(bus),
      stage_(options, telemetry),
      node_id_(CheckedNodeId(options.node_id)),
      period_ns_(options.Period_ns()),
      heartbeat_ns_(static_cast<std::int64_t>(std::llround(options.heartbeat_ms * 1e6))),
      start_ns_(rt::MonotonicNowNs()),
      next_heartbeat_ns_(start_ns_),
      command_rx_(kCommandMaxDelta, std::numeric_limits<std::int64_t>::max()) {}

void CanInverterServer::Finish(const char* reason, int exit_code) noexcept {
  done_ = true;
  summary_.exit_reason = reason;
  summary_.exit_code = exit_code;
}

int CanInverterServer::Run() {
  const bool realtime = options_.timing == core::Timing::kRealtime;
  if (!SetUpPlantLoopThread(options_)) {
    Finish("real-time set-up refused", 1);
    return 1;
  }
  if (realtime) {
    RunRealtime();
  } else {
    RunLockstep();
  }
  if (!done_) Finish("stop signal", 0);
  const StageCounters& c = stage_.Counters();
  summary_.periods = stage_.Latest().period;
  summary_.watchdog_trips = c.watchdog_trips;
  summary_.over_current_trips = c.over_current_trips;
  summary_.telemetry_drops = c.telemetry_drops;
  summary_.coast_events = c.coast_events;
  summary_.coast_periods = c.coast_periods;
  summary_.stale_setpoints = c.stale_setpoints;
  if (stage_.failed()) {
    fmt::print(stderr, "bldc-plant: integrator failed at t = {} s: {} (CVODE flag {})\n",
               stage_.Plant().Time_s(), ToString(stage_.plant_status()),
               stage_.Plant().LastCvodeFlag());
  }
  return summary_.exit_code;
}

std::string CanInverterServer::SummaryLine() const {
  return fmt::format(
      "bldc-plant: exit ({}): {} periods, t = {:.6f} s, CAN node {}: {} commands ({} sync "
      "requests), {} rejected by E2E, {} feedbacks, {} fault frames, {} heartbeats sent, {} send "
      "failures, {} encode failures, {} bus-off events, {} watchdog trips, {} over-current trips, "
      "{} telemetry drops, {} late set-points coasted ({} periods), {} stale set-points refused, "
      "{} overruns, max wake latency "
      "{:.1f} us",
      summary_.exit_reason, summary_.periods, stage_.Plant().Time_s(), node_id_, summary_.commands,
      summary_.sync_requests, summary_.e2e_rejected, summary_.feedbacks_sent,
      summary_.fault_frames_sent, summary_.heartbeats_sent, summary_.send_failures,
      summary_.encode_failures, summary_.bus_off_events, summary_.watchdog_trips,
      summary_.over_current_trips, summary_.telemetry_drops, summary_.coast_events,
      summary_.coast_periods, summary_.stale_setpoints, summary_.overruns,
      static_cast<double>(summary_.max_wake_latency_ns) * 1e-3);
}

void CanInverterServer::SendFrame(const CanFrame& f) noexcept {
  const CanStatus s = bus_.Send(f, rt::MonotonicNowNs() + kSendTimeoutNs);
  if (s != CanStatus::kOk && s != CanStatus::kErrorPassive) {
    ++summary_.send_failures;
    OnBusStatus(s);
  }
}

void CanInverterServer::OnBusStatus(CanStatus s) noexcept {
  if (s == CanStatus::kBusOff) {
    if (!bus_off_) ++summary_.bus_off_events;
    bus_off_ = true;
    stage_.Reset();  // off the bus, no set-points can arrive: the safe state
  } else if (IsInterfaceGone(s)) {
    stage_.Reset();
    Finish("CAN interface lost", 1);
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
  const StageSample& x = stage_.Latest();
  const std::uint32_t age_us = SampleTime_us(x) - basis_time_us;
  const auto age_periods =
      static_cast<std::int64_t>(std::llround(static_cast<double>(age_us) / options_.period_us));
  return x.period - age_periods;
}

void CanInverterServer::SendFeedback() noexcept {
  const StageSample& x = stage_.Latest();
  wire::InverterFeedback m;
  m.alive_counter = feedback_counter_;
  m.bridge_enabled = x.bridge_on;
  m.i_A = x.measured.i_A;
  m.theta_rad = x.measured.theta_rad;
  m.omega_rad_s = x.measured.omega_rad_s;
  m.bus_V = options_.bus_V;
  m.u_V = x.u_V;
  m.status = stage_.StatusBits();
  m.sample_time_us = SampleTime_us(x);
  CanFrame f{};
  if (wire::Encode(m, node_id_, f) != wire::CanCodecStatus::kOk) {
    ++summary_.encode_failures;  // a value beyond its field (e.g. |i| > 327 A): not sent
    return;
  }
  ++feedback_counter_;
  SendFrame(f);
  ++summary_.feedbacks_sent;
  stage_.Reported();
}

void CanInverterServer::ReportFaults() noexcept {
  const std::uint32_t bits = stage_.StatusBits();
  if ((bits & ~reported_fault_bits_) != 0) {
    wire::InverterFault m;
    m.alive_counter = fault_counter_++;
    m.fault_bits = bits;
    CanFrame f{};
    wire::Encode(m, node_id_, f);
    SendFrame(f);
    ++summary_.fault_frames_sent;
  }
  reported_fault_bits_ = bits;
}

void CanInverterServer::Housekeeping(std::int64_t now_ns) noexcept {
  if (stage_.CheckWatchdog(now_ns)) ReportFaults();
  if (now_ns >= next_heartbeat_ns_) {
    wire::InverterHeartbeat hb;
    hb.alive_counter = heartbeat_counter_++;
    hb.state = stage_.StatusBits() != 0 ? 3 : (stage_.Latest().bridge_on ? 2 : 1);
    hb.uptime_ms = static_cast<std::uint32_t>(((now_ns - start_ns_) / rt::kNsPerMs) & 0xFFFF'FFFF);
    CanFrame f{};
    wire::Encode(hb, node_id_, f);
    SendFrame(f);
    ++summary_.heartbeats_sent;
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
    ++summary_.e2e_rejected;
    return false;
  }
  ++summary_.commands;
  if (c.sync_request) {
    ++summary_.sync_requests;
    SendFeedback();  // the newest sample, unchanged: answers the probe
    return false;
  }
  if (!c.enable) stage_.ClearLatchedFaults();  // the drive's fault reset
  stage_.Apply(c.u_V, c.enable, c.mode, BasisPeriod(c.basis_time_us), now_ns);
  return true;
}

bool CanInverterServer::StepAndReport() noexcept {
  const bool ok = stage_.Step();
  SendFeedback();
  ReportFaults();
  if (!ok) {
    Finish("integrator failure", 1);
    return false;
  }
  if (options_.max_periods > 0 && stage_.Latest().period >= options_.max_periods) {
    Finish("max periods", 0);
  }
  return true;
}

void CanInverterServer::Poll() noexcept {
  for (int k = 0; k < kMaxFramesPerPeriod && !done_; ++k) {
    CanFrame f{};
    const CanStatus s = bus_.Receive(f, rt::MonotonicNowNs());
    if (s != CanStatus::kOk) {
      if (s != CanStatus::kTimeout) OnBusStatus(s);
      break;
    }
    bus_off_ = false;
    if (OnFrame(f, rt::MonotonicNowNs())) StepAndReport();
  }
  Housekeeping(rt::MonotonicNowNs());
}

void CanInverterServer::RunLockstep() noexcept {
  while (!done_ && !rt::StopRequested()) {
    const std::int64_t now_ns = rt::MonotonicNowNs();
    const std::int64_t deadline_ns =
        std::min({now_ns + kStopPollNs, stage_.WatchdogDeadline_ns(), next_heartbeat_ns_});
    CanFrame f{};
    const CanStatus s = bus_.Receive(f, deadline_ns);
    const std::int64_t received_ns = rt::MonotonicNowNs();
    if (s == CanStatus::kOk) {
      bus_off_ = false;
      stage_.CheckWatchdog(received_ns);  // a set-point after a long gap still counts as a trip
      if (OnFrame(f, received_ns)) StepAndReport();
    } else if (s != CanStatus::kTimeout && s != CanStatus::kInvalidFrame) {
      OnBusStatus(s);
      if (s == CanStatus::kBusOff) {
        const timespec pause{0, 1'000'000};  // a bus-off bus returns at once: do not spin
        nanosleep(&pause, nullptr);
      }
    }
    Housekeeping(rt::MonotonicNowNs());
  }
}

void CanInverterServer::RunRealtime() noexcept {
  rt::PeriodicTimer timer(period_ns_);
  timer.Start(rt::MonotonicNowNs() + period_ns_);
  while (!done_ && !rt::StopRequested()) {
    const rt::WakeInfo wake = timer.WaitNext();
    summary_.overruns = timer.overruns();
    summary_.max_wake_latency_ns = std::max(summary_.max_wake_latency_ns, wake.latency_ns);
    for (int k = 0; k < kMaxFramesPerPeriod; ++k) {
      CanFrame f{};
      const CanStatus s = bus_.Receive(f, wake.woke_ns);  // only what is queued
      if (s != CanStatus::kOk) {
        if (s != CanStatus::kTimeout && s != CanStatus::kInvalidFrame) OnBusStatus(s);
        break;
      }
      bus_off_ = false;
      OnFrame(f, rt::MonotonicNowNs());  // the newest set-point stays applied
    }
    if (done_) return;
    Housekeeping(rt::MonotonicNowNs());
    if (!StepAndReport()) return;
  }
}

}  // namespace bldc::plant::app
