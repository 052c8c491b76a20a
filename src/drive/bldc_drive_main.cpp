/// bldc-drive: the drive server. Hosts the algebraic identifier and the GPI cascade in a
/// SCHED_FIFO control thread behind a Driver (the emulator over a local socket, or an inverter
/// on a CAN FD bus), with every signal on LCM.

#include <fmt/core.h>

#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/drive/drive_server.hpp"
#include "bldc/drive/fault_text.hpp"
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

int Run(int argc, char** argv) {
  using bldc::config::ConfigError;
  // defaults < --config FILE < flags: the file is read first, its values are the flags' defaults.
  bldc::config::LoadedConfig loaded;
  try {
    loaded = bldc::config::LoadOrDefaults(bldc::config::FindConfigPath(argc, argv), {});
  } catch (const ConfigError& e) {
    return Fail(2, e.what());
  }
  bldc::config::BenchConfig& bench = loaded.config;
  std::string timing = bench.loop.timing.value_or("realtime");
  bool no_lcm = false;
  bool exit_when_done = false;
  bool exit_on_fault = false;
  std::string summary_path;
  bool progress = false;
  double max_run_s = 0.0;
  bldc::drive::CommandLimits command_limits;
  int max_late_per_block = 50;

  CLI::App app{"bldc-drive: BLDC drive server (algebraic identification + GPI cascade)"};
  bldc::config::CliOverrides flags(app, loaded);
  flags.AddConfigFlags();
  flags
      .Option("--driver", "driver.kind", bench.driver.kind,
              "power stage: emulator (local socket) or can")
      ->check(CLI::IsMember({"emulator", "can"}));
  flags.Option("--socket", "driver.socket", bench.driver.socket, "emulator socket path");
  auto* can_if_option = flags.Option("--can-if", "driver.can.interface", bench.driver.can.interface,
                                     "CAN FD interface of the inverter (--driver can), e.g. can0");
  auto* node_id_option = flags
                             .Option("--node-id", "driver.can.node_id", bench.driver.can.node_id,
                                     "the inverter's CAN node id (--driver can)")
                             ->check(CLI::Range(0, 15));
  flags
      .Option("--can-open-timeout-ms", "driver.can.open_timeout_ms",
              bench.driver.can.open_timeout_ms,
              "wait this long for the inverter's answer to the start-up probe [ms]")
      ->check(CLI::Range(1.0, 60000.0));
  flags
      .Option("--can-reply-timeout-us", "driver.can.reply_timeout_us",
              bench.driver.can.reply_timeout_us,
              "lockstep: longest wait for a Feedback per period [us] (0: --lockstep-timeout-ms)")
      ->check(CLI::Range(0.0, 1e7));
  flags
      .Option("--max-e2e-failures", "driver.can.max_e2e_failures",
              bench.driver.can.max_e2e_failures,
              "FAULT after this many consecutive E2E-rejected frames (0: never)")
      ->check(CLI::Range(0, 1000000));
  flags
      .Option("--can-watchdog-ms", "driver.can.watchdog_ms", bench.driver.can.watchdog_ms,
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
  flags
      .Option("--true-params", "scenario.true_params", bench.scenario.true_params,
              "score estimates against: auto (the emulator's, none on CAN), paper (the "
              "paper's motor, e.g. a virtual inverter), motor (the config's [motor]), none")
      ->check(CLI::IsMember({"auto", "paper", "motor", "none"}));
  flags
      .Option("--timing", "loop.timing", timing,
              "realtime (sleep to deadlines) or lockstep (wait for each reply: an emulator or "
              "a lockstep virtual inverter)")
      ->check(CLI::IsMember({"realtime", "lockstep"}));
  flags.Option("--period-us", "loop.period_us", bench.loop.period_us, "control period [us]")
      ->check(CLI::Range(10.0, 10000.0));
  flags
      .Option("--priority", "loop.drive.priority", bench.loop.drive.priority,
              "SCHED_FIFO priority of the control thread (0: none)")
      ->check(CLI::Range(0, 99));
  flags
      .Option("--cpu", "loop.drive.cpu", bench.loop.drive.cpu,
              "pin the control thread to this CPU (-1: no pinning)")
      ->check(CLI::Range(-1, 1023));
  flags.Flag(
      "--no-mlock", {"loop.drive.lock_memory"}, [&bench] { bench.loop.drive.lock_memory = false; },
      "do not lock memory");
  flags.Flag(
      "--require-rt", {"loop.drive.require_rt"}, [&bench] { bench.loop.drive.require_rt = true; },
      "refused real-time set-up is an error");
  flags.Flag(
      "--allow-deep-idle", {"loop.drive.allow_deep_idle"},
      [&bench] { bench.loop.drive.allow_deep_idle = true; },
      "do not hold the CPUs out of deep idle states (/dev/cpu_dma_latency) in real time");
  flags.Option("--lcm-url", "lcm.url", bench.lcm_url,
               "LCM URL (default stays on this host: ttl=0)");
  app.add_flag("--no-lcm", no_lcm, "publish nothing (tests)");
  flags
      .Option("--run", "scenario.run", bench.scenario.run,
              "start a sequence at once: none (wait for LCM commands) or paper")
      ->check(CLI::IsMember({"none", "paper"}));
  flags
      .Option("--identification-s", "identification.duration_s", bench.identification.duration_s,
              "identification time of --run paper [s]")
      ->check(CLI::Range(0.001, 1.0));
  flags
      .Option("--control-s", "scenario.control_s", bench.scenario.control_s,
              "control time of --run paper [s]")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--exit-when-done", exit_when_done, "exit when the sequence ends");
  app.add_flag("--exit-on-fault", exit_on_fault, "exit (code 1) once a fault is latched");
  app.add_option("--summary", summary_path, "write the run's JSON summary here at exit");
  app.add_flag("--progress", progress, "print progress lines to stderr");
  flags
      .Option("--max-missed", "loop.drive.max_missed", bench.loop.drive.max_missed,
              "FAULT after this many periods without a sample")
      ->check(CLI::Range(0, 100000));
  app.add_option("--max-late-per-block", max_late_per_block,
                 "real time: FAULT (overrun_burst) when more cycles than this of 1000 woke a "
                 "period or more late (0: off)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  flags
      .Option("--over-current-trip-A", "limits.over_current_trip_A",
              bench.limits.over_current_trip_A, "over-current trip (0: off) [A]")
      ->check(CLI::NonNegativeNumber);
  flags.Flag(
      "--paper-excitation", {"identification.excitation", "limits.over_current_trip_A"},
      [&] {
        bench.identification.excitation = "paper";
        bench.limits.over_current_trip_A = 0.0;
      },
      "the paper's exact 70 V input (~66 A on its motor; turns the over-current trip off)");
  flags.Flag(
      "--all-phases", {"identification.phases"},
      [&bench] {
        bench.identification.phases = {1, 2, 3};
      },
      "stack all three phase equations in (18)");
  flags
      .Option("--emf-advance", "gains.emf_advance_periods", bench.gains.emf_advance_periods,
              "back-EMF cancellation advance [periods]")
      ->check(CLI::Range(0.0, 2.0));
  flags
      .Option("--lockstep-timeout-ms", "loop.drive.lockstep_timeout_ms",
              bench.loop.drive.lockstep_timeout_ms, "lockstep reply timeout [ms]")
      ->check(CLI::PositiveNumber);
  flags
      .Option("--connect-timeout-s", "driver.connect_timeout_s", bench.driver.connect_timeout_s,
              "wait this long for the emulator [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-run-s", max_run_s, "stop after this much sample time (0: no limit) [s]")
      ->check(CLI::NonNegativeNumber);
  bool fault_table = false;
  app.add_flag("--fault-table", fault_table,
               "print the fault table (markdown; docs/faults.md is this output) and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is exit 0; any bad flag or value is exit 2, with CLI11's message naming it.
    return app.exit(e) == 0 ? 0 : 2;
  }
  bench.loop.timing = timing;
  try {
    flags.Finish();
    bldc::config::ValidateBench(loaded);
  } catch (const ConfigError& e) {
    return Fail(2, e.what());
  }
  if (bench.identification.excitation == "paper" && !flags.print_config()) {
    std::cerr << "bldc-drive: warning: the paper's excitation drives the paper's motor to ~66 A "
                 "(rating 10 A)"
              << (bench.limits.over_current_trip_A > 0.0 ? "; the over-current trip is on"
                                                         : "; over-current trip off")
              << ". Emulator use only.\n";
  }
  const std::string& driver_kind = bench.driver.kind;
  const std::string& can_if = bench.driver.can.interface;
  const int node_id = static_cast<int>(bench.driver.can.node_id);
  const double period_us = bench.loop.period_us;
  const std::string& lcm_url = bench.lcm_url;
  const bool require_rt = bench.loop.drive.require_rt;

  DriveServerConfig cfg;
  cfg.timing = timing == "lockstep" ? Timing::kLockstep : Timing::kRealtime;
  cfg.controller = bldc::config::MakeDriveControllerConfig(bench);
  const auto& core = cfg.controller.core;
  cfg.realtime.cpu = static_cast<int>(bench.loop.drive.cpu);  // pinning helps lockstep too
  cfg.controller.max_late_cycles_per_block = max_late_per_block;
  if (cfg.timing == Timing::kRealtime) {
    cfg.realtime.priority = static_cast<int>(bench.loop.drive.priority);
    cfg.realtime.lock_memory = bench.loop.drive.lock_memory;
  }
  cfg.require_rt = require_rt;
  cfg.lockstep_timeout_s = bench.loop.drive.lockstep_timeout_ms * 1e-3;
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
  if (bench.scenario.run == "paper") {
    bldc::core::DriveCommand start;
    start.type = bldc::core::CommandType::kStartIdentification;
    start.seq = 0;
    start.identification_s = bench.identification.duration_s;
    start.control_s = bench.scenario.control_s;
    cfg.initial_command = start;
  }
  if (const std::string msg = bldc::drive::ValidateDriveServerConfig(cfg); !msg.empty()) {
    return Fail(2, bldc::config::NameKey(loaded.origins, msg,
                                         {{"SCHED_FIFO priority", "loop.drive.priority"},
                                          {"cpu", "loop.drive.cpu"},
                                          {"lockstep_timeout_s", "loop.drive.lockstep_timeout_ms"}},
                                         "loop.drive"));
  }
  if (fault_table) {
    bldc::drive::FaultSettings faults = bldc::drive::FaultSettingsOf(cfg);
    faults.can_watchdog_ms = bench.driver.can.watchdog_ms;
    faults.can_max_e2e_failures = bench.driver.can.max_e2e_failures;
    std::fputs(bldc::drive::FaultTableMarkdown(faults).c_str(), stdout);
    return 0;
  }
  if (driver_kind == "can" && can_if.empty()) {
    return Fail(2, loaded.origins.Error("driver.can.interface",
                                        "driver.kind = \"can\" needs the CAN interface (--can-if, "
                                        "e.g. can0; see scripts/can-up)"));
  }
  if (driver_kind != "can" && (can_if_option->count() > 0 || node_id_option->count() > 0)) {
    return Fail(2, "--can-if / --node-id need --driver can");
  }
  if (flags.print_config()) {
    std::cout << bldc::config::ToToml(
        bench,
        "bldc-drive --print-config: the effective configuration (defaults < --config "
        "FILE < flags).\nbldc-plant's keys ([motor] unless true_params = \"motor\", "
        "[loop.plant], [plant], the\nscenario's load and noise) are the file's, checked "
        "for type only: the file configures both.");
    return 0;
  }

  bldc::rt::InstallStopSignalHandlers();
  // Deep C-state exits add tens of µs to every wake-up; cyclictest avoids them the same way.
  std::optional<bldc::rt::CpuLatencyGuard> latency_guard;
  if (cfg.timing == Timing::kRealtime && !bench.loop.drive.allow_deep_idle) {
    latency_guard.emplace(0);
    if (!latency_guard->active()) {
      if (require_rt) return Fail(1, "--require-rt: " + latency_guard->error());
      std::cerr << "bldc-drive: warning: CPUs may enter deep idle states: "
                << latency_guard->error() << "\n";
    }
  }
  const bool lockstep = cfg.timing == Timing::kLockstep;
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
      const bldc::config::CanSection& can_cfg = bench.driver.can;
      ccfg.open_timeout_ns = static_cast<std::int64_t>(can_cfg.open_timeout_ms * 1e6);
      ccfg.reply_timeout_ns = static_cast<std::int64_t>(
          can_cfg.reply_timeout_us > 0.0 ? can_cfg.reply_timeout_us * 1e3
                                         : bench.loop.drive.lockstep_timeout_ms * 1e6);
      ccfg.max_e2e_failures = static_cast<std::uint32_t>(can_cfg.max_e2e_failures);
      ccfg.watchdog_ns = static_cast<std::int64_t>(can_cfg.watchdog_ms * 1e6);
      auto can = std::make_unique<bldc::drivers::CanDriver>(std::move(bus), ccfg);
      can->Open();  // probes the node: throws naming it when nothing answers
      driver = std::move(can);
      link = fmt::format("CAN {} node {}", can_if, node_id);
    } else {
      bldc::drivers::EmulatorDriverConfig ecfg;
      ecfg.socket_path = bench.driver.socket;
      ecfg.lockstep = lockstep;
      ecfg.connect_timeout_ns = static_cast<std::int64_t>(bench.driver.connect_timeout_s * 1e9);
      auto emulator = std::make_unique<bldc::drivers::EmulatorDriver>(ecfg);
      emulator->Open();
      const auto& hello = emulator->Hello();
      if (std::abs(hello.period_s - core.period_s) > 1e-12) {
        return Fail(2, fmt::format("--period-us {} does not match the emulator's period of {} us",
                                   period_us, hello.period_s * 1e6));
      }
      truth = hello.params;
      driver = std::move(emulator);
      link = "emulator via " + bench.driver.socket;
    }
    const std::string& true_params = bench.scenario.true_params;
    if (true_params == "paper") truth = bldc::core::PaperMotor();
    if (true_params == "motor") truth = bench.motor;
    if (true_params == "none") truth.reset();
    std::cerr << fmt::format("bldc-drive: {} ({}), period {} us, LCM {}\n", link, timing, period_us,
                             no_lcm ? "off" : lcm_url);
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
}  // namespace

int main(int argc, char** argv) {
  // Nothing may escape main: what the handlers in Run miss (set-up before its try, a
  // std::bad_alloc) is a message and exit code 1, not std::terminate.
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bldc-drive: %s\n", e.what());
    return 1;
  }
}
