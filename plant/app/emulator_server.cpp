#include "emulator_server.hpp"

#include <fmt/core.h>
#include <time.h>  // NOLINT(modernize-deprecated-headers): POSIX nanosleep, not in <ctime>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "bldc/rt/clock.hpp"
#include "bldc/rt/periodic_timer.hpp"
#include "bldc/rt/realtime_setup.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace bldc::plant::app {
namespace {

using transport::SocketStatus;

/// Longest single wait, so SIGINT / SIGTERM is noticed promptly.
constexpr std::int64_t kStopPollNs = 50 * rt::kNsPerMs;
/// Bound on blocking sends to the drive (Hello, lockstep answers).
constexpr std::int64_t kSendTimeoutNs = 500 * rt::kNsPerMs;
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
    : options_(options),
      stage_(options, telemetry),
      listener_(options.socket_path),
      period_s_(options.Period_s()),
      period_ns_(options.Period_ns()),
      watchdog_ns_(options.Watchdog_ns()),
      spin_ns_(options.Spin_ns()) {}

void EmulatorServer::Finish(const char* reason, int exit_code) noexcept {
  done_ = true;
  summary_.exit_reason = reason;
  summary_.exit_code = exit_code;
}

int EmulatorServer::Run() {
  const bool realtime = options_.timing == core::Timing::kRealtime;
  if (!SetUpPlantLoopThread(options_)) {
    Finish("real-time set-up refused", 1);
    return 1;
  }

  if (realtime) {
    RunRealtime();
  } else {
    while (!done_) {
      if (!WaitForDrive()) break;
      Greet();
      ServeLockstep();
    }
  }
  if (!done_) Finish("stop signal", 0);
  summary_.periods = stage_.Latest().period;
  summary_.overruns = overruns_;
  summary_.plant_status = stage_.plant_status();
  summary_.watchdog_trips = stage_.Counters().watchdog_trips;
  summary_.telemetry_drops = stage_.Counters().telemetry_drops;
  summary_.coast_events = stage_.Counters().coast_events;
  summary_.coast_periods = stage_.Counters().coast_periods;
  summary_.stale_setpoints = stage_.Counters().stale_setpoints;
  summary_.bad_commands = stage_.Counters().bad_setpoints;
  if (stage_.failed()) {
    fmt::print(stderr, "bldc-plant: integrator failed at t = {} s: {} (CVODE flag {})\n",
               stage_.Plant().Time_s(), ToString(summary_.plant_status),
               stage_.Plant().LastCvodeFlag());
  }
  return summary_.exit_code;
}

std::string EmulatorServer::SummaryLine() const {
  return fmt::format(
      "bldc-plant: exit ({}): {} periods, t = {:.6f} s, {} connections, {} commands, "
      "{} watchdog trips, {} telemetry drops, {} send drops, {} protocol errors, "
      "{} bad commands, {} injected faults, {} late set-points coasted ({} periods), {} stale "
      "set-points refused, {} overruns, "
      "max wake latency {:.1f} us",
      summary_.exit_reason, summary_.periods, stage_.Plant().Time_s(), summary_.connections,
      summary_.commands, summary_.watchdog_trips, summary_.telemetry_drops, summary_.send_drops,
      summary_.protocol_errors, summary_.bad_commands, summary_.injected, summary_.coast_events,
      summary_.coast_periods, summary_.stale_setpoints, summary_.overruns,
      static_cast<double>(summary_.max_wake_latency_ns) * 1e-3);
}

bool EmulatorServer::WaitForDrive() noexcept {
  while (!rt::StopRequested()) {
    const SocketStatus s = listener_.Accept(drive_, rt::MonotonicNowNs() + kStopPollNs);
    if (s == SocketStatus::kOk) return true;
    if (s == SocketStatus::kError) {
      Finish("accept failed", 1);
      return false;
    }
  }
  return false;
}

void EmulatorServer::Greet() noexcept {
  connected_ = true;
  ++summary_.connections;
  last_command_seq_ = 0;
  stage_.Reset();
  wire::HelloFrame h;
  const PlantConfig& c = stage_.Plant().Config();
  h.params = c.params;
  h.period_s = period_s_;
  h.period_ns = period_ns_;
  h.timing = options_.timing;
  h.noise_mode = WireNoise(c.noise.mode);
  h.snr_db = c.noise.snr_db;
  h.sigma_i_A = c.noise.sigma_i_A;
  h.sigma_omega_rad_s = c.noise.sigma_omega_rad_s;
  h.sigma_theta_rad = c.noise.sigma_theta_rad;
  h.seed = c.noise.seed;
  h.load_constant_Nm = c.load.constant_Nm;
  h.watchdog_ns = watchdog_ns_;
  h.t_s = stage_.Plant().Time_s();
  wire::Encode(h, hello_tx_);
  const std::int64_t now_ns = rt::MonotonicNowNs();
  if (drive_.Send(hello_tx_, now_ns + kSendTimeoutNs) != SocketStatus::kOk) {
    Disconnect();
    return;
  }
  // The newest sample again (not a new Sample(): that would draw noise), answering "command 0".
  if (SendSample(now_ns, true) != SocketStatus::kOk) Disconnect();
}

void EmulatorServer::Disconnect() noexcept {
  drive_.Close();
  connected_ = false;
  stage_.Reset();
  last_command_seq_ = 0;
}

void EmulatorServer::ApplyCommand(const wire::CommandFrame& c, std::int64_t now_ns) noexcept {
  ++summary_.commands;
  last_command_seq_ = c.sequence;
  stage_.Apply(c.u_V, c.enable, c.mode, static_cast<std::int64_t>(c.basis_sequence), now_ns);
}

bool EmulatorServer::StepPeriod() noexcept {
  const bool ok = stage_.Step();
  if (ok && options_.max_periods > 0 && stage_.Latest().period >= options_.max_periods) {
    Finish("max periods", 0);
  }
  return ok;
}

void EmulatorServer::InjectIntoSample() noexcept {
  const auto period = static_cast<std::int64_t>(sample_.sequence);
  for (const Injection& in : options_.injections) {
    if (in.kind == Injection::Kind::kStuck && period == in.period && !stuck_) {
      stuck_ = true;
      stuck_measured_ = sample_.measured;
      ++summary_.injected;
    }
    if (period != in.period) continue;
    if (in.kind == Injection::Kind::kNan) {
      sample_.measured.i_A[0] = std::numeric_limits<double>::quiet_NaN();
      ++summary_.injected;
    } else if (in.kind == Injection::Kind::kSpike) {
      sample_.measured.i_A[0] += in.value;
      ++summary_.injected;
    }
  }
  if (stuck_) sample_.measured = stuck_measured_;
}

const Injection* EmulatorServer::FrameInjection() const noexcept {
  const auto period = static_cast<std::int64_t>(sample_.sequence);
  for (const Injection& in : options_.injections) {
    if (in.period != period) continue;
    if (in.kind == Injection::Kind::kDrop || in.kind == Injection::Kind::kDuplicate ||
        in.kind == Injection::Kind::kDelay || in.kind == Injection::Kind::kCorrupt) {
      return &in;
    }
  }
  return nullptr;
}

SocketStatus EmulatorServer::SendSample(std::int64_t service_start_ns, bool wait) noexcept {
  const StageSample& x = stage_.Latest();
  sample_.sequence = static_cast<std::uint64_t>(x.period);
  sample_.measured = x.measured;
  sample_.truth = x.truth;
  sample_.tau_load_Nm = x.tau_load_Nm;
  sample_.u_V = x.u_V;
  sample_.flags = x.bridge_on ? wire::kSampleBridgeEnabled : std::uint8_t{0};
  sample_.status = stage_.StatusBits();
  if (!options_.injections.empty()) InjectIntoSample();
  sample_.overruns = static_cast<std::uint64_t>(overruns_);
  sample_.command_sequence = last_command_seq_;  // the command held over the period (0: none)
  const std::int64_t now_ns = rt::MonotonicNowNs();
  sample_.service_ns = now_ns - service_start_ns;
  wire::Encode(sample_, sample_tx_);
  const Injection* inject = options_.injections.empty() ? nullptr : FrameInjection();
  int copies = 1;
  if (inject != nullptr) {
    ++summary_.injected;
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
    s = wait ? drive_.Send(sample_tx_, t_ns + kSendTimeoutNs) : drive_.TrySend(sample_tx_);
  }
  if (s == SocketStatus::kOk) {
    stage_.Reported();
  } else if (s == SocketStatus::kWouldBlock || s == SocketStatus::kTimeout) {
    ++summary_.send_drops;
  }
  return s;
}

void EmulatorServer::ServeLockstep() noexcept {
  while (connected_ && !done_) {
    if (rt::StopRequested()) return;
    const std::int64_t now_ns = rt::MonotonicNowNs();
    std::int64_t deadline_ns = now_ns + kStopPollNs;
    deadline_ns = std::min(deadline_ns, stage_.WatchdogDeadline_ns());
    std::size_t n = 0;
    const SocketStatus s =
        drive_.Receive(rx_, n, deadline_ns, spin_ns_ > 0 ? now_ns + spin_ns_ : 0);
    if (s == SocketStatus::kTimeout) {
      stage_.CheckWatchdog(rt::MonotonicNowNs());
      continue;
    }
    if (s == SocketStatus::kTruncated) {
      ++summary_.protocol_errors;
      continue;
    }
    if (s != SocketStatus::kOk) {
      Disconnect();
      return;
    }
    const std::int64_t received_ns = rt::MonotonicNowNs();
    stage_.CheckWatchdog(received_ns);  // a command after a long gap still counts as a trip
    wire::CommandFrame c;
    if (wire::Decode(std::span<const std::byte>(rx_.data(), n), c) != wire::DecodeStatus::kOk) {
      ++summary_.protocol_errors;
      continue;
    }
    if (c.shutdown) {
      Finish("shutdown command", 0);
      return;
    }
    ApplyCommand(c, received_ns);
    const bool ok = StepPeriod();
    const SocketStatus sent = SendSample(received_ns, true);
    if (!ok) {
      Finish("integrator failure", 1);
      return;
    }
    if (sent == SocketStatus::kClosed || sent == SocketStatus::kError) Disconnect();
  }
}

void EmulatorServer::DrainCommands(std::int64_t now_ns) noexcept {
  wire::CommandFrame newest;
  bool have = false;
  for (int k = 0; k < kMaxCommandsPerPeriod; ++k) {
    std::size_t n = 0;
    const SocketStatus s = drive_.TryReceive(rx_, n);
    if (s == SocketStatus::kWouldBlock) break;
    if (s == SocketStatus::kTruncated) {
      ++summary_.protocol_errors;
      continue;
    }
    if (s != SocketStatus::kOk) {
      Disconnect();
      return;
    }
    wire::CommandFrame c;
    if (wire::Decode(std::span<const std::byte>(rx_.data(), n), c) != wire::DecodeStatus::kOk) {
      ++summary_.protocol_errors;
      continue;
    }
    if (c.shutdown) {
      Finish("shutdown command", 0);
      return;
    }
    if (c.sequence <= last_command_seq_) {
      ++summary_.protocol_errors;  // out of order or repeated
      continue;
    }
    if (!have || c.sequence > newest.sequence) newest = c;
    have = true;
  }
  if (have) ApplyCommand(newest, now_ns);
}

void EmulatorServer::RunRealtime() noexcept {
  if (!WaitForDrive()) return;
  Greet();
  rt::PeriodicTimer timer(period_ns_);
  timer.Start(rt::MonotonicNowNs() + period_ns_);
  while (!done_ && !rt::StopRequested()) {
    const rt::WakeInfo wake = timer.WaitNext();
    overruns_ = timer.overruns();
    summary_.max_wake_latency_ns = std::max(summary_.max_wake_latency_ns, wake.latency_ns);
    if (!connected_) {
      if (listener_.TryAccept(drive_) == SocketStatus::kOk) Greet();
    } else {
      DrainCommands(wake.woke_ns);
      if (done_) return;
    }
    stage_.CheckWatchdog(rt::MonotonicNowNs());
    const bool ok = StepPeriod();
    if (connected_) {
      const SocketStatus sent = SendSample(wake.woke_ns, false);
      if (sent == SocketStatus::kClosed || sent == SocketStatus::kError) Disconnect();
    }
    if (!ok) {
      Finish("integrator failure", 1);
      return;
    }
  }
}

}  // namespace bldc::plant::app
