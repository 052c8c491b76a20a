#include "emulator_server.hpp"

#include <fmt/core.h>
#include <time.h>  // NOLINT(modernize-deprecated-headers): POSIX nanosleep, not in <ctime>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "bldc/rt/clock.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace bldc::plant::app {
namespace {

using transport::SocketStatus;

/// Bound on blocking sends to the drive (Hello, lockstep answers).
constexpr std::int64_t kSocketSendTimeoutNs = 500 * rt::kNsPerMs;
/// Commands drained per real-time period at most (the rest waits a period).
constexpr int kMaxCommandsPerPeriod = 64;

wire::WireNoiseMode WireNoise(NoiseMode m) noexcept {
  switch (m) {
    case NoiseMode::kNone:
      return wire::WireNoiseMode::kNone;
    case NoiseMode::kAbsolute:
      return wire::WireNoiseMode::kAbsolute;
    case NoiseMode::kSnr:
      return wire::WireNoiseMode::kSnr;
  }
  return wire::WireNoiseMode::kNone;
}

}  // namespace

EmulatorServer::EmulatorServer(const PlantAppOptions& options, TruthQueue* telemetry)
    : loop_(options, telemetry),
      listener_(options.socket_path),
      period_s_(options.Period_s()),
      period_ns_(options.Period_ns()),
      watchdog_ns_(options.Watchdog_ns()),
      spin_ns_(options.Spin_ns()),
      stall_absorb_periods_(options.StallAbsorb_ns() > 0 ? options.stall_absorb_periods : 0),
      stall_limit_ns_(options.StallLimit_ns()) {
  // Injected frame faults act on socket messages: with them the ring is not offered.
  if (options.timing == core::Timing::kLockstep && options.shared_memory &&
      options.injections.empty()) {
    ring_ = transport::LockstepRing::Create();
  }
}

std::string EmulatorServer::SummaryLine() const {
  const PlantLoopSummary& s = loop_.Summary();
  return loop_.SummaryLine(fmt::format(
      "{} connections, {} commands, {} watchdog trips, {} telemetry drops, {} send drops, {} "
      "protocol errors, {} bad commands, {} injected faults, {} host stalls absorbed ({} of "
      "the drive, {} own; {:.1f} ms held in all, longest {:.1f} ms; {} beyond the limit), ",
      counters_.connections, counters_.commands, s.watchdog_trips, s.telemetry_drops,
      counters_.send_drops, counters_.protocol_errors, s.bad_commands, counters_.injected,
      counters_.drive_stalls + counters_.own_stalls, counters_.drive_stalls, counters_.own_stalls,
      static_cast<double>(counters_.stall_total_ns) * 1e-6,
      static_cast<double>(counters_.stall_max_ns) * 1e-6, counters_.stalls_beyond_limit));
}

bool EmulatorServer::WaitForDrive() noexcept {
  while (!rt::StopRequested()) {
    const SocketStatus s = listener_.Accept(drive_, rt::MonotonicNowNs() + PlantLoop::kStopPollNs);
    if (s == SocketStatus::kOk) return true;
    if (s == SocketStatus::kError) {
      loop_.Finish("accept failed", 1);
      return false;
    }
  }
  return false;
}

bool EmulatorServer::StartRealtime() noexcept {
  if (!WaitForDrive()) return false;
  Greet();
  return true;
}

void EmulatorServer::Greet() noexcept {
  connected_ = true;
  ++counters_.connections;
  last_command_seq_ = 0;
  loop_.Stage().Reset();
  wire::HelloFrame h;
  const PlantConfig& c = loop_.Stage().Plant().Config();
  h.params = c.params;
  h.period_s = period_s_;
  h.period_ns = period_ns_;
  h.timing = loop_.Options().timing;
  h.noise_mode = WireNoise(c.noise.mode);
  h.snr_db = c.noise.snr_db;
  h.sigma_i_A = c.noise.sigma_i_A;
  h.sigma_omega_rad_s = c.noise.sigma_omega_rad_s;
  h.sigma_theta_rad = c.noise.sigma_theta_rad;
  h.seed = c.noise.seed;
  h.load_constant_Nm = c.load.constant_Nm;
  h.watchdog_ns = watchdog_ns_;
  h.t_s = loop_.Stage().Plant().Time_s();
  h.stall_absorb_ns = stall_absorb_periods_ * period_ns_;
  h.stall_limit_ns = stall_absorb_periods_ > 0 ? stall_limit_ns_ : 0;
  ResetStalls();
  wire::Encode(h, hello_tx_);
  const std::int64_t now_ns = rt::MonotonicNowNs();
  via_ring_ = false;
  if (ring_.IsOpen()) ring_.Reset();
  const SocketStatus sent =
      ring_.IsOpen() ? drive_.SendWithFd(hello_tx_, ring_.Fd(), now_ns + kSocketSendTimeoutNs)
                     : drive_.Send(hello_tx_, now_ns + kSocketSendTimeoutNs);
  if (sent != SocketStatus::kOk) {
    Disconnect();
    return;
  }
  // The newest sample again (not a new Sample(): that would draw noise), answering "command 0".
  if (SendSample(now_ns, true) != SocketStatus::kOk) Disconnect();
}

void EmulatorServer::Disconnect() noexcept {
  drive_.Close();
  connected_ = false;
  via_ring_ = false;
  loop_.Stage().Reset();
  last_command_seq_ = 0;
  ResetStalls();
}

void EmulatorServer::ResetStalls() noexcept {
  last_command_ns_ = 0;
  silent_periods_ = 0;
  last_stepped_ns_ = 0;
  holding_ = held_since_step_ = gave_up_ = false;
  unreported_stall_ns_ = 0;
  connection_stalls_ = 0;
}

void EmulatorServer::NoteStall(std::int64_t held_ns) noexcept {
  counters_.stall_total_ns += held_ns;
  counters_.stall_max_ns = std::max(counters_.stall_max_ns, held_ns);
  unreported_stall_ns_ += held_ns;
  ++connection_stalls_;
}

bool EmulatorServer::HoldTime(std::int64_t now_ns, const rt::WakeInfo& wake) noexcept {
  if (stall_absorb_periods_ == 0 || !connected_ || last_command_ns_ == 0) {
    last_stepped_ns_ = wake.woke_ns;
    return false;
  }
  if (!gave_up_ && silent_periods_ >= stall_absorb_periods_) {
    if (now_ns - last_command_ns_ <= stall_limit_ns_) {
      holding_ = held_since_step_ = true;
      return true;
    }
    gave_up_ = true;  // a drive this silent is not a host stall: the watchdog decides
    ++counters_.stalls_beyond_limit;
  }
  holding_ = false;
  // The time since the newest stepped period beyond one period was not simulated: a stall,
  // the drive's (held periods) or the emulator's own (this period woke that late; the
  // timer's missed_slots would not do: it reports a late wake-up at the wake after it).
  const std::int64_t gap_ns =
      last_stepped_ns_ > 0 ? wake.woke_ns - last_stepped_ns_ - period_ns_ : 0;
  if (held_since_step_ && !gave_up_) {
    ++counters_.drive_stalls;
    NoteStall(std::max<std::int64_t>(gap_ns, period_ns_));
  } else if (gap_ns >= stall_absorb_periods_ * period_ns_) {
    ++counters_.own_stalls;
    NoteStall(gap_ns);
    // Its own stall is not the drive's silence: when no command happened to wait in the socket,
    // the watchdog would otherwise trip on the time this process did not run.
    loop_.Stage().ExcuseOwnStall(gap_ns);
  }
  held_since_step_ = false;
  last_stepped_ns_ = wake.woke_ns;
  return false;
}

void EmulatorServer::ApplyCommand(const wire::CommandFrame& c, std::int64_t now_ns) noexcept {
  ++counters_.commands;
  last_command_seq_ = c.sequence;
  last_command_ns_ = now_ns;
  silent_periods_ = 0;
  gave_up_ = false;
  loop_.Stage().Apply(c.u_V, c.enable, c.mode, static_cast<std::int64_t>(c.basis_sequence), now_ns);
}

void EmulatorServer::InjectIntoSample() noexcept {
  const auto period = static_cast<std::int64_t>(sample_.sequence);
  for (const Injection& in : loop_.Options().injections) {
    if (in.kind == Injection::Kind::kStuck && period == in.period && !stuck_) {
      stuck_ = true;
      stuck_measured_ = sample_.measured;
      ++counters_.injected;
    }
    if (period != in.period) continue;
    if (in.kind == Injection::Kind::kNan) {
      sample_.measured.i_A[0] = std::numeric_limits<double>::quiet_NaN();
      ++counters_.injected;
    } else if (in.kind == Injection::Kind::kSpike) {
      sample_.measured.i_A[0] += in.value;
      ++counters_.injected;
    }
  }
  if (stuck_) sample_.measured = stuck_measured_;
}

const Injection* EmulatorServer::FrameInjection() const noexcept {
  const auto period = static_cast<std::int64_t>(sample_.sequence);
  for (const Injection& in : loop_.Options().injections) {
    if (in.period != period) continue;
    if (in.kind == Injection::Kind::kDrop || in.kind == Injection::Kind::kDuplicate ||
        in.kind == Injection::Kind::kDelay || in.kind == Injection::Kind::kCorrupt) {
      return &in;
    }
  }
  return nullptr;
}

SocketStatus EmulatorServer::SendSample(std::int64_t service_start_ns, bool wait) noexcept {
  const StageSample& x = loop_.Stage().Latest();
  sample_.sequence = static_cast<std::uint64_t>(x.period);
  sample_.measured = x.measured;
  sample_.truth = x.truth;
  sample_.tau_load_Nm = x.tau_load_Nm;
  sample_.u_V = x.u_V;
  sample_.flags = x.bridge_on ? wire::kSampleBridgeEnabled : std::uint8_t{0};
  if (unreported_stall_ns_ > 0) sample_.flags |= wire::kSampleAfterStall;
  sample_.stall_ns = unreported_stall_ns_;
  sample_.stalls_absorbed = connection_stalls_;
  sample_.status = loop_.Stage().StatusBits();
  if (!loop_.Options().injections.empty()) InjectIntoSample();
  sample_.overruns = static_cast<std::uint64_t>(loop_.Summary().overruns);
  sample_.command_sequence = last_command_seq_;  // the command held over the period (0: none)
  const std::int64_t now_ns = rt::MonotonicNowNs();
  sample_.service_ns = now_ns - service_start_ns;
  wire::Encode(sample_, sample_tx_);
  const Injection* inject = loop_.Options().injections.empty() ? nullptr : FrameInjection();
  int copies = 1;
  if (inject != nullptr) {
    ++counters_.injected;
    switch (inject->kind) {
      case Injection::Kind::kDrop:
        return SocketStatus::kOk;  // "sent", never arrives
      case Injection::Kind::kDuplicate:
        copies = 2;
        break;
      case Injection::Kind::kCorrupt:
        sample_tx_[0] ^= std::byte{0xFF};
        break;  // bad magic
      case Injection::Kind::kDelay: {
        const auto ns = static_cast<std::int64_t>(inject->value * 1e6);
        const timespec pause{static_cast<time_t>(ns / rt::kNsPerS),
                             static_cast<long>(ns % rt::kNsPerS)};
        nanosleep(&pause, nullptr);
        break;
      }
      default:
        break;
    }
  }
  SocketStatus s = SocketStatus::kOk;
  for (int k = 0; k < copies && s == SocketStatus::kOk; ++k) {
    const std::int64_t t_ns = rt::MonotonicNowNs();
    if (via_ring_) {
      s = ring_.Post(transport::LockstepRing::Box::kSample, sample_tx_) ? SocketStatus::kOk
                                                                        : SocketStatus::kError;
    } else {
      s = wait ? drive_.Send(sample_tx_, t_ns + kSocketSendTimeoutNs) : drive_.TrySend(sample_tx_);
    }
  }
  if (s == SocketStatus::kOk) {
    loop_.Stage().Reported();
    unreported_stall_ns_ = 0;
  } else if (s == SocketStatus::kWouldBlock || s == SocketStatus::kTimeout) {
    ++counters_.send_drops;
  }
  return s;
}

void EmulatorServer::ServeLockstep(std::int64_t now_ns, std::int64_t deadline_ns) noexcept {
  if (!connected_) {
    const SocketStatus s = listener_.Accept(drive_, deadline_ns);
    if (s == SocketStatus::kOk) {
      Greet();
    } else if (s == SocketStatus::kError) {
      loop_.Finish("accept failed", 1);
    }
    return;
  }
  std::size_t n = 0;
  const std::int64_t spin_until_ns = spin_ns_ > 0 ? now_ns + spin_ns_ : 0;
  SocketStatus s = SocketStatus::kOk;
  if (via_ring_) {
    s = ring_.Wait(transport::LockstepRing::Box::kCommand, rx_, n,
                   std::min(deadline_ns, now_ns + transport::LockstepRing::kPeerCheckNs),
                   spin_until_ns);
    if (s == SocketStatus::kTimeout) {
      // The socket only carries the drive's end: EOF, or a frame that has no business there.
      std::size_t m = 0;
      const SocketStatus t = drive_.TryReceive(rx_, m);
      if (t == SocketStatus::kOk || t == SocketStatus::kTruncated) {
        ++counters_.protocol_errors;
      } else if (t != SocketStatus::kWouldBlock) {
        Disconnect();
        return;
      }
    }
  } else {
    s = drive_.Receive(rx_, n, deadline_ns, spin_until_ns);
  }
  if (s == SocketStatus::kTimeout) {
    loop_.Stage().CheckWatchdog(rt::MonotonicNowNs());
    return;
  }
  if (s == SocketStatus::kTruncated) {
    ++counters_.protocol_errors;
    return;
  }
  if (s != SocketStatus::kOk) {
    Disconnect();
    return;
  }
  const std::int64_t received_ns = rt::MonotonicNowNs();
  loop_.Stage().CheckWatchdog(received_ns);  // a command after a long gap still counts as a trip
  wire::CommandFrame c;
  if (wire::Decode(std::span<const std::byte>(rx_.data(), n), c) != wire::DecodeStatus::kOk) {
    ++counters_.protocol_errors;
    return;
  }
  if (c.shutdown) {
    loop_.Finish("shutdown command", 0);
    return;
  }
  if (c.via_ring && ring_.IsOpen()) via_ring_ = true;  // this Command's answer included
  ApplyCommand(c, received_ns);
  loop_.StepAndReport(*this, received_ns, true);
}

void EmulatorServer::Report(std::int64_t service_start_ns, bool wait) noexcept {
  if (!connected_) return;
  const SocketStatus sent = SendSample(service_start_ns, wait);
  if (sent == SocketStatus::kClosed || sent == SocketStatus::kError) Disconnect();
}

void EmulatorServer::DrainCommands(std::int64_t now_ns) noexcept {
  wire::CommandFrame newest;
  bool have = false;
  for (int k = 0; k < kMaxCommandsPerPeriod; ++k) {
    std::size_t n = 0;
    const SocketStatus s = drive_.TryReceive(rx_, n);
    if (s == SocketStatus::kWouldBlock) break;
    if (s == SocketStatus::kTruncated) {
      ++counters_.protocol_errors;
      continue;
    }
    if (s != SocketStatus::kOk) {
      Disconnect();
      return;
    }
    wire::CommandFrame c;
    if (wire::Decode(std::span<const std::byte>(rx_.data(), n), c) != wire::DecodeStatus::kOk) {
      ++counters_.protocol_errors;
      continue;
    }
    if (c.shutdown) {
      loop_.Finish("shutdown command", 0);
      return;
    }
    if (c.sequence <= last_command_seq_) {
      ++counters_.protocol_errors;  // out of order or repeated
      continue;
    }
    if (!have || c.sequence > newest.sequence) newest = c;
    have = true;
  }
  if (have) {
    ApplyCommand(newest, now_ns);
  } else {
    ++silent_periods_;
  }
}

void EmulatorServer::TakeCommands(std::int64_t woke_ns) noexcept {
  if (!connected_) {
    if (listener_.TryAccept(drive_) == SocketStatus::kOk) Greet();
  } else {
    DrainCommands(woke_ns);
  }
}

}  // namespace bldc::plant::app
