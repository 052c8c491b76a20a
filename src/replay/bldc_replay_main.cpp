/// bldc-replay: re-runs the drive's algebraic identifiers (8)–(24) over the identification
/// stage of a recorded LCM log, offline, with the drive's settings or others, and prints the
/// estimates beside those the live run published and the true values (emulator runs).

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/config/command_line.hpp"
#include "bldc/replay/identification_log.hpp"
#include "bldc/replay/replay_identification.hpp"

namespace {

using bldc::core::IdentifiedParams;
using bldc::replay::VoltageSource;

int Fail(int code, const std::string& msg) {
  std::cerr << "bldc-replay: " << msg << "\n";
  return code;
}

std::string PhaseList(const std::array<bool, 3>& use) {
  std::string s;
  for (std::size_t k = 0; k < 3; ++k) {
    if (use[k]) s += (s.empty() ? "" : ",") + std::to_string(k + 1);
  }
  return s;
}

double RelativeDiff(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::max(std::abs(a), std::abs(b));
}

nlohmann::json ToJson(const IdentifiedParams& e) {
  return {{"Rs_Ohm", e.params.Rs_Ohm},
          {"L_H", e.params.L_H},
          {"ep_Nm_A", e.params.ep_Nm_A},
          {"J_kgm2", e.params.J_kgm2},
          {"ep_over_J", e.ep_over_J},
          {"gram_rcond", e.gram_rcond},
          {"electrical_conditioned", e.electrical_conditioned},
          {"mechanical_conditioned", e.mechanical_conditioned},
          {"estimator", std::string(bldc::core::ToString(e.source))},
          {"sigma", e.sigma.Rs_Ohm > 0.0 ? nlohmann::json{{"Rs_Ohm", e.sigma.Rs_Ohm},
                                                          {"L_H", e.sigma.L_H},
                                                          {"ep_Nm_A", e.sigma.ep_Nm_A},
                                                          {"J_kgm2", e.sigma.J_kgm2}}
                                         : nlohmann::json(nullptr)}};
}

int Run(int argc, char** argv) {
  // The identifiers' settings are the configuration's, as in bldc-drive: defaults < --config
  // FILE < flags.
  bldc::config::LoadedConfig loaded;
  try {
    loaded = bldc::config::LoadOrDefaults(bldc::config::FindConfigPath(argc, argv), {});
  } catch (const bldc::config::ConfigError& e) {
    return Fail(2, e.what());
  }
  CLI::App app{
      "bldc-replay: re-identify Rs, L, ep, J offline from the identification stage of an LCM log"};
  bldc::config::CliOverrides flags(app, loaded);
  flags.AddConfigFlags();
  flags.DeclareFlags(bldc::config::kReplay);
  std::string log_path;
  int stage_number = 1;
  double window_s = 0.0;
  std::string voltage = "applied";
  std::string json_path;
  std::string trace_path;
  app.add_option("log", log_path, "LCM log of a drive run (lcm-logger)")->required();
  app.add_option("--stage", stage_number, "which identification stage of the log, from 1")
      ->check(CLI::PositiveNumber);
  app.add_option("--window-s", window_s,
                 "use the first this many seconds of the stage (0: all that was logged)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--voltage", voltage,
                 "voltage the identifier integrates: applied (power-stage report, as the drive) "
                 "or commanded (previous sample's command)")
      ->check(CLI::IsMember({"applied", "commanded"}));
  app.add_option("--json", json_path, "also write the results here as JSON (full precision)");
  app.add_option("--trace", trace_path, "write the estimate after every sample here (CSV)");
  if (const auto stop = bldc::config::ParseCommandLine(app, argc, argv)) {
    return bldc::config::PrintCommandLineExit(*stop, "bldc-replay");
  }
  try {
    flags.Finish();
    bldc::config::ValidateBench(loaded);
  } catch (const bldc::config::ConfigError& e) {
    return Fail(2, e.what());
  }
  if (flags.print_config()) {
    std::cout << bldc::config::ToToml(loaded.config,
                                      "bldc-replay --print-config: the effective configuration "
                                      "(defaults < --config FILE < flags).");
    return 0;
  }

  bldc::replay::ReplayConfig cfg;
  const bldc::core::ControlCoreConfig core =
      bldc::config::MakeDriveStateMachineConfig(loaded.config).core;
  cfg.electrical = core.electrical;
  cfg.mechanical = core.mechanical;
  cfg.window_s = window_s;
  cfg.voltage = voltage == "commanded" ? VoltageSource::kCommanded : VoltageSource::kApplied;
  cfg.keep_trace = !trace_path.empty();
  cfg.estimator = core.estimator;
  cfg.fit = core.fit;
  if (const std::string msg = bldc::replay::ValidateReplayConfig(cfg); !msg.empty()) {
    return Fail(2, "invalid settings: " + msg);
  }

  bldc::replay::IdentificationLog log;
  try {
    log = bldc::replay::ReadIdentificationLog(log_path, loaded.config.lcm_name);
  } catch (const std::exception& e) {
    return Fail(2, e.what());
  }
  if (static_cast<std::size_t>(stage_number) > log.stages.size()) {
    return Fail(2, fmt::format("--stage {}: {} has {} identification stage(s)", stage_number,
                               log_path, log.stages.size()));
  }
  const bldc::replay::LoggedStage& stage = log.stages[static_cast<std::size_t>(stage_number - 1)];

  bldc::replay::ReplayResult r;
  try {
    r = bldc::replay::ReplayIdentification(stage.samples, cfg);
  } catch (const std::exception& e) {
    return Fail(2, e.what());
  }

  std::printf(
      "%s: %lld events, %lld drive-sample messages; identification stage %d of %zu: "
      "%zu samples over %.3f ms, period %.1f us%s\n",
      log_path.c_str(), static_cast<long long>(log.events),
      static_cast<long long>(log.sample_messages), stage_number, log.stages.size(),
      stage.samples.size(), stage.samples.back().stage_time_s * 1e3, log.period_s * 1e6,
      stage.ended_in_control ? ", then control" : " (did not reach control)");
  if (stage.gaps > 0) {
    std::printf(
        "warning: %lld periods missing between the stage's samples (the drive missed "
        "samples, or the log lost messages): the live run may have seen other data\n",
        static_cast<long long>(stage.gaps));
  }
  std::printf(
      "replay: phases %s, %d samples (window %.3f ms), voltage %s, min_rcond %g, "
      "mechanical min time %g s\n",
      PhaseList(cfg.electrical.use_phase).c_str(), r.samples_used, r.last_stage_time_s * 1e3,
      voltage.c_str(), cfg.electrical.min_rcond, cfg.mechanical.min_time_s);
  if (r.commanded_fallbacks > 0) {
    std::printf(
        "note: %d samples carry no applied-voltage report: their previous command was "
        "used\n",
        r.commanded_fallbacks);
  }

  const IdentifiedParams& e = r.estimate;
  const std::optional<IdentifiedParams>& live = stage.live_estimate;
  const std::optional<bldc::core::MotorParams>& truth = log.true_params;
  using Opt = std::optional<double>;
  struct Row {
    const char* name;
    double replay;
    Opt live, truth;
  };
  const Row rows[] = {
      {"Rs [Ohm]", e.params.Rs_Ohm, live ? Opt(live->params.Rs_Ohm) : Opt(),
       truth ? Opt(truth->Rs_Ohm) : Opt()},
      {"L [H]", e.params.L_H, live ? Opt(live->params.L_H) : Opt(),
       truth ? Opt(truth->L_H) : Opt()},
      {"ep [N*m/A]", e.params.ep_Nm_A, live ? Opt(live->params.ep_Nm_A) : Opt(),
       truth ? Opt(truth->ep_Nm_A) : Opt()},
      {"J [kg*m^2]", e.params.J_kgm2, live ? Opt(live->params.J_kgm2) : Opt(),
       truth ? Opt(truth->J_kgm2) : Opt()},
      {"ep/J [rad/(s^2*A)]", e.ep_over_J, live ? Opt(live->ep_over_J) : Opt(),
       truth ? Opt(truth->ep_Nm_A / truth->J_kgm2) : Opt()},
  };
  std::printf("\n%-20s %20s %20s %10s %12s %9s\n", "parameter", "replay", "live", "rel. diff",
              "true", "error");
  for (const Row& row : rows) {
    const std::string live_s = row.live ? fmt::format("{:.12g}", *row.live) : "-";
    const std::string diff_s =
        row.live ? fmt::format("{:.1e}", RelativeDiff(row.replay, *row.live)) : "-";
    const std::string true_s = row.truth ? fmt::format("{:.6g}", *row.truth) : "-";
    const std::string err_s =
        row.truth ? fmt::format("{:+.2f} %", 100.0 * (row.replay / *row.truth - 1.0)) : "-";
    std::printf("%-20s %20.12g %20s %10s %12s %9s\n", row.name, row.replay, live_s.c_str(),
                diff_s.c_str(), true_s.c_str(), err_s.c_str());
  }
  std::printf("conditioned: electrical %s (rcond %.3g), mechanical %s\n",
              e.electrical_conditioned ? "yes" : "NO", e.gram_rcond,
              e.mechanical_conditioned ? "yes" : "NO");
  if (e.source == bldc::core::Estimator::kOutputError) {
    std::printf(
        "replay estimator: output-error fit of the window (%d iterations, %.1f ms), sigma Rs "
        "%.3f %%  L %.3f %%  ep %.3f %%  J %.3f %%\n",
        e.fit_iterations, 1e3 * e.compute_s, 100.0 * e.sigma.Rs_Ohm / e.params.Rs_Ohm,
        100.0 * e.sigma.L_H / e.params.L_H, 100.0 * e.sigma.ep_Nm_A / e.params.ep_Nm_A,
        100.0 * e.sigma.J_kgm2 / e.params.J_kgm2);
  } else {
    std::printf("replay estimator: algebraic\n");
  }
  if (!live) std::printf("live: the log holds no BLDC_IDENTIFIED_PARAMS for this stage\n");

  if (!json_path.empty()) {
    nlohmann::json j;
    j["log"] = log_path;
    j["stage"] = stage_number;
    j["stages"] = log.stages.size();
    j["samples_in_stage"] = stage.samples.size();
    j["samples_used"] = r.samples_used;
    j["window_s"] = r.last_stage_time_s;
    j["period_s"] = log.period_s;
    j["gaps"] = stage.gaps;
    j["settings"] = {{"phases", PhaseList(cfg.electrical.use_phase)},
                     {"voltage", voltage},
                     {"min_rcond", cfg.electrical.min_rcond},
                     {"mechanical_min_time_s", cfg.mechanical.min_time_s}};
    j["replay"] = ToJson(e);
    j["live"] = live ? ToJson(*live) : nlohmann::json(nullptr);
    j["true"] = truth ? nlohmann::json{{"Rs_Ohm", truth->Rs_Ohm},
                                       {"L_H", truth->L_H},
                                       {"ep_Nm_A", truth->ep_Nm_A},
                                       {"J_kgm2", truth->J_kgm2}}
                      : nlohmann::json(nullptr);
    std::ofstream out(json_path);
    if (!out) return Fail(2, "cannot write " + json_path);
    out << j.dump(2) << "\n";
    std::printf("wrote %s\n", json_path.c_str());
  }
  if (!trace_path.empty()) {
    std::FILE* f = std::fopen(trace_path.c_str(), "w");
    if (f == nullptr) return Fail(2, "cannot write " + trace_path);
    std::fprintf(f,
                 "stage_time_s,Rs_Ohm,L_H,ep_Nm_A,J_kgm2,ep_over_J,electrical_conditioned,"
                 "mechanical_conditioned\n");
    for (const auto& p : r.trace) {
      const IdentifiedParams& q = p.estimate;
      std::fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d\n", p.stage_time_s,
                   q.params.Rs_Ohm, q.params.L_H, q.params.ep_Nm_A, q.params.J_kgm2, q.ep_over_J,
                   q.electrical_conditioned ? 1 : 0, q.mechanical_conditioned ? 1 : 0);
    }
    const bool ok = std::fclose(f) == 0;
    if (!ok) return Fail(2, "cannot write " + trace_path);
    std::printf("wrote %s\n", trace_path.c_str());
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  // Nothing may escape main: a failure is a message and exit code 1, not std::terminate.
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bldc-replay: %s\n", e.what());
    return 1;
  }
}
