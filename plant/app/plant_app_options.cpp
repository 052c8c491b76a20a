#include "plant_app_options.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/rt/realtime_setup.hpp"

namespace bldc::plant::app {
namespace {

/// Parses "T_S:TAU_NM" (both finite, T_S >= 0). Returns an empty string on success.
std::string ParseLoadStep(const std::string& text, plant::LoadStep& out) {
  const std::string bad = "--load-step '" + text + "': expected T_S:TAU_NM";
  const auto colon = text.find(':');
  if (colon == std::string::npos) return bad + " (no ':')";
  const std::string t_text = text.substr(0, colon);
  const std::string tau_text = text.substr(colon + 1);
  const auto parse = [](const std::string& s, double& v) {
    if (s.empty()) return false;
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s.c_str(), &end);
    return errno == 0 && end == s.c_str() + s.size() && std::isfinite(v);
  };
  double t_s = 0.0;
  double tau_Nm = 0.0;
  if (!parse(t_text, t_s) || t_s < 0.0) return bad + " with a finite T_S >= 0";
  if (!parse(tau_text, tau_Nm)) return bad + " with a finite TAU_NM";
  out = plant::LoadStep{t_s, tau_Nm};
  return {};
}

std::string Number(double v) { return fmt::format("{}", v); }

/// Parses "KIND@PERIOD[:VALUE]". Returns an empty string on success.
std::string ParseInjection(const std::string& text, Injection& out) {
  std::string bad = "--inject '" + text +
                    "': expected KIND@PERIOD[:VALUE], KIND one of drop, duplicate, "
                    "delay (VALUE ms), corrupt, nan, spike (VALUE A), stuck";
  const auto at = text.find('@');
  if (at == std::string::npos) return bad;
  const std::string kind = text.substr(0, at);
  std::string rest = text.substr(at + 1);
  std::string value_text;
  if (const auto colon = rest.find(':'); colon != std::string::npos) {
    value_text = rest.substr(colon + 1);
    rest = rest.substr(0, colon);
  }
  using K = Injection::Kind;
  const std::pair<const char*, K> kinds[] = {{"drop", K::kDrop},   {"duplicate", K::kDuplicate},
                                             {"delay", K::kDelay}, {"corrupt", K::kCorrupt},
                                             {"nan", K::kNan},     {"spike", K::kSpike},
                                             {"stuck", K::kStuck}};
  bool found = false;
  for (const auto& [name, k] : kinds) {
    if (kind == name) {
      out.kind = k;
      found = true;
    }
  }
  if (!found) return bad + " (unknown KIND '" + kind + "')";
  char* end = nullptr;
  errno = 0;
  const long long period = std::strtoll(rest.c_str(), &end, 10);
  if (rest.empty() || errno != 0 || *end != '\0' || period < 1) {
    return bad + " (PERIOD must be an integer >= 1)";
  }
  out.period = period;
  const bool needs_value = out.kind == K::kDelay || out.kind == K::kSpike;
  if (needs_value != !value_text.empty()) {
    return bad + (needs_value ? " (this KIND needs :VALUE)" : " (this KIND takes no VALUE)");
  }
  if (needs_value) {
    errno = 0;
    out.value = std::strtod(value_text.c_str(), &end);
    if (errno != 0 || *end != '\0' || !std::isfinite(out.value) ||
        (out.kind == K::kDelay && !(out.value > 0.0 && out.value <= 10000.0))) {
      return bad + " (VALUE must be a finite number; delay in (0, 10000] ms)";
    }
  }
  return {};
}

/// CLI11's PositiveNumber prints DBL_MAX in its message; this one says what it means.
CLI::Validator PositiveFinite() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || errno != 0 || end != text.c_str() + text.size() || !std::isfinite(v) ||
            v <= 0.0) {
          return "Value " + text + " must be a finite number > 0";
        }
        return {};
      },
      "POSITIVE");
}

}  // namespace

std::int64_t PlantAppOptions::Period_ns() const noexcept {
  return static_cast<std::int64_t>(std::llround(period_us * 1e3));
}

std::int64_t PlantAppOptions::Spin_ns() const noexcept {
  return static_cast<std::int64_t>(std::llround(spin_us * 1e3));
}

std::int64_t PlantAppOptions::Watchdog_ns() const noexcept {
  return static_cast<std::int64_t>(std::llround(watchdog_ms * 1e6));
}

config::BenchConfig PlantDefaults() {
  config::BenchConfig c;  // the plant's own defaults where they differ from the drive's
  return c;
}

PlantAppOptions MakePlantAppOptions(const config::BenchConfig& c) {
  PlantAppOptions o;
  o.socket_path = c.driver.socket;
  o.can_interface = c.driver.kind == "can" ? c.driver.can.interface : std::string();
  o.node_id = static_cast<int>(c.driver.can.node_id);
  o.heartbeat_ms = c.plant.heartbeat_ms;
  o.bus_V = c.plant.bus_V;
  o.timing = c.loop.timing.value_or("lockstep") == "realtime" ? core::Timing::kRealtime
                                                              : core::Timing::kLockstep;
  o.period_us = c.loop.period_us;
  o.noise = c.scenario.noise;
  o.snr_db = c.scenario.snr_db;
  o.seed = static_cast<std::uint64_t>(c.scenario.seed);
  o.load_Nm = c.scenario.load_Nm;
  o.load_steps.clear();
  for (const config::LoadStep& s : c.scenario.load_steps) o.load_steps.push_back({s.t_s, s.tau_Nm});
  std::stable_sort(
      o.load_steps.begin(), o.load_steps.end(),
      [](const plant::LoadStep& a, const plant::LoadStep& b) { return a.t_s < b.t_s; });
  o.params = c.motor;
  o.watchdog_ms = c.plant.watchdog_ms.value_or(o.timing == core::Timing::kRealtime ? 50.0 : 500.0);
  o.trip_current_A = c.plant.trip_current_A;
  o.hold_periods = c.plant.hold_periods;
  o.lcm_url = c.lcm_url;
  o.cpu = static_cast<int>(c.loop.plant.cpu);
  o.priority = static_cast<int>(c.loop.plant.priority);
  o.require_rt = c.loop.plant.require_rt;
  o.spin_us = c.loop.plant.spin_us;
  o.integrator = plant::ParseIntegratorKind(c.plant.integrator).value_or(o.integrator);
  return o;
}

ParseOutcome ParsePlantAppOptions(int argc, const char* const* argv) {
  ParseOutcome r;
  const auto fail = [&r](const std::string& msg) {
    r.exit_code = 2;
    r.message = "bldc-plant: " + msg;
    return r;
  };
  // defaults < --config FILE < flags: the file's values are the flags' defaults.
  config::LoadedConfig loaded;
  try {
    loaded = config::LoadOrDefaults(config::FindConfigPath(argc, argv), PlantDefaults());
  } catch (const config::ConfigError& e) {
    return fail(e.what());
  }
  config::BenchConfig& c = loaded.config;
  CLI::App app{
      "bldc-plant: the SUNDIALS motor emulator behind the drive (AF_UNIX socket, or a virtual "
      "CAN FD inverter with --can-if)"};
  config::CliOverrides flags(app, loaded);
  flags.AddConfigFlags();
  std::string timing = c.loop.timing.value_or("lockstep");
  std::vector<std::string> load_steps;
  bool no_lcm = false;
  // Unset: 50 ms in real time, 500 ms in lockstep (the timing may come from a flag).
  double watchdog_ms = c.plant.watchdog_ms.value_or(0.0);
  PlantAppOptions& session = r.options;  // the flags that are no configuration
  flags.Option("--socket", "driver.socket", c.driver.socket, "socket path to listen on");
  auto* can_if = flags.Option("--can-if", "driver.can.interface", c.driver.can.interface,
                              "be a virtual inverter on this CAN FD interface (e.g. vcan0) "
                              "instead of serving the socket (driver.kind = \"can\")");
  flags.Track(can_if, {"driver.kind"});
  flags
      .Option("--node-id", "driver.can.node_id", c.driver.can.node_id,
              "the virtual inverter's CAN node id")
      ->check(CLI::Range(0, 15));
  flags
      .Option("--heartbeat-ms", "plant.heartbeat_ms", c.plant.heartbeat_ms,
              "CAN Heartbeat period [ms]")
      ->check(CLI::Range(1.0, 10000.0));
  flags
      .Option("--timing", "loop.timing", timing,
              "lockstep: one period per command; realtime: wall clock")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  flags.Option("--period-us", "loop.period_us", c.loop.period_us, "plant period [us]")
      ->check(CLI::Range(1.0, 1e6));
  flags
      .Option("--snr-db", "scenario.snr_db", c.scenario.snr_db,
              "measurement SNR [dB] (NOTES.md definition)")
      ->check(CLI::Range(-60.0, 200.0));
  flags.Flag(
      "--no-noise", {"scenario.noise"}, [&c] { c.scenario.noise = false; },
      "noise-free measurements");
  flags.Option("--seed", "scenario.seed", c.scenario.seed, "noise seed")
      ->check(CLI::Range(std::int64_t{0}, std::numeric_limits<std::int64_t>::max()));
  flags
      .Option("--integrator", "plant.integrator", c.plant.integrator,
              "plant integrator: arkode-erk (explicit, fast) or cvode (BDF, the reference)")
      ->check(CLI::IsMember({"arkode-erk", "cvode"}));
  flags.Option("--load-Nm", "scenario.load_Nm", c.scenario.load_Nm, "constant load torque [N*m]")
      ->check(CLI::Range(-100.0, 100.0));
  flags.Track(app.add_option("--load-step", load_steps,
                             "load step T_S:TAU_NM (repeatable; replaces the file's list)"),
              {"scenario.load_steps"});
  flags.Option("--Rs-Ohm", "motor.Rs_Ohm", c.motor.Rs_Ohm, "phase resistance [Ohm]")
      ->check(PositiveFinite());
  flags.Option("--L-H", "motor.L_H", c.motor.L_H, "lumped inductance Ls + M [H]")
      ->check(PositiveFinite());
  flags.Option("--ep-Nm-A", "motor.ep_Nm_A", c.motor.ep_Nm_A, "back-EMF / torque constant [N*m/A]")
      ->check(PositiveFinite());
  flags.Option("--J-kgm2", "motor.J_kgm2", c.motor.J_kgm2, "rotor + load inertia [kg*m^2]")
      ->check(PositiveFinite());
  flags
      .Option("--trip-current-A", "plant.trip_current_A", c.plant.trip_current_A,
              "inverter over-current trip: bridge off, fault latched [A]; 0 = off")
      ->check(CLI::Range(0.0, 1e4));
  auto* watchdog =
      flags
          .Option(
              "--watchdog-ms", "plant.watchdog_ms", watchdog_ms,
              "no command for this long: zero voltage, bridge off [ms]; 0 = off (default: 50 in "
              "realtime, 500 in lockstep)")
          ->check(CLI::Range(0.0, 60000.0));
  flags
      .Option("--hold-periods", "plant.hold_periods", c.plant.hold_periods,
              "a set-point drives the bridge for at most this many periods, then the bridge "
              "coasts until the next one (real time: a late drive); 0 = until the next or the "
              "watchdog")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1000000}));
  flags.Option("--lcm-url", "lcm.url", c.lcm_url, "LCM provider for the truth telemetry");
  app.add_flag("--no-lcm", no_lcm, "publish no telemetry");
  flags
      .Option("--cpu", "loop.plant.cpu", c.loop.plant.cpu,
              "pin the plant loop to this CPU (-1: no pinning)")
      ->check(CLI::Range(-1, 4095));
  flags
      .Option("--priority", "loop.plant.priority", c.loop.plant.priority,
              "SCHED_FIFO priority of the loop (realtime timing; 0: none)")
      ->check(CLI::Range(0, 99));
  flags.Flag(
      "--require-rt", {"loop.plant.require_rt"}, [&c] { c.loop.plant.require_rt = true; },
      "exit if --cpu / --priority are not granted");
  flags
      .Option("--spin-us", "loop.plant.spin_us", c.loop.plant.spin_us,
              "lockstep: busy-poll this long for the next command before sleeping [us] "
              "(faster across CPUs, burns one)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--max-periods", session.max_periods, "exit after this many periods (tests)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62));
  app.add_flag("--quiet", session.quiet, "no start banner and exit summary");
  std::vector<std::string> injections;
  app.add_option("--inject", injections,
                 "inject a fault to test the drive: KIND@PERIOD[:VALUE], KIND drop, duplicate, "
                 "delay (ms), corrupt, nan, spike (A), stuck (repeatable; socket transport only)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    r.exit_code = 0;
    r.message = app.help();
    return r;
  } catch (const CLI::ParseError& e) {
    return fail(std::string(e.what()) + "\nRun with --help for the flags.");
  }
  c.loop.timing = timing;
  if (can_if->count() > 0) c.driver.kind = "can";
  const bool watchdog_set = watchdog->count() > 0 || c.plant.watchdog_ms.has_value();
  c.plant.watchdog_ms = watchdog_set ? watchdog_ms : timing == "realtime" ? 50.0 : 500.0;
  if (!load_steps.empty()) {
    c.scenario.load_steps.clear();
    for (const std::string& text : load_steps) {
      plant::LoadStep step;
      if (std::string msg = ParseLoadStep(text, step); !msg.empty()) return fail(msg);
      c.scenario.load_steps.push_back({step.t_s, step.tau_Nm});
    }
  }
  try {
    flags.Finish();
    config::ValidateBench(loaded);
  } catch (const config::ConfigError& e) {
    return fail(e.what());
  }
  if (c.driver.kind == "can" && c.driver.can.interface.empty()) {
    return fail(loaded.origins.Error("driver.can.interface",
                                     "driver.kind = \"can\" needs the CAN interface (--can-if, "
                                     "e.g. vcan0)"));
  }
  const std::int64_t max_periods = session.max_periods;
  const bool quiet = session.quiet;
  r.options = MakePlantAppOptions(c);
  r.options.max_periods = max_periods;
  r.options.quiet = quiet;
  r.options.lcm = !no_lcm;
  for (const std::string& text : injections) {
    Injection in;
    if (std::string msg = ParseInjection(text, in); !msg.empty()) return fail(msg);
    r.options.injections.push_back(in);
  }
  if (!r.options.injections.empty() && !r.options.can_interface.empty()) {
    return fail(
        "--inject works on the socket transport only (CAN faults are injected with "
        "FakeCanLink in the tests)");
  }
  if (std::string msg = ValidatePlantAppOptions(r.options); !msg.empty()) {
    return fail(flags.NameFlagKey(msg, "scenario"));
  }
  if (flags.print_config()) {
    r.exit_code = 0;
    r.message = config::ToToml(
        c,
        "bldc-plant --print-config: the effective configuration (defaults < --config FILE < "
        "flags).\nbldc-drive's keys ([limits], [identification], [gains], [loop.drive], the "
        "CAN timeouts,\nthe scenario's run and reference) are the file's: the file "
        "configures both.");
    r.message.pop_back();  // main adds the final newline
  }
  return r;
}

std::string ValidatePlantAppOptions(const PlantAppOptions& o) {
  if (!(std::isfinite(o.period_us) && o.period_us >= 1.0 && o.period_us <= 1e6)) {
    return "--period-us must be in [1, 1e6], got " + Number(o.period_us);
  }
  if (o.socket_path.empty()) return "--socket must not be empty";
  if (o.node_id < 0 || o.node_id > 15) {
    return "--node-id must be in [0, 15], got " + std::to_string(o.node_id);
  }
  if (!(std::isfinite(o.heartbeat_ms) && o.heartbeat_ms > 0.0)) {
    return "--heartbeat-ms must be > 0, got " + Number(o.heartbeat_ms);
  }
  if (const std::string m = core::ValidateMotorParams(o.params); !m.empty()) {
    return "motor parameter (--Rs-Ohm / --L-H / --ep-Nm-A / --J-kgm2): " + m;
  }
  if (!(std::isfinite(o.watchdog_ms) && o.watchdog_ms >= 0.0)) {
    return "--watchdog-ms must be >= 0, got " + Number(o.watchdog_ms);
  }
  if (o.watchdog_ms > 0.0 && o.watchdog_ms * 1e3 < o.period_us) {
    return "--watchdog-ms " + Number(o.watchdog_ms) + " is shorter than one period (" +
           Number(o.period_us) + " us)";
  }
  if (o.hold_periods < 0) {
    return "--hold-periods must be >= 0, got " + std::to_string(o.hold_periods);
  }
  if (const std::string m = plant::ValidatePlantConfig(MakePlantConfig(o)); !m.empty()) {
    return "plant configuration: " + m;
  }
  rt::RealtimeRequest req;
  req.cpu = o.cpu;
  req.priority = o.priority;
  if (std::string m = rt::ValidateRealtimeRequest(req); !m.empty()) {
    while (!m.empty() && m.back() == '\n') m.pop_back();
    return "--cpu / --priority: " + m;
  }
  if (o.priority > 0 && o.timing != core::Timing::kRealtime) {
    return "--priority " + std::to_string(o.priority) + " needs --timing realtime";
  }
  return {};
}

plant::PlantConfig MakePlantConfig(const PlantAppOptions& o) {
  plant::PlantConfig c;
  c.params = o.params;
  c.load.constant_Nm = o.load_Nm;
  c.integrator = o.integrator;
  c.load.steps = o.load_steps;
  c.noise.seed = o.seed;
  if (o.noise) {
    c.noise.mode = plant::NoiseMode::kSnr;
    c.noise.snr_db = o.snr_db;
  } else {
    c.noise.mode = plant::NoiseMode::kNone;
  }
  return c;
}

bool SetUpPlantLoopThread(const PlantAppOptions& o) {
  rt::RealtimeRequest req;
  req.cpu = o.cpu;
  req.priority = o.timing == core::Timing::kRealtime ? o.priority : 0;
  req.lock_memory = req.priority > 0;
  const rt::RealtimeReport report = rt::ApplyRealtimeToThisThread(req);
  if (report.AllGranted(req)) return true;
  std::string problems = report.problems;
  while (!problems.empty() && problems.back() == '\n') problems.pop_back();
  if (o.require_rt) {
    fmt::print(stderr, "bldc-plant: --require-rt: real-time set-up refused: {}\n", problems);
    return false;
  }
  fmt::print(stderr, "bldc-plant: warning: real-time set-up incomplete: {}\n", problems);
  return true;
}

std::string DescribeOptions(const PlantAppOptions& o) {
  std::ostringstream s;
  s << core::ToString(o.timing) << ", period " << Number(o.period_us) << " us, ";
  if (o.noise) {
    s << Number(o.snr_db) << " dB SNR seed " << o.seed;
  } else {
    s << "no noise";
  }
  s << ", load " << Number(o.load_Nm) << " N*m";
  if (!o.load_steps.empty()) s << " (+" << o.load_steps.size() << " steps)";
  s << ", Rs " << Number(o.params.Rs_Ohm) << " Ohm L " << Number(o.params.L_H) << " H ep "
    << Number(o.params.ep_Nm_A) << " N*m/A J " << Number(o.params.J_kgm2) << " kg*m^2";
  s << ", watchdog ";
  if (o.watchdog_ms > 0.0) {
    s << Number(o.watchdog_ms) << " ms";
  } else {
    s << "off";
  }
  if (o.timing == core::Timing::kRealtime) {
    s << ", set-point held <= ";
    if (o.hold_periods > 0) {
      s << o.hold_periods << " periods";
    } else {
      s << "until the next";
    }
  }
  if (o.can_interface.empty()) {
    s << ", socket " << o.socket_path;
  } else {
    s << ", CAN " << o.can_interface << " node " << o.node_id;
  }
  s << ", LCM " << (o.lcm ? o.lcm_url : std::string("off"));
  if (o.cpu >= 0) s << ", cpu " << o.cpu;
  if (o.priority > 0) s << ", SCHED_FIFO " << o.priority;
  if (o.spin_us > 0.0) s << ", spin " << Number(o.spin_us) << " us";
  return s.str();
}

}  // namespace bldc::plant::app
