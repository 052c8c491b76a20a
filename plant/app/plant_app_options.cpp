#include "plant_app_options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

// GCC 12 reports a false -Wnull-dereference inside libstdc++ when it inlines CLI11's string
// splitting into this file; CLI11 is not ours to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/core.h>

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

ParseOutcome ParsePlantAppOptions(int argc, const char* const* argv) {
  ParseOutcome r;
  PlantAppOptions& o = r.options;
  CLI::App app{
      "bldc-plant: the SUNDIALS motor emulator behind the drive (AF_UNIX socket, or a virtual "
      "CAN FD inverter with --can-if)"};
  std::string timing = "lockstep";
  std::vector<std::string> load_steps;
  bool no_noise = false;
  bool no_lcm = false;
  app.add_option("--socket", o.socket_path, "socket path to listen on")->capture_default_str();
  auto* can_if = app.add_option("--can-if", o.can_interface,
                                "be a virtual inverter on this CAN FD interface (e.g. vcan0) "
                                "instead of serving the socket");
  app.add_option("--node-id", o.node_id, "the virtual inverter's CAN node id")
      ->check(CLI::Range(0, 15))
      ->needs(can_if)
      ->capture_default_str();
  app.add_option("--heartbeat-ms", o.heartbeat_ms, "CAN Heartbeat period [ms]")
      ->check(CLI::Range(1.0, 10000.0))
      ->needs(can_if)
      ->capture_default_str();
  app.add_option("--timing", timing, "lockstep: one period per command; realtime: wall clock")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--period-us", o.period_us, "plant period [us]")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  app.add_option("--snr-db", o.snr_db, "measurement SNR [dB] (NOTES.md definition)")
      ->check(CLI::Range(-60.0, 200.0))
      ->capture_default_str();
  app.add_flag("--no-noise", no_noise, "noise-free measurements");
  app.add_option("--seed", o.seed, "noise seed")->capture_default_str();
  std::string integrator = plant::ToString(o.integrator);
  app.add_option("--integrator", integrator,
                 "plant integrator: arkode-erk (explicit, fast) or cvode (BDF, the reference)")
      ->check(CLI::IsMember({"arkode-erk", "cvode"}))
      ->capture_default_str();
  app.add_option("--load-Nm", o.load_Nm, "constant load torque [N*m]")
      ->check(CLI::Range(-100.0, 100.0))
      ->capture_default_str();
  app.add_option("--load-step", load_steps, "load step T_S:TAU_NM (repeatable)");
  app.add_option("--Rs-Ohm", o.params.Rs_Ohm, "phase resistance [Ohm]")
      ->check(PositiveFinite())
      ->capture_default_str();
  app.add_option("--L-H", o.params.L_H, "lumped inductance Ls + M [H]")
      ->check(PositiveFinite())
      ->capture_default_str();
  app.add_option("--ep-Nm-A", o.params.ep_Nm_A, "back-EMF / torque constant [N*m/A]")
      ->check(PositiveFinite())
      ->capture_default_str();
  app.add_option("--J-kgm2", o.params.J_kgm2, "rotor + load inertia [kg*m^2]")
      ->check(PositiveFinite())
      ->capture_default_str();
  app.add_option("--trip-current-A", o.trip_current_A,
                 "inverter over-current trip: bridge off, fault latched [A]; 0 = off")
      ->check(CLI::Range(0.0, 1e4))
      ->capture_default_str();
  auto* watchdog = app.add_option(
      "--watchdog-ms", o.watchdog_ms,
      "no command for this long: zero voltage, bridge off [ms]; 0 = off (default: 5 in "
      "realtime, 500 in lockstep)")
      ->check(CLI::Range(0.0, 60000.0));
  app.add_option("--lcm-url", o.lcm_url, "LCM provider for the truth telemetry")
      ->capture_default_str();
  app.add_flag("--no-lcm", no_lcm, "publish no telemetry");
  app.add_option("--cpu", o.cpu, "pin the plant loop to this CPU")->check(CLI::Range(0, 4095));
  app.add_option("--priority", o.priority, "SCHED_FIFO priority of the loop (realtime timing)")
      ->check(CLI::Range(1, 99));
  app.add_flag("--require-rt", o.require_rt, "exit if --cpu / --priority are not granted");
  app.add_option("--spin-us", o.spin_us,
                 "lockstep: busy-poll this long for the next command before sleeping [us] "
                 "(faster across CPUs, burns one)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--max-periods", o.max_periods, "exit after this many periods (tests)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 62));
  app.add_flag("--quiet", o.quiet, "no start banner and exit summary");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    r.exit_code = 0;
    r.message = app.help();
    return r;
  } catch (const CLI::ParseError& e) {
    r.exit_code = 2;
    r.message = std::string("bldc-plant: ") + e.what() + "\nRun with --help for the flags.";
    return r;
  }
  o.timing = timing == "realtime" ? drivers::EmulatorTiming::kRealtime
                                  : drivers::EmulatorTiming::kLockstep;
  o.noise = !no_noise;
  o.lcm = !no_lcm;
  if (watchdog->count() == 0) {
    o.watchdog_ms = o.timing == drivers::EmulatorTiming::kRealtime ? 5.0 : 500.0;
  }
  o.integrator = *plant::ParseIntegratorKind(integrator);  // checked by IsMember above
  for (const std::string& text : load_steps) {
    plant::LoadStep step;
    if (std::string msg = ParseLoadStep(text, step); !msg.empty()) {
      r.exit_code = 2;
      r.message = "bldc-plant: " + msg;
      return r;
    }
    o.load_steps.push_back(step);
  }
  std::stable_sort(
      o.load_steps.begin(), o.load_steps.end(),
      [](const plant::LoadStep& a, const plant::LoadStep& b) { return a.t_s < b.t_s; });
  if (std::string msg = ValidatePlantAppOptions(o); !msg.empty()) {
    r.exit_code = 2;
    r.message = "bldc-plant: " + msg;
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
  if (o.priority > 0 && o.timing != drivers::EmulatorTiming::kRealtime) {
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

std::string DescribeOptions(const PlantAppOptions& o) {
  std::ostringstream s;
  s << drivers::ToString(o.timing) << ", period " << Number(o.period_us) << " us, ";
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
