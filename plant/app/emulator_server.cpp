#include "emulator_server.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <fmt/core.h>

#include "bldc/rt/clock.hpp"
#include "bldc/rt/periodic_timer.hpp"
#include "bldc/rt/realtime_setup.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace bldc::plant::app {
namespace {

using drivers::SocketStatus;

/// Longest single wait, so SIGINT / SIGTERM is noticed promptly.
constexpr std::int64_t kStopPollNs = 50 * rt::kNsPerMs;
/// Bound on blocking sends to the drive (Hello, lockstep answers).
constexpr std::int64_t kSendTimeoutNs = 500 * rt::kNsPerMs;
/// Commands drained per real-time period at most (the rest waits a period).
constexpr int kMaxCommandsPerPeriod = 64;

bool AllFinite(const core::PhaseArray& u) noexcept {
  return std::all_of(u.begin(), u.end(), [](double v) { return std::isfinite(v); });
}

drivers::WireNoiseMode WireNoise(NoiseMode m) noexcept {
  switch (m) {
    case NoiseMode::kNone: return drivers::WireNoiseMode::kNone;
    case NoiseMode::kAbsolute: return drivers::WireNoiseMode::kAbsolute;
    case NoiseMode::kSnr: return drivers::WireNoiseMode::kSnr;
  }
  return drivers::WireNoiseMode::kNone;
}

}  // namespace

EmulatorServer::EmulatorServer(const PlantAppOptions& options, TruthQueue* telemetry)
    : options_(options),
      telemetry_(telemetry),
      plant_(MakePlantConfig(options)),
      listener_(options.socket_path),
      period_s_(options.Period_s()),
      period_ns_(options.Period_ns()),
      watchdog_ns_(options.Watchdog_ns()),
      spin_ns_(options.Spin_ns()) {
  TakeSample();  // t = 0: the first sample of the first noise window (as in RunScenario)
}

void EmulatorServer::Finish(const char* reason, int exit_code) noexcept {
  done_ = true;
  summary_.exit_reason = reason;
  summary_.exit_code = exit_code;
}

int EmulatorServer::Run() {
  const bool realtime = options_.timing == drivers::EmulatorTiming::kRealtime;
  rt::RealtimeRequest req;
  req.cpu = options_.cpu;
  req.priority = realtime ? options_.priority : 0;
  req.lock_memory = req.priority > 0;
  const rt::RealtimeReport report = rt::ApplyRealtimeToThisThread(req);
  if (!report.AllGranted(req)) {
    std::string problems = report.problems;
    while (!problems.empty() && problems.back() == '\n') problems.pop_back();
    if (options_.require_rt) {
      fmt::print(stderr, "bldc-plant: --require-rt: real-time set-up refused: {}\n", problems);
      summary_.exit_reason = "real-time set-up refused";
      summary_.exit_code = 1;
      return 1;
    }
    fmt::print(stderr, "bldc-plant: warning: real-time set-up incomplete: {}\n", problems);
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
  summary_.periods = static_cast<std::int64_t>(sample_.sequence);
  summary_.overruns = overruns_;
  if (integrator_failed_) {
    fmt::print(stderr, "bldc-plant: integrator failed at t = {} s: {} (CVODE flag {})\n",
               plant_.Time_s(), ToString(summary_.plant_status), plant_.LastCvodeFlag());
  }
  return summary_.exit_code;
}

std::string EmulatorServer::SummaryLine() const {
  return fmt::format(
      "bldc-plant: exit ({}): {} periods, t = {:.6f} s, {} connections, {} commands, "
      "{} watchdog trips, {} telemetry drops, {} send drops, {} protocol errors, "
      "{} bad commands, {} overruns, max wake latency {:.1f} us",
      summary_.exit_reason, summary_.periods, plant_.Time_s(), summary_.connections,
      summary_.commands, summary_.watchdog_trips, summary_.telemetry_drops, summary_.send_drops,
      summary_.protocol_errors, summary_.bad_commands, summary_.overruns,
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
  watchdog_armed_ = false;
  tripped_ = false;
  drivers::HelloFrame h;
  const PlantConfig& c = plant_.Config();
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
  h.t_s = plant_.Time_s();
  drivers::Encode(h, hello_tx_);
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
  held_u_V_ = {0.0, 0.0, 0.0};
  bridge_on_ = false;
  watchdog_armed_ = false;
  tripped_ = false;
  over_current_ = false;
  last_command_seq_ = 0;
}

void EmulatorServer::ApplyCommand(const drivers::CommandFrame& c, std::int64_t now_ns) noexcept {
  ++summary_.commands;
  last_command_seq_ = c.sequence;
  last_command_ns_ = now_ns;
  watchdog_armed_ = watchdog_ns_ > 0;
  tripped_ = false;
  if (c.mode != mode_) {
    mode_ = c.mode;
    restart_noise_ = true;  // before the sample that answers this command
  }
  if (!AllFinite(c.u_V)) {
    ++summary_.bad_commands;
    bad_command_ = true;
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
    return;
  }
  bad_command_ = false;
  const bool on = c.enable && !over_current_;  // an over-current trip latches the bridge off
  bridge_on_ = on;
  held_u_V_ = on ? c.u_V : core::PhaseArray{0.0, 0.0, 0.0};
}

void EmulatorServer::CheckWatchdog(std::int64_t now_ns) noexcept {
  if (!watchdog_armed_ || tripped_ || now_ns - last_command_ns_ <= watchdog_ns_) return;
  tripped_ = true;
  watchdog_unreported_ = true;
  ++summary_.watchdog_trips;
  held_u_V_ = {0.0, 0.0, 0.0};
  bridge_on_ = false;
}

bool EmulatorServer::StepPeriod() noexcept {
  if (telemetry_ != nullptr) {
    const core::MotorState x = plant_.TrueState();
    const TruthRecord r{static_cast<std::int64_t>(sample_.sequence), plant_.Time_s(), x.i_A,
                        x.omega_rad_s, x.theta_rad, held_u_V_, plant_.LoadTorque_Nm()};
    if (!telemetry_->TryPush(r)) ++summary_.telemetry_drops;
  }
  // An open bridge opens the phases in the plant too: no current, the rotor coasts.
  if (plant_.bridge_enabled() != bridge_on_) plant_.SetBridgeEnabled(bridge_on_);
  const Status st = plant_.Step(held_u_V_, period_s_);
  if (st != Status::kOk) {
    integrator_failed_ = true;
    summary_.plant_status = st;
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
    return false;  // sample_ keeps the last good state; its status gets the bit when sent
  }
  if (restart_noise_) {
    plant_.RestartNoiseStatistics();
    restart_noise_ = false;
  }
  TakeSample();
  if (options_.trip_current_A > 0.0 && !over_current_) {
    for (const double i : sample_.truth.i_A) {
      if (std::abs(i) > options_.trip_current_A) over_current_ = true;
    }
  }
  if (over_current_) {
    held_u_V_ = {0.0, 0.0, 0.0};
    bridge_on_ = false;
  }
  sample_.sequence += 1;
  sample_.u_V = held_u_V_;
  sample_.flags = bridge_on_ ? drivers::kSampleBridgeEnabled : std::uint8_t{0};
  if (options_.max_periods > 0 &&
      static_cast<std::int64_t>(sample_.sequence) >= options_.max_periods) {
    Finish("max periods", 0);
  }
  return true;
}

void EmulatorServer::TakeSample() noexcept {
  const core::Measurement m = plant_.Sample();
  sample_.measured = m;
  sample_.truth = plant_.TrueState();
  sample_.tau_load_Nm = plant_.LoadTorque_Nm();
}

SocketStatus EmulatorServer::SendSample(std::int64_t service_start_ns, bool wait) noexcept {
  std::uint32_t status = 0;
  if (tripped_ || watchdog_unreported_) status |= drivers::kStatusWatchdogTripped;
  if (integrator_failed_) status |= drivers::kStatusIntegratorFailed;
  if (bad_command_) status |= drivers::kStatusBadCommand;
  if (over_current_) status |= drivers::kStatusOverCurrent;
  sample_.status = status;
  sample_.overruns = static_cast<std::uint64_t>(overruns_);
  sample_.command_sequence = last_command_seq_;  // the command held over the period (0: none)
  const std::int64_t now_ns = rt::MonotonicNowNs();
  sample_.service_ns = now_ns - service_start_ns;
  drivers::Encode(sample_, sample_tx_);
  const SocketStatus s =
      wait ? drive_.Send(sample_tx_, now_ns + kSendTimeoutNs) : drive_.TrySend(sample_tx_);
  if (s == SocketStatus::kOk) {
    watchdog_unreported_ = false;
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
    if (watchdog_armed_ && !tripped_) {
      deadline_ns = std::min(deadline_ns, last_command_ns_ + watchdog_ns_ + 1);
    }
    std::size_t n = 0;
    const SocketStatus s =
        drive_.Receive(rx_, n, deadline_ns, spin_ns_ > 0 ? now_ns + spin_ns_ : 0);
    if (s == SocketStatus::kTimeout) {
      CheckWatchdog(rt::MonotonicNowNs());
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
    CheckWatchdog(received_ns);  // a command after a long gap still counts as a trip
    drivers::CommandFrame c;
    if (drivers::Decode(std::span<const std::byte>(rx_.data(), n), c) !=
        drivers::DecodeStatus::kOk) {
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
  drivers::CommandFrame newest;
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
    drivers::CommandFrame c;
    if (drivers::Decode(std::span<const std::byte>(rx_.data(), n), c) !=
        drivers::DecodeStatus::kOk) {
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
    CheckWatchdog(rt::MonotonicNowNs());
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
