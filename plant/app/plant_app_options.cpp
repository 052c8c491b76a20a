#include "plant_app_options.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/config/command_line.hpp"
#include "bldc/rt/realtime_setup.hpp"

namespace bldc::plant::app {
namespace {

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

}  // namespace

std::int64_t PlantAppOptions::Period_ns() const noexcept {
  return static_cast<std::int64_t>(std::llround(period_us * 1e3));
}

std::int64_t PlantAppOptions::Spin_ns() const noexcept {
  return static_cast<std::int64_t>(std::llround(spin_us * 1e3));
}

std::int64_t PlantAppOptions::StallAbsorb_ns() const noexcept {
  const bool applies =
      timing == core::Timing::kRealtime && can_interface.empty() && stall_absorb_periods > 0;
  return applies ? stall_absorb_periods * Period_ns() : 0;
}

std::int64_t PlantAppOptions::StallLimit_ns() const noexcept {
  return StallAbsorb_ns() > 0 ? static_cast<std::int64_t>(std::llround(stall_limit_ms * 1e6)) : 0;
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
  o.timing = core::ValueOrAbort(core::ParseTiming(c.loop.timing.value_or("lockstep")),
                                "loop.timing: a choice of the schema");
  o.period_us = c.loop.period_us;
  o.noise = c.scenario.noise;
  o.snr_db = c.scenario.snr_db;
  o.encoder_counts_per_rev = c.sensor.encoder_counts_per_rev;
  o.seed = static_cast<std::uint64_t>(c.scenario.seed);
  o.load_Nm = c.scenario.load_Nm;
  o.load_steps.clear();
  for (const config::LoadStep& s : c.scenario.load_steps) o.load_steps.push_back({s.t_s, s.tau_Nm});
  std::stable_sort(
      o.load_steps.begin(), o.load_steps.end(),
      [](const plant::LoadStep& a, const plant::LoadStep& b) { return a.t_s < b.t_s; });
  o.schedule.changes = c.scenario.schedule;
  o.load_active = core::ValueOrAbort(plant::ParseLoadActive(c.scenario.load_active),
                                     "scenario.load_active: a choice of the schema");
  const config::FrictionSection& f = c.scenario.friction;
  o.friction = {f.coulomb_Nm, f.stiction_Nm, f.stribeck_rad_s, f.viscous_Nm_s, f.smoothing_rad_s};
  o.params = c.motor;
  o.watchdog_ms = c.plant.watchdog_ms.value_or(o.timing == core::Timing::kRealtime
                                                   ? config::PlantSection::kRealtimeWatchdog_ms
                                                   : config::PlantSection::kLockstepWatchdog_ms);
  o.trip_current_A = c.plant.trip_current_A;
  o.hold_periods = c.plant.hold_periods;
  o.setpoint_delay_periods = c.plant.setpoint_delay_periods;
  o.stall_absorb_periods = c.plant.stall_absorb_periods;
  o.stall_limit_ms = c.plant.stall_limit_ms;
  o.lcm_url = c.lcm_url;
  o.name = c.lcm_name;
  o.cpu = static_cast<int>(c.loop.plant.cpu);
  o.priority = static_cast<int>(c.loop.plant.priority);
  o.require_rt = c.loop.plant.require_rt;
  o.spin_us = c.loop.plant.spin_us;
  o.shared_memory = c.loop.plant.shared_memory;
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
  flags.DeclareFlags(config::kPlant);
  bool no_lcm = false;
  PlantAppOptions& session = r.options;  // the flags that are no configuration
  app.add_flag("--no-lcm", no_lcm, "publish no telemetry");
  app.add_option("--max-periods", session.max_periods, "exit after this many periods (tests)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62));
  app.add_flag("--quiet", session.quiet, "no start banner and exit summary");
  bool check_config = false;
  app.add_flag("--check-config", check_config,
               "check the configuration and flags as a run would, then exit: 0 and nothing "
               "printed when valid, 2 and the reason otherwise (opens nothing)");
  std::vector<std::string> injections;
  app.add_option("--inject", injections,
                 "inject a fault to test the drive: KIND@PERIOD[:VALUE], KIND drop, duplicate, "
                 "delay (ms), corrupt, nan, spike (A), stuck (repeatable; socket transport only)");

  if (const auto stop = config::ParseCommandLine(app, argc, argv)) {
    if (stop->exit_code != 0) return fail(stop->message);
    r.exit_code = 0;
    r.message = stop->message;
    return r;
  }
  if (!c.loop.timing) c.loop.timing = "lockstep";  // bldc-plant's default
  if (!c.plant.watchdog_ms) {
    c.plant.watchdog_ms = c.loop.timing == "realtime" ? config::PlantSection::kRealtimeWatchdog_ms
                                                      : config::PlantSection::kLockstepWatchdog_ms;
  }
  try {
    flags.Finish();
    if (flags.OptionFor("driver.can.interface")->count() > 0) {  // --can-if: be the inverter
      c.driver.kind = "can";
      loaded.origins.where["driver.kind"] = "--can-if";
    }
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
  if (const core::Invalid m = ValidatePlantAppOptions(r.options); !m.empty()) {
    return fail(loaded.origins.Error(m.field(), m.problem()));
  }
  if (check_config) {
    r.exit_code = 0;
    r.message.clear();
    return r;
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

core::Invalid ValidatePlantAppOptions(const PlantAppOptions& o) {
  if (o.socket_path.empty()) return core::Invalid("driver.socket", "must not be empty");
  if (o.watchdog_ms > 0.0 && o.watchdog_ms * 1e3 < o.period_us) {
    return core::Invalid(
        "plant.watchdog_ms",
        Number(o.watchdog_ms) + " ms is shorter than one period (" + Number(o.period_us) + " us)");
  }
  if (o.StallAbsorb_ns() > 0 && o.hold_periods > 0 && o.stall_absorb_periods >= o.hold_periods) {
    return core::Invalid(
        "plant.stall_absorb_periods",
        std::to_string(o.stall_absorb_periods) +
            " periods is not below plant.hold_periods = " + std::to_string(o.hold_periods) +
            " (the set-point would coast before the stall is absorbed)");
  }
  if (o.StallAbsorb_ns() > 0 && o.stall_limit_ms * 1e6 < static_cast<double>(o.StallAbsorb_ns())) {
    return core::Invalid("plant.stall_limit_ms", Number(o.stall_limit_ms) +
                                                     " ms is shorter than the stall bound of "
                                                     "plant.stall_absorb_periods");
  }
  if (const std::string m = plant::ValidatePlantConfig(MakePlantConfig(o)); !m.empty()) {
    return core::Invalid("scenario", "plant configuration: " + m);
  }
  rt::RealtimeRequest req;
  req.cpu = o.cpu;
  req.priority = o.priority;
  if (std::string m = rt::ValidateRealtimeRequest(req); !m.empty()) {
    while (!m.empty() && m.back() == '\n') m.pop_back();
    return core::Invalid("loop.plant.cpu", "--cpu / --priority: " + m);
  }
  if (o.priority > 0 && o.timing != core::Timing::kRealtime) {
    return core::Invalid("loop.plant.priority",
                         "--priority " + std::to_string(o.priority) + " needs --timing realtime");
  }
  return {};
}

plant::PlantConfig MakePlantConfig(const PlantAppOptions& o) {
  plant::PlantConfig c;
  c.params = o.params;
  c.load.constant_Nm = o.load_Nm;
  c.integrator = o.integrator;
  c.load.steps = o.load_steps;
  c.load.active = o.load_active;
  c.load.friction = o.friction;
  c.schedule = o.schedule;
  c.noise.seed = o.seed;
  c.noise.encoder_counts_per_rev = o.encoder_counts_per_rev;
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
  s << (o.load_active == plant::LoadActive::kAlways ? " always" : " while driven");
  if (!o.schedule.empty()) s << ", " << o.schedule.changes.size() << " scheduled changes";
  if (o.friction.enabled()) {
    s << ", friction " << Number(o.friction.coulomb_Nm) << "/" << Number(o.friction.stiction_Nm)
      << " N*m + " << Number(o.friction.viscous_Nm_s) << " N*m*s/rad";
  }
  s << ", Rs " << Number(o.params.Rs_Ohm) << " Ohm L " << Number(o.params.L_H) << " H ep "
    << Number(o.params.ep_Nm_A) << " N*m/A J " << Number(o.params.J_kgm2) << " kg*m^2";
  s << ", watchdog ";
  if (o.watchdog_ms > 0.0) {
    s << Number(o.watchdog_ms) << " ms";
  } else {
    s << "off";
  }
  if (o.StallAbsorb_ns() > 0) {
    s << ", host stalls of >= " << o.stall_absorb_periods << " periods absorbed up to "
      << Number(o.stall_limit_ms) << " ms";
  } else if (o.timing == core::Timing::kRealtime && o.can_interface.empty()) {
    s << ", host stalls not absorbed";
  }
  if (o.timing == core::Timing::kRealtime) {
    s << ", set-point held <= ";
    if (o.hold_periods > 0) {
      s << o.hold_periods << " periods";
    } else {
      s << "until the next";
    }
  }
  if (o.setpoint_delay_periods > 0) {
    s << ", set-points applied " << o.setpoint_delay_periods << " period"
      << (o.setpoint_delay_periods == 1 ? "" : "s") << " late";
  }
  if (o.can_interface.empty()) {
    s << ", socket " << o.socket_path;
  } else {
    s << ", CAN " << o.can_interface << " node " << o.node_id;
  }
  s << ", LCM " << (o.lcm ? o.lcm_url + " as " + o.name : std::string("off"));
  if (o.cpu >= 0) s << ", cpu " << o.cpu;
  if (o.priority > 0) s << ", SCHED_FIFO " << o.priority;
  if (o.spin_us > 0.0) s << ", spin " << Number(o.spin_us) << " us";
  return s.str();
}

}  // namespace bldc::plant::app
