#include "bldc/drivers/emulator_driver.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "bldc/rt/clock.hpp"

namespace bldc::drivers {
namespace {

bool AllFinite(const core::PhaseArray& u) noexcept {
  return std::all_of(u.begin(), u.end(), [](double v) { return std::isfinite(v); });
}

}  // namespace

EmulatorDriver::EmulatorDriver(EmulatorDriverConfig config) : config_(std::move(config)) {}

void EmulatorDriver::Open() {
  const std::int64_t start_ns = rt::MonotonicNowNs();
  socket_ = transport::SeqpacketSocket::Connect(config_.socket_path, config_.connect_timeout_ns);

  std::size_t n = 0;
  int ring_fd = -1;
  const transport::SocketStatus s =
      socket_.ReceiveWithFd(rx_, n, ring_fd, start_ns + config_.connect_timeout_ns);
  ring_ = transport::LockstepRing();
  via_ring_ = false;
  if (ring_fd >= 0) {
    if (s == transport::SocketStatus::kOk && config_.use_ring &&
        config_.timing == core::Timing::kLockstep) {
      ring_ = transport::LockstepRing::Map(ring_fd);  // owns ring_fd from here
    } else {
      ::close(ring_fd);
    }
  }
  if (s != transport::SocketStatus::kOk) {
    socket_.Close();
    throw std::runtime_error("emulator at " + config_.socket_path +
                             ": no Hello after connecting (" + ToString(s) + ")");
  }
  wire::HelloFrame hello;
  const wire::DecodeStatus d = Decode(std::span<const std::byte>(rx_.data(), n), hello);
  if (d != wire::DecodeStatus::kOk) {
    socket_.Close();
    throw std::runtime_error("emulator at " + config_.socket_path + ": bad Hello (" + ToString(d) +
                             ", " + std::to_string(n) + " bytes)");
  }
  if (hello.timing != config_.timing) {
    socket_.Close();
    throw std::runtime_error("emulator at " + config_.socket_path + " runs " +
                             std::string(core::ToString(hello.timing)) +
                             " timing, the drive expects " +
                             std::string(core::ToString(config_.timing)));
  }
  hello_ = hello;
  open_ = true;
  link_lost_ = false;
  last_mode_ = DriveModeCode::kIdle;
  next_sequence_ = 1;
  last_written_sequence_ = 0;
  answer_consumed_ = false;
  have_sample_ = false;
  last_sample_ns_ = 0;
  stall_held_total_ms_ = stall_held_max_ms_ = 0.0;
  stalls_absorbed_ = 0;
  last_returned_sample_ = 0;
  last_timed_command_ = 0;
  pending_ = {};
  link_.Reset();
  link_.SetConnected(true);
  stats_ = EmulatorLinkStats{};
}

DriverStatus EmulatorDriver::LinkLost() noexcept {
  link_lost_ = true;
  link_.SetConnected(false);
  socket_.Close();
  return DriverStatus::kLinkLost;
}

DriverStatus EmulatorDriver::Enable() noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  if (link_lost_) return DriverStatus::kLinkLost;
  link_.Enable();
  return DriverStatus::kOk;
}

DriverStatus EmulatorDriver::Disable() noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  link_.Disable();
  if (link_lost_) return DriverStatus::kLinkLost;
  if (config_.timing == core::Timing::kLockstep)
    return DriverStatus::kOk;  // the next Write carries it
  wire::CommandFrame f;
  f.sequence = next_sequence_++;
  f.basis_sequence = last_returned_sample_;  // what the caller last saw
  f.mode = last_mode_;
  return SendCommand(f);
}

DriverStatus EmulatorDriver::Write(const core::PhaseArray& u_V, DriveModeCode mode) noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  if (link_lost_) return DriverStatus::kLinkLost;
  if (!AllFinite(u_V)) return DriverStatus::kInvalidArgument;
  wire::CommandFrame f;
  f.sequence = next_sequence_++;
  f.basis_sequence = last_returned_sample_;  // what the caller last saw
  f.u_V = link_.enabled() ? u_V : core::PhaseArray{0.0, 0.0, 0.0};
  f.enable = link_.enabled();
  f.mode = mode;
  last_mode_ = mode;
  return SendCommand(f);
}

DriverStatus EmulatorDriver::RequestShutdown(std::int64_t deadline_ns) noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  if (link_lost_) return DriverStatus::kLinkLost;
  wire::CommandFrame f;
  f.sequence = next_sequence_++;
  f.basis_sequence = last_returned_sample_;  // what the caller last saw
  f.shutdown = true;
  f.mode = last_mode_;
  return SendCommand(f, deadline_ns);
}

/// deadline_ns 0: never wait (the real-time calls); otherwise wait for room until then.
DriverStatus EmulatorDriver::SendCommand(const wire::CommandFrame& command,
                                         std::int64_t deadline_ns) noexcept {
  wire::CommandFrame f = command;
  const bool take_ring = ring_.IsOpen() && !via_ring_;
  f.via_ring = take_ring;
  Encode(f, tx_);
  const std::int64_t now_ns = rt::MonotonicNowNs();
  transport::SocketStatus sent = transport::SocketStatus::kOk;
  if (via_ring_) {
    sent = ring_.Post(transport::LockstepRing::Box::kCommand, tx_)
               ? transport::SocketStatus::kOk
               : transport::SocketStatus::kError;
  } else {
    sent = deadline_ns > 0 ? socket_.Send(tx_, deadline_ns) : socket_.TrySend(tx_);
    if (sent == transport::SocketStatus::kOk && take_ring) via_ring_ = true;
  }
  switch (sent) {
    case transport::SocketStatus::kOk:
      break;
    case transport::SocketStatus::kWouldBlock:
    case transport::SocketStatus::kTimeout:
      ++stats_.send_drops;
      return DriverStatus::kTimeout;
    default:
      return LinkLost();
  }
  link_.CountCommandSent();
  pending_[f.sequence % kPendingSlots] = PendingWrite{f.sequence, now_ns};
  if (config_.timing == core::Timing::kLockstep && !f.shutdown) {
    last_written_sequence_ = f.sequence;
    answer_consumed_ = false;
  }
  return DriverStatus::kOk;
}

void EmulatorDriver::NoteRoundTrip(const wire::SampleFrame& s, std::int64_t received_ns) noexcept {
  const std::uint64_t c = s.command_sequence;
  if (c == 0 || c <= last_timed_command_) return;
  const PendingWrite& p = pending_[c % kPendingSlots];
  if (p.sequence != c) return;
  last_timed_command_ = c;
  const double rtt_us = static_cast<double>(received_ns - p.sent_ns) * 1e-3;
  const double transport_us = rtt_us - static_cast<double>(s.service_ns) * 1e-3;
  link_.CountRoundTrip(rtt_us);
  stats_.transport_last_us = transport_us;
  stats_.transport_sum_us += transport_us;
  stats_.transport_max_us = std::max(stats_.transport_max_us, transport_us);
}

DriverStatus EmulatorDriver::Deliver(const wire::SampleFrame& s, Feedback& out) noexcept {
  out.measurement = s.measured;
  // What the emulator actually held over the period ending here (a real-time command takes
  // effect at the next period start, a dropped one never): the identifier integrates this.
  out.measurement.u_applied_valid = true;
  out.measurement.u_applied_V = s.u_V;
  out.sample_utime = rt::RealtimeNowUs();
  out.sequence = static_cast<std::int64_t>(s.sequence);
  out.peer_status = s.status;
  out.bridge_enabled = (s.flags & wire::kSampleBridgeEnabled) != 0;
  out.has_truth = true;
  out.truth = s.truth;
  out.tau_load_Nm = s.tau_load_Nm;
  out.after_stall = (s.flags & wire::kSampleAfterStall) != 0;
  out.stall_ns = s.stall_ns;
  if (out.after_stall) {
    const double held_ms = static_cast<double>(s.stall_ns) * 1e-6;
    stall_held_total_ms_ += held_ms;
    stall_held_max_ms_ = std::max(stall_held_max_ms_, held_ms);
  }
  stalls_absorbed_ = s.stalls_absorbed;
  last_sample_ns_ = rt::MonotonicNowNs();
  link_.CountSample(out.bridge_enabled);
  stats_.last_sample = s;
  have_sample_ = true;
  last_returned_sample_ = s.sequence;
  if ((s.status & wire::kStatusFaultMask) != 0) {
    ++stats_.peer_faults;
    return DriverStatus::kPeerFault;
  }
  return DriverStatus::kOk;
}

DriverStatus EmulatorDriver::Read(Feedback& out, std::int64_t deadline_ns) noexcept {
  if (!open_) return DriverStatus::kNotOpen;
  if (link_lost_) return DriverStatus::kLinkLost;
  return config_.timing == core::Timing::kLockstep ? ReadLockstep(out, deadline_ns)
                                                   : ReadNext(out, deadline_ns);
}

DriverStatus EmulatorDriver::ReadLockstep(Feedback& out, std::int64_t deadline_ns) noexcept {
  if (answer_consumed_) return DriverStatus::kNoNewSample;
  std::size_t n = 0;
  const std::int64_t spin_until_ns =
      config_.spin_ns > 0 ? rt::MonotonicNowNs() + config_.spin_ns : 0;
  switch (via_ring_ ? ReceiveFromRing(n, deadline_ns, spin_until_ns)
                    : socket_.Receive(rx_, n, deadline_ns, spin_until_ns)) {
    case transport::SocketStatus::kOk:
      break;
    case transport::SocketStatus::kTimeout:
      link_.CountTimeout();
      return DriverStatus::kTimeout;
    case transport::SocketStatus::kTruncated:
      link_.CountProtocolError();
      return DriverStatus::kProtocolError;
    default:
      return LinkLost();
  }
  const std::int64_t received_ns = rt::MonotonicNowNs();
  wire::SampleFrame s;
  if (Decode(std::span<const std::byte>(rx_.data(), n), s) != wire::DecodeStatus::kOk ||
      s.command_sequence != last_written_sequence_) {
    link_.CountProtocolError();
    return DriverStatus::kProtocolError;
  }
  answer_consumed_ = true;
  NoteRoundTrip(s, received_ns);
  return Deliver(s, out);
}

transport::SocketStatus EmulatorDriver::ReceiveFromRing(std::size_t& n, std::int64_t deadline_ns,
                                                        std::int64_t spin_until_ns) noexcept {
  for (;;) {
    const std::int64_t slice_end_ns =
        std::min(deadline_ns, rt::MonotonicNowNs() + transport::LockstepRing::kPeerCheckNs);
    const transport::SocketStatus s =
        ring_.Wait(transport::LockstepRing::Box::kSample, rx_, n, slice_end_ns, spin_until_ns);
    if (s != transport::SocketStatus::kTimeout) return s;
    // The socket only carries the emulator's end (EOF) now.
    std::size_t m = 0;
    const transport::SocketStatus t = socket_.TryReceive(rx_, m);
    if (t == transport::SocketStatus::kOk || t == transport::SocketStatus::kTruncated) {
      return transport::SocketStatus::kTruncated;  // counted as a protocol error
    }
    if (t != transport::SocketStatus::kWouldBlock) return t;
    if (slice_end_ns >= deadline_ns) return transport::SocketStatus::kTimeout;
    spin_until_ns = 0;
  }
}

DriverStatus EmulatorDriver::ReadNext(Feedback& out, std::int64_t deadline_ns) noexcept {
  std::size_t n = 0;
  transport::SocketStatus st = socket_.TryReceive(rx_, n);
  const bool waiting = st != transport::SocketStatus::kWouldBlock;  // there before the call
  if (!waiting) st = socket_.Receive(rx_, n, deadline_ns, 0);
  if (st != transport::SocketStatus::kTimeout) {
    if (st == transport::SocketStatus::kTruncated) {
      link_.CountProtocolError();
      return DriverStatus::kProtocolError;
    }
    if (st != transport::SocketStatus::kOk) return LinkLost();
    wire::SampleFrame s;
    if (Decode(std::span<const std::byte>(rx_.data(), n), s) != wire::DecodeStatus::kOk ||
        (have_sample_ && s.sequence <= last_returned_sample_)) {
      link_.CountProtocolError();  // malformed, or not after the last one: never reordered
      return DriverStatus::kProtocolError;
    }
    NoteRoundTrip(s, rt::MonotonicNowNs());
    if (have_sample_) stats_.samples_lost += s.sequence - last_returned_sample_ - 1;
    out.waiting_at_read = waiting;
    return Deliver(s, out);
  }
  if (hello_.stall_absorb_ns > 0 && have_sample_) {
    const std::int64_t silent_ns = rt::MonotonicNowNs() - last_sample_ns_;
    if (silent_ns >= hello_.stall_absorb_ns && silent_ns <= hello_.stall_limit_ns) {
      return DriverStatus::kPeerHolding;
    }
  }
  return DriverStatus::kNoNewSample;
}

LinkHealth EmulatorDriver::Health() const noexcept {
  LinkHealth h = link_.Health();
  h.frames_lost = stats_.samples_lost;
  h.stalls_absorbed = stalls_absorbed_;
  h.stall_held_total_ms = stall_held_total_ms_;
  h.stall_held_max_ms = stall_held_max_ms_;
  return h;
}

EmulatorLinkStats EmulatorDriver::Stats() const noexcept {
  EmulatorLinkStats s = stats_;
  s.round_trips = link_.round_trips();
  s.round_trip_sum_us = link_.round_trip_sum_us();
  return s;
}

}  // namespace bldc::drivers
