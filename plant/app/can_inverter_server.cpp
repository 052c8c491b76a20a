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
constexpr std::int64_t kCanSendTimeoutNs = 2 * rt::kNsPerMs;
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

/// A whole number of µs in [1, 2^32): the library counts set-point ages in periods of it.
std::uint32_t CheckedPeriod_us(double period_us) {
  if (!(period_us >= 1.0 && period_us < 4294967296.0) || period_us != std::floor(period_us)) {
    throw std::invalid_argument(
        fmt::format("a CAN inverter's period must be a whole number of µs, got {}", period_us));
  }
  return static_cast<std::uint32_t>(period_us);
}

/// Microseconds of a duration in ms, clamped to what the library's config holds.
std::uint32_t Ms_to_us(double ms) {
  const double us = std::round(ms * 1e3);
  return us <= 0.0 ? 0u : static_cast<std::uint32_t>(std::min(us, 4294967295.0));
}

bldc_inv_config LibraryConfig(const PlantAppOptions& o, std::uint8_t node_id) {
  bldc_inv_config c{};
  bldc_inv_default_config(&c, node_id);
  c.period_us = CheckedPeriod_us(o.period_us);
  c.hold_periods = static_cast<std::uint32_t>(std::clamp<std::int64_t>(o.hold_periods, 0, 1 << 30));
  c.watchdog_us = static_cast<std::uint32_t>(std::clamp<std::int64_t>(
      o.Watchdog_ns() / 1000, 0, std::numeric_limits<std::uint32_t>::max()));
  c.trip_current_A = static_cast<float>(o.trip_current_A);
  c.heartbeat_us = Ms_to_us(o.heartbeat_ms);
  c.command_max_delta = kCommandMaxDelta;
  return c;
}

/// The Feedback clock of a sample: plant time in µs, wrapped to 32 bits.
std::uint32_t SampleTime_us(const StageSample& x) noexcept {
  const double t_us = std::round(x.measured.t_s * 1e6);
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(static_cast<std::int64_t>(t_us)) &
                                    0xFFFF'FFFFu);
}

bldc_inv_frame ToLibrary(const CanFrame& f) noexcept {
  bldc_inv_frame out{};
  out.id = f.id;
  out.extended = f.extended;
  out.fd = f.fd;
  out.brs = f.brs;
  out.len = std::min<std::uint8_t>(f.len, BLDC_INV_FRAME_MAX_BYTES);
  std::copy_n(f.data.begin(), out.len, out.data);
  return out;
}

CanFrame FromLibrary(const bldc_inv_frame& f) noexcept {
  CanFrame out{};
  out.id = f.id;
  out.extended = f.extended;
  out.fd = f.fd;
  out.brs = f.brs;
  out.len = f.len;
  std::copy_n(f.data, f.len, out.data.begin());
  return out;
}

}  // namespace

PlantAppOptions CanInverterServer::StageOptions(const PlantAppOptions& options) {
  PlantAppOptions o = options;
  o.watchdog_ms = 0.0;
  o.trip_current_A = 0.0;
  o.hold_periods = 0;
  return o;
}

CanInverterServer::CanInverterServer(const PlantAppOptions& options, transport::CanBus& bus,
                                     TruthQueue* telemetry)
    : loop_(StageOptions(options), telemetry), bus_(bus), node_id_(CheckedNodeId(options.node_id)) {
  const bldc_inv_config config = LibraryConfig(options, node_id_);
  bldc_inv_port port{};
  port.ctx = this;
  port.send = &CanInverterServer::PortSend;
  port.now_us = &CanInverterServer::PortNow_us;
  port.set_bridge = &CanInverterServer::PortSetBridge;
  port.read_sample = &CanInverterServer::PortReadSample;
  if (bldc_inv_init(&inverter_, &config, &port) != BLDC_INV_INIT_OK) {
    throw std::invalid_argument(fmt::format(
        "the inverter library refused its configuration (node {}, period {} µs, trip {} A)",
        config.node_id, config.period_us, config.trip_current_A));
  }
}

bool CanInverterServer::PortSend(void* ctx, const bldc_inv_frame* frame) {
  auto* self = static_cast<CanInverterServer*>(ctx);
  const CanStatus s =
      self->bus_.Send(FromLibrary(*frame), rt::MonotonicNowNs() + kCanSendTimeoutNs);
  if (s == CanStatus::kOk || s == CanStatus::kErrorPassive) return true;
  if (self->pending_bus_status_ == CanStatus::kOk) self->pending_bus_status_ = s;
  return false;
}

std::uint64_t CanInverterServer::PortNow_us(void* /*ctx*/) {
  return static_cast<std::uint64_t>(rt::MonotonicNowNs() / 1000);
}

void CanInverterServer::PortSetBridge(void* ctx, const bldc_inv_bridge* bridge) {
  auto* self = static_cast<CanInverterServer*>(ctx);
  PowerStage& stage = self->loop_.Stage();
  const core::PhaseArray u_V{bridge->u_V[0], bridge->u_V[1], bridge->u_V[2]};
  // The stage's guard is off: this only holds the voltage (or opens the bridge) and restarts
  // the noise statistics on a change of the drive's mode.
  stage.Apply(u_V, bridge->closed, static_cast<wire::DriveModeCode>(bridge->drive_mode),
              stage.Latest().period, rt::MonotonicNowNs());
}

void CanInverterServer::PortReadSample(void* ctx, bldc_inv_sample* out) {
  const auto* self = static_cast<const CanInverterServer*>(ctx);
  const PowerStage& stage = self->loop_.Stage();
  const StageSample& x = stage.Latest();
  constexpr double kTwoPi = 6.283185307179586;
  double theta = std::fmod(x.measured.theta_rad, kTwoPi);  // in double, before the float
  if (theta < 0.0) theta += kTwoPi;
  out->bridge_closed = x.bridge_on;  // what drove the period: the delay line's, not the newest
  for (std::size_t k = 0; k < 3; ++k) {
    out->u_V[k] = static_cast<float>(x.u_V[k]);
    out->i_A[k] = static_cast<float>(x.measured.i_A[k]);
  }
  out->theta_rad = static_cast<float>(theta);
  out->omega_rad_s = static_cast<float>(x.measured.omega_rad_s);
  out->bus_V = static_cast<float>(self->loop_.Options().bus_V);
  out->sample_time_us = SampleTime_us(x);
  out->hw_fault_bits = stage.failed() ? BLDC_INV_STATUS_HW_FAULT : 0u;
}

CanInverterSummary CanInverterServer::Summary() const noexcept {
  CanInverterSummary s{};
  static_cast<PlantLoopSummary&>(s) = loop_.Summary();
  FillProtectionCounters(s);
  const bldc_inv_counters& c = *bldc_inv_get_counters(&inverter_);
  s.commands = c.commands;
  s.sync_requests = c.sync_requests;
  s.e2e_rejected = c.e2e_rejected;
  s.feedbacks_sent = c.feedbacks_sent;
  s.fault_frames_sent = c.fault_frames_sent;
  s.heartbeats_sent = c.heartbeats_sent;
  s.send_failures = c.send_failures;
  s.encode_failures = c.encode_failures;
  s.bus_off_events = bus_off_events_;
  return s;
}

void CanInverterServer::FillProtectionCounters(PlantLoopSummary& s) const noexcept {
  const bldc_inv_counters& c = *bldc_inv_get_counters(&inverter_);
  s.watchdog_trips = c.watchdog_trips;
  s.over_current_trips = c.over_current_trips;
  s.coast_events = c.coast_events;
  s.coast_periods = c.coast_periods;
  s.stale_setpoints = c.stale_setpoints;
}

std::string CanInverterServer::SummaryLine() const {
  const CanInverterSummary s = Summary();
  return loop_.SummaryLine(fmt::format(
      "CAN node {}: {} commands ({} sync requests), {} rejected by E2E, {} feedbacks, {} fault "
      "frames, {} heartbeats sent, {} send failures, {} encode failures, {} bus-off events, {} "
      "watchdog trips, {} over-current trips, {} telemetry drops, ",
      node_id_, s.commands, s.sync_requests, s.e2e_rejected, s.feedbacks_sent, s.fault_frames_sent,
      s.heartbeats_sent, s.send_failures, s.encode_failures, s.bus_off_events, s.watchdog_trips,
      s.over_current_trips, s.telemetry_drops));
}

void CanInverterServer::OnBusStatus(CanStatus s) noexcept {
  if (s == CanStatus::kBusOff) {
    if (!bus_off_) ++bus_off_events_;
    bus_off_ = true;
    bldc_inv_link_lost(&inverter_);  // off the bus, no set-points can arrive: the safe state
  } else if (IsInterfaceGone(s)) {
    bldc_inv_link_lost(&inverter_);
    loop_.Finish("CAN interface lost", 1);
  }
}

void CanInverterServer::AfterLibraryCall() noexcept {
  const CanStatus s = pending_bus_status_;
  pending_bus_status_ = CanStatus::kOk;
  if (s != CanStatus::kOk) OnBusStatus(s);
}

std::int64_t CanInverterServer::NextDeadline_ns() const noexcept {
  const std::uint64_t t_us = bldc_inv_next_deadline_us(&inverter_);
  constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / 1000);
  return t_us >= kMax ? std::numeric_limits<std::int64_t>::max()
                      : static_cast<std::int64_t>(t_us) * 1000;
}

void CanInverterServer::Housekeeping(std::int64_t /*now_ns*/,
                                     bool /*stage_watchdog_tripped*/) noexcept {
  bldc_inv_service(&inverter_);
  AfterLibraryCall();
}

void CanInverterServer::Report(std::int64_t /*service_start_ns*/, bool /*wait*/) noexcept {
  bldc_inv_on_period(&inverter_);
  AfterLibraryCall();
}

bool CanInverterServer::OnFrame(const CanFrame& f) noexcept {
  if (f.error_frame) return false;
  const bldc_inv_frame frame = ToLibrary(f);
  const bldc_inv_rx rx = bldc_inv_on_frame(&inverter_, &frame);
  AfterLibraryCall();
  return rx == BLDC_INV_RX_SETPOINT || rx == BLDC_INV_RX_STALE;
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
    if (OnFrame(f)) loop_.StepAndReport(*this, 0, true);
  }
  Housekeeping(rt::MonotonicNowNs(), false);
}

void CanInverterServer::ServeLockstep(std::int64_t /*now_ns*/, std::int64_t deadline_ns) noexcept {
  CanFrame f{};
  const CanStatus s = bus_.Receive(f, deadline_ns);
  if (s == CanStatus::kOk) {
    bus_off_ = false;
    const std::int64_t received_ns = rt::MonotonicNowNs();
    if (OnFrame(f)) loop_.StepAndReport(*this, received_ns, true);
  } else if (s != CanStatus::kTimeout && s != CanStatus::kInvalidFrame) {
    OnBusStatus(s);
    if (s == CanStatus::kBusOff) {
      const timespec pause{0, 1'000'000};  // a bus-off bus returns at once: do not spin
      nanosleep(&pause, nullptr);
    }
  }
  Housekeeping(rt::MonotonicNowNs(), false);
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
    OnFrame(f);  // the newest set-point stays applied
  }
}

}  // namespace bldc::plant::app
