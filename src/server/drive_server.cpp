#include "bldc/server/drive_server.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <stdexcept>
#include <thread>

#include "bldc/rt/clock.hpp"
#include "bldc/rt/latest_value.hpp"
#include "bldc/rt/sample_clock.hpp"
#include "bldc/rt/spsc_queue.hpp"
#include "bldc/rt/stop_flag.hpp"
#include "bldc/server/command_intake.hpp"
#include "bldc/server/cycle_record.hpp"
#include "bldc/server/refiner_thread.hpp"
#include "bldc/server/run_scorer.hpp"
#include "bldc/server/telemetry_encoder.hpp"

namespace bldc::server {

std::string ValidateDriveServerConfig(const DriveServerConfig& c) {
  if (auto m = core::ValidateDriveStateMachineConfig(c.controller); !m.empty()) return m.Message();
  if (auto m = rt::ValidateRealtimeRequest(c.realtime); !m.empty()) return m;
  if (auto m = ValidateCommandLimits(c.command_limits); !m.empty()) return "command limits: " + m;
  if (auto m = DriveNameProblem(c.name); !m.empty()) return "name '" + c.name + "' " + m;
  if (!(std::isfinite(c.lockstep_timeout_s) && c.lockstep_timeout_s > 0.0)) {
    return "lockstep_timeout_s must be > 0, got " + std::to_string(c.lockstep_timeout_s);
  }
  if (!(std::isfinite(c.peer_watchdog_s) && c.peer_watchdog_s >= 0.0)) {
    return "peer_watchdog_s must be >= 0, got " + std::to_string(c.peer_watchdog_s);
  }
  if (!(std::isfinite(c.state_rate_Hz) && c.state_rate_Hz > 0.0)) {
    return "state_rate_Hz must be > 0, got " + std::to_string(c.state_rate_Hz);
  }
  if (!(std::isfinite(c.max_run_s) && c.max_run_s >= 0.0)) {
    return "max_run_s must be >= 0, got " + std::to_string(c.max_run_s);
  }
  return {};
}

namespace {

core::SampleStatus ToSampleStatus(drivers::DriverStatus s) noexcept {
  switch (s) {
    case drivers::DriverStatus::kOk:
      return core::SampleStatus::kFresh;
    case drivers::DriverStatus::kNoNewSample:
      return core::SampleStatus::kNoNew;
    case drivers::DriverStatus::kPeerHolding:
      return core::SampleStatus::kHeld;
    case drivers::DriverStatus::kTimeout:
      return core::SampleStatus::kTimeout;
    case drivers::DriverStatus::kProtocolError:
      return core::SampleStatus::kProtocolError;
    case drivers::DriverStatus::kPeerFault:
      return core::SampleStatus::kPeerFault;
    case drivers::DriverStatus::kBusOff:
      return core::SampleStatus::kBusOff;
    case drivers::DriverStatus::kE2eFailure:
      return core::SampleStatus::kE2eFailure;
    case drivers::DriverStatus::kLinkLost:
    case drivers::DriverStatus::kNotOpen:
    case drivers::DriverStatus::kInvalidArgument:
      return core::SampleStatus::kLinkLost;
  }
  return core::SampleStatus::kLinkLost;
}

constexpr std::size_t kQueueCapacity = 1u << 15;  // 3.3 s of samples at 10 kHz

/// The LCM the publisher thread publishes and receives commands on (nullptr: LCM disabled).
std::unique_ptr<lcm::LCM> OpenLcm(const DriveServerConfig& c) {
  if (!c.lcm_enabled) return nullptr;
  auto lcm = std::make_unique<lcm::LCM>(c.lcm_url);
  if (!lcm->good()) {
    throw std::runtime_error("cannot open LCM at '" + c.lcm_url +
                             "' (is there a multicast route? see README)");
  }
  return lcm;
}

}  // namespace

struct DriveServer::Impl {
  DriveServerConfig cfg;
  std::unique_ptr<drivers::Driver> driver;
  std::optional<core::MotorParams> true_params;
  RefinerThread refiner;  // before controller, which holds a pointer to it
  core::DriveStateMachine controller;
  rt::SpscQueue<CycleRecord, kQueueCapacity> queue;
  rt::LatestValue<core::DriveCommand> mailbox;
  std::atomic<bool> rt_done{false};
  std::atomic<std::int64_t> dropped{0};
  std::atomic<std::int64_t> overruns{0};
  std::atomic<std::int64_t> missed_slots{0};
  rt::RealtimeReport rt_report;
  std::string rt_error;  // written by the control thread before rt_done

  Impl(const DriveServerConfig& c, std::unique_ptr<drivers::Driver> d,
       std::optional<core::MotorParams> truth)
      : cfg(c),
        driver(std::move(d)),
        true_params(truth),
        refiner(c.controller.core.fit, c.controller.core.window_capacity,
                c.timing == Timing::kLockstep, c.peer_watchdog_s),
        controller(c.controller, &refiner) {}

  void ControlThread() noexcept;
};

// The real-time thread. After the set-up at its top nothing here allocates, locks, logs or
// throws: telemetry leaves through `queue`, commands arrive through `mailbox`.
void DriveServer::Impl::ControlThread() noexcept {
  const bool wants_rt =
      cfg.realtime.priority > 0 || cfg.realtime.cpu >= 0 || cfg.realtime.lock_memory;
  if (wants_rt) {
    try {
      rt_report = rt::ApplyRealtimeToThisThread(cfg.realtime);
    } catch (const std::exception& e) {
      rt_report.problems = e.what();
    }
    if (!rt_report.AllGranted(cfg.realtime)) {
      if (cfg.require_rt) {
        rt_error = "real-time set-up refused (--require-rt): " + rt_report.problems;
        rt_done.store(true, std::memory_order_release);
        return;
      }
      std::fprintf(stderr, "[drive] warning: real-time set-up partly refused, running anyway: %s\n",
                   rt_report.problems.c_str());
    }
  }
  const double period_s = cfg.controller.core.period_s;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  const auto lockstep_timeout_ns =
      static_cast<std::int64_t>(std::llround(cfg.lockstep_timeout_s * 1e9));
  const bool realtime = cfg.timing == Timing::kRealtime;
  drivers::Feedback fb;
  std::uint64_t lost_before_start = 0;
  if (realtime) {
    // The stage's samples from before this loop started are not its to act on, nor the gaps
    // its full socket left among them: the loop starts after the first sample sent once the
    // queue was empty (they all count in the link's samples_received).
    while (driver->Read(fb, 0) == drivers::DriverStatus::kOk) {
    }
    (void)driver->Read(fb, rt::MonotonicNowNs() + 2 * period_ns);
    lost_before_start = driver->Health().frames_lost;
  }
  // Real time runs on the power stage's samples as they arrive (its period is the stage's):
  // a cycle per sample, or one per period of silence (rt::SampleCadence), from now on.
  rt::SampleCadence cadence(period_ns, rt::MonotonicNowNs());
  core::DriveCommand command;
  CycleRecord rec;
  bool enabled = false;
  double first_t_s = std::nan("");
  std::int64_t sequence = 0;
  while (!rt::StopRequested()) {
    // A lockstep cycle includes its wait for the answer; a real-time one starts on its sample.
    const std::int64_t read_ns = rt::MonotonicNowNs();
    const drivers::DriverStatus status =
        driver->Read(fb, realtime ? cadence.deadline_ns() : read_ns + lockstep_timeout_ns);
    // A silent cycle runs at the deadline even on a transport that cannot wait for it (a test
    // double): the cadence never runs faster than the period.
    const bool silent = status == drivers::DriverStatus::kNoNewSample ||
                        status == drivers::DriverStatus::kPeerHolding;
    if (realtime && silent) rt::SleepUntilNs(cadence.deadline_ns());
    const std::int64_t t0_ns = realtime ? rt::MonotonicNowNs() : read_ns;
    rt::SampleCadence::Cycle wake{};
    if (realtime) {
      // A peer fault's sample may be the previous one (a CAN Fault frame): not on the clock.
      wake = status == drivers::DriverStatus::kOk
                 ? cadence.OnSample(std::llround(fb.measurement.t_s * 1e9), t0_ns, fb.after_stall,
                                    fb.waiting_at_read)
                 : cadence.OnSilence(t0_ns);
    }
    core::CycleInput in;
    in.status = ToSampleStatus(status);
    in.measurement = fb.measurement;
    in.peer_status = fb.peer_status;
    in.missed_slots = wake.missed_slots;
    in.bridge_open = !fb.bridge_enabled;
    in.after_absorbed_stall = status == drivers::DriverStatus::kOk && fb.after_stall;
    const bool has_command = mailbox.TryRead(command);
    const core::CycleOutput out =
        controller.Cycle(in, has_command ? &command : nullptr, &rec.telemetry);
    if (out.power_enabled != enabled) {
      if (out.power_enabled) {
        driver->Enable();
      } else {
        driver->Disable();
      }
      enabled = out.power_enabled;
    }
    driver->Write(out.u_V, wire::ToModeCode(out.state));
    const std::int64_t t1_ns = rt::MonotonicNowNs();

    rec.sequence = sequence;
    rec.sample_utime = fb.sample_utime;
    rec.sample_t_s = fb.measurement.t_s;
    rec.state = out.state;
    rec.state_changed = out.state_changed;
    rec.stepped = out.stepped;
    rec.sequence_done = out.sequence_done;
    rec.power_enabled = out.power_enabled;
    rec.command_result = out.command_result;
    rec.command_seq = has_command ? command.seq : -1;
    rec.last_applied_command_seq = controller.last_applied_command_seq();
    rec.plausibility = out.plausibility;
    rec.refined = out.refined;
    rec.refine_status = out.refine_status;
    rec.fault = controller.fault();
    rec.winding = controller.winding_temperature();
    rec.current_limit_A = controller.core().current_limit_A();
    rec.driver_status = status;
    rec.u_V = out.u_V;
    rec.has_truth = fb.has_truth && status == drivers::DriverStatus::kOk;
    rec.truth = fb.truth;
    rec.tau_load_Nm = fb.tau_load_Nm;
    rec.wake_latency_us =
        realtime ? static_cast<float>(static_cast<double>(wake.late_ns) * 1e-3) : 0.0F;
    rec.compute_us = static_cast<float>(static_cast<double>(t1_ns - t0_ns) * 1e-3);
    rec.missed_slots = wake.missed_slots;
    rec.link = driver->Health();
    rec.link.frames_lost -= std::min(rec.link.frames_lost, lost_before_start);
    if (!out.stepped) rec.telemetry = core::StepTelemetry{};
    if (!queue.TryPush(rec)) dropped.fetch_add(1, std::memory_order_relaxed);
    overruns.store(cadence.late_cycles(), std::memory_order_relaxed);
    missed_slots.store(cadence.missed_slots(), std::memory_order_relaxed);

    ++sequence;
    if (out.sequence_done && cfg.exit_when_done) break;
    if (out.state == core::DriveState::kFault && cfg.exit_on_fault) break;
    if (status == drivers::DriverStatus::kOk) {
      if (std::isnan(first_t_s)) first_t_s = fb.measurement.t_s;
      if (cfg.max_run_s > 0.0 && fb.measurement.t_s - first_t_s >= cfg.max_run_s) break;
    }
  }
  driver->Disable();
  driver->Write({0.0, 0.0, 0.0}, wire::DriveModeCode::kIdle);
  rt_done.store(true, std::memory_order_release);
}

DriveServer::DriveServer(const DriveServerConfig& config, std::unique_ptr<drivers::Driver> driver,
                         std::optional<core::MotorParams> true_params) {
  if (const std::string msg = ValidateDriveServerConfig(config); !msg.empty()) {
    throw std::invalid_argument("drive configuration: " + msg);
  }
  if (!driver) throw std::invalid_argument("drive: no driver");
  impl_ = std::make_unique<Impl>(config, std::move(driver), true_params);
}

DriveServer::~DriveServer() = default;

DriveRunResult DriveServer::Run() {
  Impl& s = *impl_;
  const std::unique_ptr<lcm::LCM> lcm = OpenLcm(s.cfg);  // throws if LCM cannot be opened
  TelemetryEncoder encoder(s.cfg, lcm.get());
  CommandIntake intake(s.cfg.command_limits, DriveChannels(s.cfg.name), lcm.get(),
                       [&s](const core::DriveCommand& cmd) { s.mailbox.Write(cmd); });
  RunScorer scorer(s.cfg, s.true_params);
  if (s.cfg.initial_command) s.mailbox.Write(*s.cfg.initial_command);
  const auto consume = [&](const CycleRecord& rec) {
    encoder.Add(rec);
    intake.Add(rec);
    scorer.Add(rec);
  };
  const auto counters = [&s] {
    return LoopCounters{s.overruns.load(), s.missed_slots.load(), s.dropped.load()};
  };
  const std::function<report::LoopTiming()> loop_timing = [&] { return scorer.Loop(counters()); };

  std::thread control([&s] { s.ControlThread(); });
  if (s.cfg.realtime.cpu >= 0) {
    // The publisher (this thread) keeps off the control thread's CPU.
    if (const std::string why = rt::AvoidCpuForThisThread(s.cfg.realtime.cpu); !why.empty()) {
      std::fprintf(stderr, "[drive] note: publisher thread not moved off CPU %d: %s\n",
                   s.cfg.realtime.cpu, why.c_str());
    }
  }
  CycleRecord rec;
  for (;;) {
    int popped = 0;
    while (popped < 4096 && s.queue.TryPop(rec)) {
      consume(rec);
      ++popped;
    }
    if (popped == 0) {
      if (s.rt_done.load(std::memory_order_acquire)) {
        if (!s.queue.TryPop(rec)) break;  // drained: the control thread pushes nothing more
        consume(rec);
      } else {
        intake.Wait(0.001);  // serve LCM commands, or sleep 1 ms
      }
    }
    intake.Poll();
    encoder.SetCommandCounters(intake.Counters());
    encoder.Periodic(std::chrono::steady_clock::now(), s.rt_report, loop_timing);
  }
  control.join();
  if (!s.rt_error.empty()) throw std::runtime_error(s.rt_error);
  scorer.Finish(counters());
  encoder.SetCommandCounters(intake.Counters());
  encoder.Finish(scorer.Summary().loop, s.rt_report);

  DriveRunResult result;
  result.summary = scorer.Summary();
  result.summary.commands = {intake.Counters().received, intake.Counters().undecodable};
  result.fault = scorer.FirstFault();
  result.exit_code = result.summary.faults.empty() ? 0 : 1;
  return result;
}

}  // namespace bldc::server
