/// bldc-drive: the drive server. Hosts the algebraic identifier and the GPI cascade in a
/// SCHED_FIFO control thread behind a Driver (the emulator over a local socket, or an inverter
/// on a CAN FD bus), with every signal on LCM.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "bldc/drive/drive_server.hpp"
#include "bldc/drivers/can_driver.hpp"
#include "bldc/drivers/can_inverter_protocol.hpp"
#include "bldc/drivers/can_socket_bus.hpp"
#include "bldc/drivers/emulator_driver.hpp"
#include "bldc/rt/cpu_latency_guard.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace {

using bldc::drive::DriveServerConfig;
using bldc::drive::Timing;

int Fail(int code, const std::string& msg) {
  std::cerr << "bldc-drive: " << msg << "\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bldc-drive: BLDC drive server (algebraic identification + GPI cascade)"};
  std::string driver_kind = "emulator";
  std::string socket_path = "/tmp/bldc-plant.sock";
  std::string timing = "realtime";
  double period_us = 100.0;
  int priority = 80;
  int cpu = -1;
  bool no_mlock = false;
  bool allow_deep_idle = false;
  bool require_rt = false;
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  bool no_lcm = false;
  std::string run = "none";
  double identification_s = 0.05;
  double control_s = 1.0;
  bool exit_when_done = false;
  bool exit_on_fault = false;
  std::string summary_path;
  bool progress = false;
  int max_missed = 50;
  double over_current_trip_A = 15.0;
  bool paper_excitation = false;
  bool all_phases = false;
  double emf_advance = 0.5;
  double lockstep_timeout_ms = 200.0;  // wall clock: a loaded CI machine stalls for ms
  double connect_timeout_s = 5.0;
  double max_run_s = 0.0;
  std::string can_if;
  int node_id = 0;
  double can_reply_timeout_us = 0.0;  // 0: the period (real time) / the lockstep timeout
  double can_open_timeout_ms = 1000.0;
  int max_e2e_failures = 3;
  double can_watchdog_ms = 100.0;
  std::string true_params = "auto";
  bldc::drive::CommandLimits command_limits;

  app.add_option("--driver", driver_kind, "power stage: emulator (local socket) or can")
      ->check(CLI::IsMember({"emulator", "can"}));
  app.add_option("--socket", socket_path, "emulator socket path");
  app.add_option("--can-if", can_if, "CAN FD interface of the inverter (--driver can), e.g. can0");
  auto* node_id_option =
      app.add_option("--node-id", node_id, "the inverter's CAN node id (--driver can)")
          ->check(CLI::Range(0, 15));
  app.add_option("--can-open-timeout-ms", can_open_timeout_ms,
                 "wait this long for the inverter's answer to the start-up probe [ms]")
      ->check(CLI::Range(1.0, 60000.0));
  app.add_option("--can-reply-timeout-us", can_reply_timeout_us,
                 "lockstep: longest wait for a Feedback per period [us] (0: --lockstep-timeout-ms)")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--max-e2e-failures", max_e2e_failures,
                 "FAULT after this many consecutive E2E-rejected frames (0: never)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--can-watchdog-ms", can_watchdog_ms,
                 "no usable frame from the inverter for this long: link lost [ms] (0: off)")
      ->check(CLI::Range(0.0, 60000.0));
  app.add_option("--arm-window-s", command_limits.arm_window_s,
                 "LCM commands that energise the motor need an ARM within this window [s] "
                 "(0: no arming; only where the LCM bus is trusted)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--command-max-age-s", command_limits.max_age_s,
                 "reject LCM commands whose utime is further than this from now [s] (0: off)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--command-rate-hz", command_limits.rate_limit_per_s,
                 "LCM commands accepted per second at most (bursts of 10)")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  app.add_option("--true-params", true_params,
                 "score estimates against: auto (the emulator's, none on CAN), paper (the "
                 "paper's motor, e.g. a virtual inverter), none")
      ->check(CLI::IsMember({"auto", "paper", "none"}));
  app.add_option("--timing", timing,
                 "realtime (sleep to deadlines) or lockstep (wait for each reply: an emulator or "
                 "a lockstep virtual inverter)")
      ->check(CLI::IsMember({"realtime", "lockstep"}));
  app.add_option("--period-us", period_us, "control period [us]")->check(CLI::Range(10.0, 10000.0));
  app.add_option("--priority", priority, "SCHED_FIFO priority of the control thread (0: none)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", cpu, "pin the control thread to this CPU (-1: no pinning)")
      ->check(CLI::Range(-1, 1023));
  app.add_flag("--no-mlock", no_mlock, "do not lock memory");
  app.add_flag("--require-rt", require_rt, "refused real-time set-up is an error");
  app.add_flag("--allow-deep-idle", allow_deep_idle,
               "do not hold the CPUs out of deep idle states (/dev/cpu_dma_latency) in real time");
  app.add_option("--lcm-url", lcm_url, "LCM URL (default stays on this host: ttl=0)");
  app.add_flag("--no-lcm", no_lcm, "publish nothing (tests)");
  app.add_option("--run", run, "start a sequence at once: none (wait for LCM commands) or paper")
      ->check(CLI::IsMember({"none", "paper"}));
  app.add_option("--identification-s", identification_s, "identification time of --run paper [s]")
      ->check(CLI::Range(0.001, 1.0));
  app.add_option("--control-s", control_s, "control time of --run paper [s]")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--exit-when-done", exit_when_done, "exit when the sequence ends");
  app.add_flag("--exit-on-fault", exit_on_fault, "exit (code 1) once a fault is latched");
  app.add_option("--summary", summary_path, "write the run's JSON summary here at exit");
  app.add_flag("--progress", progress, "print progress lines to stderr");
  app.add_option("--max-missed", max_missed, "FAULT after this many periods without a sample")
      ->check(CLI::Range(0, 100000));
  app.add_option("--over-current-trip-A", over_current_trip_A, "over-current trip (0: off) [A]")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--paper-excitation", paper_excitation,
               "the paper's exact 70 V input (~66 A on its motor; turns the over-current trip off)");
  app.add_flag("--all-phases", all_phases, "stack all three phase equations in (18)");
  app.add_option("--emf-advance", emf_advance, "back-EMF cancellation advance [periods]")
      ->check(CLI::Range(0.0, 2.0));
  app.add_option("--lockstep-timeout-ms", lockstep_timeout_ms, "lockstep reply timeout [ms]")
      ->check(CLI::PositiveNumber);
  app.add_option("--connect-timeout-s", connect_timeout_s, "wait this long for the emulator [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-run-s", max_run_s, "stop after this much sample time (0: no limit) [s]")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is exit 0; any bad flag or value is exit 2, with CLI11's message naming it.
    return app.exit(e) == 0 ? 0 : 2;
  }

  DriveServerConfig cfg;
  cfg.timing = timing == "lockstep" ? Timing::kLockstep : Timing::kRealtime;
  auto& core = cfg.controller.core;
  core.period_s = period_us / 1e6;  // division: 100 / 1e6 is exactly the double 1e-4
  core.emf_advance_periods = emf_advance;
  if (all_phases) core.electrical.use_phase = {true, true, true};
  cfg.controller.max_missed_samples = cfg.timing == Timing::kLockstep ? 0 : max_missed;
  cfg.controller.over_current_trip_A = over_current_trip_A;
  if (paper_excitation) {
    core.excitation.mode = bldc::core::ExcitationMode::kPaperOpenLoop;
    cfg.controller.over_current_trip_A = 0.0;
    std::cerr << "bldc-drive: warning: --paper-excitation drives the paper's motor to ~66 A "
                 "(rating 10 A); over-current trip off. Emulator use only.\n";
  }
  cfg.realtime.cpu = cpu;  // pinning helps lockstep too: on one CPU a round trip is ~6 us
  if (cfg.timing == Timing::kRealtime) {
    cfg.realtime.priority = priority;
    cfg.realtime.lock_memory = !no_mlock;
  }
  cfg.require_rt = require_rt;
  cfg.lockstep_timeout_s = lockstep_timeout_ms * 1e-3;
  cfg.lcm_url = lcm_url;
  cfg.lcm_enabled = !no_lcm;
  cfg.exit_when_done = exit_when_done;
  cfg.exit_on_fault = exit_on_fault;
  cfg.progress = progress;
  cfg.max_run_s = max_run_s;
  cfg.driver_name = driver_kind;
  cfg.command_limits.arm_window_s = command_limits.arm_window_s;
  cfg.command_limits.max_age_s = command_limits.max_age_s;
  cfg.command_limits.rate_limit_per_s = command_limits.rate_limit_per_s;
  if (run == "paper") {
    bldc::core::DriveCommand start;
    start.type = bldc::core::CommandType::kStartIdentification;
    start.seq = 0;
    start.identification_s = identification_s;
    start.control_s = control_s;
    cfg.initial_command = start;
  }
  if (const std::string msg = bldc::drive::ValidateDriveServerConfig(cfg); !msg.empty()) {
    return Fail(2, "invalid configuration: " + msg);
  }

  bldc::rt::InstallStopSignalHandlers();
  // Deep C-state exits add tens of µs to every wake-up; cyclictest avoids them the same way.
  std::optional<bldc::rt::CpuLatencyGuard> latency_guard;
  if (cfg.timing == Timing::kRealtime && !allow_deep_idle) {
    latency_guard.emplace(0);
    if (!latency_guard->active()) {
      if (require_rt) return Fail(1, "--require-rt: " + latency_guard->error());
      std::cerr << "bldc-drive: warning: CPUs may enter deep idle states: "
                << latency_guard->error() << "\n";
    }
  }
  const bool lockstep = cfg.timing == Timing::kLockstep;
  if (driver_kind == "can" && can_if.empty()) {
    return Fail(2, "--driver can needs --can-if (e.g. --can-if can0; see scripts/can-up)");
  }
  if (driver_kind != "can" && (!can_if.empty() || node_id_option->count() > 0)) {
    return Fail(2, "--can-if / --node-id need --driver can");
  }
  try {
    std::unique_ptr<bldc::drivers::Driver> driver;
    std::optional<bldc::core::MotorParams> truth;
    std::string link;
    if (driver_kind == "can") {
      const auto node = static_cast<std::uint8_t>(node_id);
      const std::uint32_t ids[] = {
          bldc::drivers::InverterCanId(bldc::drivers::InverterMessage::kFault, node),
          bldc::drivers::InverterCanId(bldc::drivers::InverterMessage::kFeedback, node),
          bldc::drivers::InverterCanId(bldc::drivers::InverterMessage::kHeartbeat, node)};
      auto bus = std::make_unique<bldc::drivers::SocketCanBus>(can_if, ids);
      if (!bus->FdEnabled()) {
        return Fail(1, fmt::format("CAN interface '{}' carries classic CAN only (MTU 16); the "
                                   "inverter protocol needs CAN FD: ip link set {} up type can "
                                   "bitrate 1000000 dbitrate 5000000 fd on (vcan: mtu 72)",
                                   can_if, can_if));
      }
      bldc::drivers::CanDriverConfig ccfg;
      ccfg.node_id = node;
      ccfg.lockstep = lockstep;
      ccfg.open_timeout_ns = static_cast<std::int64_t>(can_open_timeout_ms * 1e6);
      ccfg.reply_timeout_ns = static_cast<std::int64_t>(
          can_reply_timeout_us > 0.0 ? can_reply_timeout_us * 1e3 : lockstep_timeout_ms * 1e6);
      ccfg.max_e2e_failures = static_cast<std::uint32_t>(max_e2e_failures);
      ccfg.watchdog_ns = static_cast<std::int64_t>(can_watchdog_ms * 1e6);
      auto can = std::make_unique<bldc::drivers::CanDriver>(std::move(bus), ccfg);
      can->Open();  // probes the node: throws naming it when nothing answers
      driver = std::move(can);
      link = fmt::format("CAN {} node {}", can_if, node_id);
    } else {
      bldc::drivers::EmulatorDriverConfig ecfg;
      ecfg.socket_path = socket_path;
      ecfg.lockstep = lockstep;
      ecfg.connect_timeout_ns = static_cast<std::int64_t>(connect_timeout_s * 1e9);
      auto emulator = std::make_unique<bldc::drivers::EmulatorDriver>(ecfg);
      emulator->Open();
      const auto& hello = emulator->Hello();
      if (std::abs(hello.period_s - core.period_s) > 1e-12) {
        return Fail(2, fmt::format("--period-us {} does not match the emulator's period of {} us",
                                   period_us, hello.period_s * 1e6));
      }
      truth = hello.params;
      driver = std::move(emulator);
      link = "emulator via " + socket_path;
    }
    if (true_params == "paper") truth = bldc::core::PaperMotor();
    if (true_params == "none") truth.reset();
    std::cerr << fmt::format("bldc-drive: {} ({}), period {} us, LCM {}\n", link, timing,
                             period_us, no_lcm ? "off" : lcm_url);
    bldc::drive::DriveServer server(cfg, std::move(driver), truth);
    const bldc::drive::DriveRunResult result = server.Run();
    std::fputs(bldc::report::FormatSummaryTable(result.summary).c_str(), stdout);
    if (!summary_path.empty()) {
      std::ofstream out(summary_path);
      if (!out) return Fail(2, "cannot write summary file " + summary_path);
      out << bldc::report::ToJson(result.summary).dump(2) << "\n";
    }
    return result.exit_code;
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  }
}
