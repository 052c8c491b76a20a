/// bldc-drive: the drive server. Hosts the algebraic identifier and the GPI cascade in a
/// SCHED_FIFO control thread behind a Driver (the emulator over a local socket, or an inverter
/// on a CAN FD bus), with every signal on LCM.

#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/config/command_line.hpp"
#include "bldc/core/check.hpp"
#include "bldc/drivers/can_driver.hpp"
#include "bldc/drivers/emulator_driver.hpp"
#include "bldc/rt/cpu_latency_guard.hpp"
#include "bldc/rt/stop_flag.hpp"
#include "bldc/server/drive_server.hpp"
#include "bldc/server/fault_text.hpp"
#include "bldc/transport/can_socket_bus.hpp"
#include "bldc/wire/can_inverter_protocol.hpp"

namespace {

using bldc::server::DriveServerConfig;
using bldc::server::Timing;

int Fail(int code, const std::string& msg) {
  std::cerr << "bldc-drive: " << msg << "\n";
  return code;
}

/// A start-up failure with the process's exit code (1: the hardware, 2: the configuration).
struct StartError : std::runtime_error {
  StartError(int code, const std::string& what) : std::runtime_error(what), exit_code(code) {}
  int exit_code;
};

/// What one run of the program does, beside the configuration file's keys.
struct Session {
  bool no_lcm = false;
  bool exit_when_done = false;
  bool exit_on_fault = false;
  bool progress = false;
  bool fault_table = false;
  bool check_config = false;
  std::string summary_path;
  double max_run_s = 0.0;
  bldc::server::CommandLimits command_limits;
};

/// The session's flags; the configuration's flags come from its schema.
void DeclareSessionFlags(CLI::App& app, Session& s) {
  app.add_option("--arm-window-s", s.command_limits.arm_window_s,
                 "LCM commands that energise the motor need an ARM within this window [s] "
                 "(0: no arming; only where the LCM bus is trusted)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--command-max-age-s", s.command_limits.max_age_s,
                 "reject LCM commands whose utime is further than this from now [s] (0: off)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--command-rate-hz", s.command_limits.rate_limit_per_s,
                 "LCM commands accepted per second at most (bursts of 10)")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  app.add_flag("--no-lcm", s.no_lcm, "publish nothing (tests)");
  app.add_flag("--exit-when-done", s.exit_when_done, "exit when the sequence ends");
  app.add_flag("--exit-on-fault", s.exit_on_fault, "exit (code 1) once a fault is latched");
  app.add_option("--summary", s.summary_path, "write the run's JSON summary here at exit");
  app.add_flag("--progress", s.progress, "print progress lines to stderr");
  app.add_option("--max-run-s", s.max_run_s, "stop after this much sample time (0: no limit) [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--check-config", s.check_config,
               "check the configuration and flags as a run would, then exit: 0 and nothing "
               "printed when valid, 2 and the reason otherwise (opens nothing)");
  app.add_flag("--fault-table", s.fault_table,
               "print the fault table (markdown; docs/faults.md is this output) and exit");
}

/// The checks only the drive makes, across keys and flags. Throws ConfigError.
void CheckDriveKeys(const bldc::config::LoadedConfig& loaded,
                    const bldc::config::CliOverrides& flags) {
  const bldc::config::BenchConfig& bench = loaded.config;
  if (bench.driver.kind == "can" && bench.driver.can.interface.empty()) {
    throw bldc::config::ConfigError(loaded.origins.Error(
        "driver.can.interface",
        "driver.kind = \"can\" needs the CAN interface (--can-if, e.g. can0; see scripts/can-up)"));
  }
  if (bench.driver.kind != "can" && (flags.OptionFor("driver.can.interface")->count() > 0 ||
                                     flags.OptionFor("driver.can.node_id")->count() > 0)) {
    throw bldc::config::ConfigError("--can-if / --node-id need --driver can");
  }
}

/// The drive server's configuration: the bench's controller, loop and LCM settings and the
/// session's.
DriveServerConfig MakeServerConfig(const bldc::config::BenchConfig& bench, const Session& s) {
  DriveServerConfig cfg;
  cfg.timing =
      bldc::core::ValueOrAbort(bldc::core::ParseTiming(bench.loop.timing.value_or("realtime")),
                               "loop.timing: a choice of the schema");
  cfg.controller = bldc::config::MakeDriveStateMachineConfig(bench);
  cfg.realtime.cpu = static_cast<int>(bench.loop.drive.cpu);  // pinning helps lockstep too
  if (cfg.timing == Timing::kRealtime) {
    cfg.realtime.priority = static_cast<int>(bench.loop.drive.priority);
    cfg.realtime.lock_memory = bench.loop.drive.lock_memory;
  }
  cfg.require_rt = bench.loop.drive.require_rt;
  cfg.lockstep_timeout_s = bench.loop.drive.lockstep_timeout_ms * 1e-3;
  cfg.lcm_url = bench.lcm_url;
  cfg.name = bench.lcm_name;
  cfg.lcm_enabled = !s.no_lcm;
  cfg.exit_when_done = s.exit_when_done;
  cfg.exit_on_fault = s.exit_on_fault;
  cfg.progress = s.progress;
  cfg.max_run_s = s.max_run_s;
  cfg.driver_name = bench.driver.kind;
  cfg.command_limits.arm_window_s = s.command_limits.arm_window_s;
  cfg.command_limits.max_age_s = s.command_limits.max_age_s;
  cfg.command_limits.rate_limit_per_s = s.command_limits.rate_limit_per_s;
  if (bench.scenario.run == "paper") {
    bldc::core::DriveCommand start;
    start.type = bldc::core::CommandType::kStartIdentification;
    start.seq = 0;
    start.identification_s = bench.identification.duration_s;
    start.control_s = bench.scenario.control_s;
    cfg.initial_command = start;
  }
  return cfg;
}

/// An open link to the power stage, with the true parameters it reports (the emulator's).
struct OpenedDriver {
  std::unique_ptr<bldc::drivers::Driver> driver;
  std::optional<bldc::core::MotorParams> truth;
  std::string description;       ///< for the start banner
  double peer_watchdog_s = 0.0;  ///< DriveServerConfig::peer_watchdog_s
};

/// Opens the inverter on CAN the configuration names and probes its node. Throws StartError
/// or the driver's std::runtime_error naming what did not answer.
OpenedDriver OpenCanDriver(const bldc::config::BenchConfig& bench, bldc::core::Timing timing) {
  const bldc::config::CanSection& can_cfg = bench.driver.can;
  const auto node = static_cast<std::uint8_t>(can_cfg.node_id);
  const std::uint32_t ids[] = {
      bldc::wire::InverterCanId(bldc::wire::InverterMessage::kFault, node),
      bldc::wire::InverterCanId(bldc::wire::InverterMessage::kFeedback, node),
      bldc::wire::InverterCanId(bldc::wire::InverterMessage::kHeartbeat, node)};
  auto bus = std::make_unique<bldc::transport::SocketCanBus>(can_cfg.interface, ids);
  if (!bus->FdEnabled()) {
    throw StartError(1, fmt::format("CAN interface '{}' carries classic CAN only (MTU 16); the "
                                    "inverter protocol needs CAN FD: ip link set {} up type can "
                                    "bitrate 1000000 dbitrate 5000000 fd on (vcan: mtu 72)",
                                    can_cfg.interface, can_cfg.interface));
  }
  bldc::drivers::CanDriverConfig ccfg;
  ccfg.node_id = node;
  ccfg.timing = timing;
  ccfg.open_timeout_ns = static_cast<std::int64_t>(can_cfg.open_timeout_ms * 1e6);
  ccfg.reply_timeout_ns = static_cast<std::int64_t>(
      can_cfg.reply_timeout_us > 0.0 ? can_cfg.reply_timeout_us * 1e3
                                     : bench.loop.drive.lockstep_timeout_ms * 1e6);
  ccfg.max_e2e_failures = static_cast<std::uint32_t>(can_cfg.max_e2e_failures);
  ccfg.watchdog_ns = static_cast<std::int64_t>(can_cfg.watchdog_ms * 1e6);
  auto can = std::make_unique<bldc::drivers::CanDriver>(std::move(bus), ccfg);
  can->Open();  // probes the node: throws naming it when nothing answers
  // The CAN protocol does not announce the inverter's command watchdog: the configuration does.
  const double peer_watchdog_s =
      timing == bldc::core::Timing::kLockstep ? can_cfg.inverter_watchdog_ms * 1e-3 : 0.0;
  return {std::move(can), std::nullopt,
          fmt::format("CAN {} node {}", can_cfg.interface, can_cfg.node_id), peer_watchdog_s};
}

/// Connects to the emulator and checks that it steps the drive's period. Throws StartError
/// or the driver's std::runtime_error.
OpenedDriver OpenEmulatorDriver(const bldc::config::BenchConfig& bench, bldc::core::Timing timing) {
  bldc::drivers::EmulatorDriverConfig ecfg;
  ecfg.socket_path = bench.driver.socket;
  ecfg.timing = timing;
  ecfg.connect_timeout_ns = static_cast<std::int64_t>(bench.driver.connect_timeout_s * 1e9);
  ecfg.spin_ns = static_cast<std::int64_t>(std::llround(bench.driver.spin_us * 1e3));
  auto emulator = std::make_unique<bldc::drivers::EmulatorDriver>(ecfg);
  emulator->Open();
  const auto& hello = emulator->Hello();
  const double period_s = bench.loop.period_us / 1e6;
  if (std::abs(hello.period_s - period_s) > 1e-12) {
    throw StartError(2, fmt::format("--period-us {} does not match the emulator's period of {} us",
                                    bench.loop.period_us, hello.period_s * 1e6));
  }
  std::optional<bldc::core::MotorParams> truth = hello.params;
  return {std::move(emulator), truth, "emulator via " + bench.driver.socket,
          static_cast<double>(hello.watchdog_ns) * 1e-9};
}

/// The power stage driver.kind names, open, with the parameters to score against
/// (scenario.true_params).
OpenedDriver OpenDriver(const bldc::config::BenchConfig& bench) {
  const bldc::core::Timing timing =
      bldc::core::ValueOrAbort(bldc::core::ParseTiming(bench.loop.timing.value_or("realtime")),
                               "loop.timing: a choice of the schema");
  OpenedDriver opened =
      bench.driver.kind == "can" ? OpenCanDriver(bench, timing) : OpenEmulatorDriver(bench, timing);
  const std::string& true_params = bench.scenario.true_params;
  if (true_params == "paper") opened.truth = bldc::core::PaperMotor();
  if (true_params == "motor") opened.truth = bench.motor;
  if (true_params == "none") opened.truth.reset();
  return opened;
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
  Session session;
  CLI::App app{"bldc-drive: BLDC drive server (algebraic identification + GPI cascade)"};
  bldc::config::CliOverrides flags(app, loaded);
  flags.AddConfigFlags();
  flags.DeclareFlags(bldc::config::kDrive);
  DeclareSessionFlags(app, session);
  if (const auto stop = bldc::config::ParseCommandLine(app, argc, argv)) {
    return bldc::config::PrintCommandLineExit(*stop, "bldc-drive");
  }
  if (!bench.loop.timing) bench.loop.timing = "realtime";  // the drive's default
  try {
    flags.Finish();
    bldc::config::ValidateBench(loaded);
    CheckDriveKeys(loaded, flags);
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
  const DriveServerConfig cfg = MakeServerConfig(bench, session);
  if (const std::string msg = bldc::server::ValidateDriveServerConfig(cfg); !msg.empty()) {
    return Fail(2, msg);
  }
  if (session.check_config) return 0;
  if (session.fault_table) {
    bldc::server::FaultSettings faults = bldc::server::FaultSettingsOf(cfg);
    faults.can_watchdog_ms = bench.driver.can.watchdog_ms;
    faults.can_max_e2e_failures = bench.driver.can.max_e2e_failures;
    std::fputs(bldc::server::FaultTableMarkdown(faults).c_str(), stdout);
    return 0;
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
      if (cfg.require_rt) return Fail(1, "--require-rt: " + latency_guard->error());
      std::cerr << "bldc-drive: warning: CPUs may enter deep idle states: "
                << latency_guard->error() << "\n";
    }
  }
  try {
    OpenedDriver opened = OpenDriver(bench);
    std::cerr << fmt::format("bldc-drive: {} ({}), period {} us, LCM {}\n", opened.description,
                             *bench.loop.timing, bench.loop.period_us,
                             session.no_lcm ? "off" : bench.lcm_url + " as " + bench.lcm_name);
    DriveServerConfig run_cfg = cfg;
    run_cfg.peer_watchdog_s = opened.peer_watchdog_s;
    bldc::server::DriveServer server(run_cfg, std::move(opened.driver), opened.truth);
    const bldc::server::DriveRunResult result = server.Run();
    std::fputs(bldc::report::FormatSummaryTable(result.summary).c_str(), stdout);
    if (!session.summary_path.empty()) {
      std::ofstream out(session.summary_path);
      if (!out) return Fail(2, "cannot write summary file " + session.summary_path);
      out << bldc::report::ToJson(result.summary).dump(2) << "\n";
    }
    return result.exit_code;
  } catch (const StartError& e) {
    return Fail(e.exit_code, e.what());
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  }
}
}  // namespace

int main(int argc, char** argv) { return bldc::config::RunMain("bldc-drive", Run, argc, argv); }
