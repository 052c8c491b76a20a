#include "plant_loop.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>

#include "bldc/rt/periodic_timer.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace bldc::plant::app {

PlantLoop::PlantLoop(const PlantAppOptions& options, TruthQueue* telemetry)
    : options_(options), stage_(options, telemetry) {}

void PlantLoop::Finish(const char* reason, int exit_code) noexcept {
  done_ = true;
  summary_.exit_reason = reason;
  summary_.exit_code = exit_code;
}

int PlantLoop::Run(PlantTransport& transport) {
  if (!SetUpPlantLoopThread(options_)) {
    Finish("real-time set-up refused", 1);
    return 1;
  }
  if (options_.timing == core::Timing::kRealtime) {
    RunRealtime(transport);
  } else {
    RunLockstep(transport);
  }
  if (!done_) Finish("stop signal", 0);
  const StageCounters c = stage_.Counters();
  summary_.periods = stage_.Latest().period;
  summary_.watchdog_trips = c.watchdog_trips;
  summary_.over_current_trips = c.over_current_trips;
  summary_.telemetry_drops = c.telemetry_drops;
  summary_.coast_events = c.coast_events;
  summary_.coast_periods = c.coast_periods;
  summary_.stale_setpoints = c.stale_setpoints;
  summary_.bad_commands = c.bad_setpoints;
  summary_.plant_status = stage_.plant_status();
  transport.FillProtectionCounters(summary_);
  if (stage_.failed()) {
    fmt::print(stderr, "bldc-plant: integrator failed at t = {} s: {} (CVODE flag {})\n",
               stage_.Plant().Time_s(), ToString(summary_.plant_status),
               stage_.Plant().LastCvodeFlag());
  }
  return summary_.exit_code;
}

bool PlantLoop::StepAndReport(PlantTransport& transport, std::int64_t service_start_ns,
                              bool wait) noexcept {
  const bool ok = stage_.Step();
  transport.Report(service_start_ns, wait);
  if (!ok) {
    Finish("integrator failure", 1);
    return false;
  }
  if (options_.max_periods > 0 && stage_.Latest().period >= options_.max_periods) {
    Finish("max periods", 0);
  }
  return true;
}

void PlantLoop::RunLockstep(PlantTransport& transport) noexcept {
  while (!done_ && !rt::StopRequested()) {
    const std::int64_t now_ns = rt::MonotonicNowNs();
    const std::int64_t deadline_ns =
        std::min({now_ns + kStopPollNs, stage_.WatchdogDeadline_ns(), transport.NextDeadline_ns()});
    transport.ServeLockstep(now_ns, deadline_ns);
  }
}

void PlantLoop::RunRealtime(PlantTransport& transport) noexcept {
  if (!transport.StartRealtime()) return;
  const std::int64_t period_ns = options_.Period_ns();
  rt::PeriodicTimer timer(period_ns);
  timer.Start(rt::MonotonicNowNs() + period_ns);
  while (!done_ && !rt::StopRequested()) {
    const rt::WakeInfo wake = timer.WaitNext();
    summary_.overruns = timer.overruns();
    summary_.max_wake_latency_ns = std::max(summary_.max_wake_latency_ns, wake.latency_ns);
    transport.TakeCommands(wake.woke_ns);
    if (done_) return;
    const std::int64_t now_ns = rt::MonotonicNowNs();
    if (transport.HoldTime(now_ns, wake)) continue;
    transport.Housekeeping(now_ns, stage_.CheckWatchdog(now_ns));
    if (!StepAndReport(transport, wake.woke_ns, false)) return;
  }
}

std::string PlantLoop::SummaryLine(std::string_view link) const {
  return fmt::format(
      "bldc-plant: exit ({}): {} periods, t = {:.6f} s, rotor at w = {:.6g} rad/s theta = {:.6g} "
      "rad, {}{} late set-points coasted ({} periods), {} stale set-points refused, {} overruns, "
      "max wake latency {:.1f} us",
      summary_.exit_reason, summary_.periods, stage_.Plant().Time_s(),
      stage_.Latest().truth.omega_rad_s, stage_.Latest().truth.theta_rad, link,
      summary_.coast_events, summary_.coast_periods, summary_.stale_setpoints, summary_.overruns,
      static_cast<double>(summary_.max_wake_latency_ns) * 1e-3);
}

}  // namespace bldc::plant::app
