/// bldc-replay: re-runs the drive's algebraic identifiers (8)–(24) over the identification
/// stage of a recorded LCM log, offline, with the drive's settings or others, and prints the
/// estimates beside those the live run published and the true values (emulator runs); with
/// --online, the on-line estimator of CONTROL over a control stage instead.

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
#include <vector>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/config/command_line.hpp"
#include "bldc/replay/control_log.hpp"
#include "bldc/replay/identification_log.hpp"
#include "bldc/replay/replay_identification.hpp"
#include "bldc/replay/replay_online.hpp"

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

// ---------------------------------------------------------------------------------------------
// --online: the on-line estimator over a control stage.

using bldc::core::OnlineEstimate;
using bldc::core::OnlineState;

struct OnlineRequest {
  std::string log_path;
  std::string drive_name;
  int stage_number = 1;
  std::string voltage;
  std::string json_path;
  std::string trace_path;
};

// The estimate's values in the estimator's order (kOnlineRs..kOnlineTauLoad) and their units.
constexpr std::array<const char*, bldc::core::kOnlineParams> kOnlineNames{
    "Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2", "tau_load_Nm"};
constexpr std::array<const char*, bldc::core::kOnlineParams> kOnlineLabels{
    "Rs [Ohm]", "L [H]", "ep [N*m/A]", "J [kg*m^2]", "tauL [N*m]"};

std::array<double, bldc::core::kOnlineParams> Values(const OnlineEstimate& e) {
  return {e.params.Rs_Ohm, e.params.L_H, e.params.ep_Nm_A, e.params.J_kgm2, e.tau_load_Nm};
}
std::array<double, bldc::core::kOnlineParams> Sigmas(const OnlineEstimate& e) {
  return {e.sigma.Rs_Ohm, e.sigma.L_H, e.sigma.ep_Nm_A, e.sigma.J_kgm2, e.tau_load_sigma_Nm};
}
std::array<double, bldc::core::kOnlineParams> Values(const bldc::replay::TrueSample& t) {
  return {t.params.Rs_Ohm, t.params.L_H, t.params.ep_Nm_A, t.params.J_kgm2, t.tau_load_Nm};
}

bool Same(const OnlineEstimate& a, const OnlineEstimate& b) {
  return Values(a) == Values(b) && Sigmas(a) == Sigmas(b) && a.state == b.state;
}

nlohmann::json ToJson(const OnlineEstimate& e) {
  nlohmann::json j;
  const auto v = Values(e);
  const auto sd = Sigmas(e);
  for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
    j[kOnlineNames[k]] = {{"value", v[k]},
                          {"sigma", sd[k]},
                          {"state", std::string(bldc::core::ToString(e.state[k]))}};
  }
  j["plausible"] = e.plausible;
  return j;
}

// How the replay compares with the live run's messages, per value (the parameters relative,
// τL absolute: it passes through 0).
struct Comparison {
  int messages = 0;   // live messages matched with a replayed sample
  int unmatched = 0;  // live messages at a time no replayed sample has
  std::array<double, bldc::core::kOnlineParams> max_diff{};
  std::array<double, bldc::core::kOnlineParams> max_sigma_diff{};
  int state_mismatches = 0;  // messages with any parameter's state different
};

double Diff(std::size_t k, double a, double b) {
  return k == bldc::core::kOnlineTauLoad ? std::abs(a - b) : RelativeDiff(a, b);
}

Comparison Compare(const std::vector<bldc::replay::PublishedOnline>& live,
                   const std::vector<bldc::replay::OnlineReplayPoint>& trace) {
  Comparison c;
  for (const bldc::replay::PublishedOnline& m : live) {
    const auto it = std::lower_bound(
        trace.begin(), trace.end(), m.sample_t_s,
        [](const bldc::replay::OnlineReplayPoint& p, double t) { return p.t_s < t; });
    if (it == trace.end() || it->t_s != m.sample_t_s) {
      ++c.unmatched;
      continue;
    }
    ++c.messages;
    const auto a = Values(it->estimate), b = Values(m.estimate);
    const auto sa = Sigmas(it->estimate), sb = Sigmas(m.estimate);
    for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
      c.max_diff[k] = std::max(c.max_diff[k], Diff(k, a[k], b[k]));
      c.max_sigma_diff[k] = std::max(c.max_sigma_diff[k], Diff(k, sa[k], sb[k]));
    }
    if (it->estimate.state != m.estimate.state) ++c.state_mismatches;
  }
  return c;
}

// The share of the replayed samples each parameter spent in each state.
std::array<std::array<double, 5>, bldc::core::kOnlineParams> StateShares(
    const std::vector<bldc::replay::OnlineReplayPoint>& trace) {
  std::array<std::array<double, 5>, bldc::core::kOnlineParams> share{};
  if (trace.empty()) return share;
  for (const auto& p : trace) {
    for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
      const auto s = static_cast<std::size_t>(p.estimate.state[k]);
      if (s < 5) share[k][s] += 1.0;
    }
  }
  for (auto& row : share) {
    for (double& v : row) v /= static_cast<double>(trace.size());
  }
  return share;
}

int RunOnline(const OnlineRequest& req, const bldc::core::ControlCoreConfig& core) {
  bldc::replay::ControlLog log;
  try {
    log = bldc::replay::ReadControlLog(req.log_path, req.drive_name);
  } catch (const std::exception& e) {
    return Fail(2, e.what());
  }
  if (static_cast<std::size_t>(req.stage_number) > log.stages.size()) {
    return Fail(2, fmt::format("--stage {}: {} has {} control stage(s)", req.stage_number,
                               req.log_path, log.stages.size()));
  }
  const bldc::replay::ControlStage& stage =
      log.stages[static_cast<std::size_t>(req.stage_number - 1)];

  bldc::replay::OnlineReplayConfig cfg;
  cfg.estimator = core.online_estimator;
  // As ControlCore sets it: the estimator reads the angle as the fit's sensor model does.
  cfg.estimator.encoder_count_rad = core.fit.sensor.encoder_count_rad;
  // The drive's period is a whole number of µs (loop.period_us / 1e6); the log's median step
  // carries the plant clock's rounding.
  cfg.period_s = std::round(log.period_s * 1e6) / 1e6;
  cfg.voltage = req.voltage == "commanded" ? VoltageSource::kCommanded : VoltageSource::kApplied;
  cfg.bounds = core.bounds;
  cfg.keep_trace = true;  // the comparison with the live messages and the state shares use it
  const std::vector<bldc::replay::OnlineRebase> rebases =
      bldc::replay::RebasesOf(stage.samples, stage.estimates);
  bldc::replay::OnlineReplayResult r;
  try {
    r = bldc::replay::ReplayOnline(stage.samples, rebases, cfg);
  } catch (const std::exception& e) {
    return Fail(2, e.what());
  }

  const double stage_s = stage.samples.back().stage_time_s;
  std::printf(
      "%s: %lld events, %lld drive-sample messages; control stage %d of %zu: %zu samples over "
      "%.3f s, period %.1f us\n",
      req.log_path.c_str(), static_cast<long long>(log.events),
      static_cast<long long>(log.sample_messages), req.stage_number, log.stages.size(),
      stage.samples.size(), stage_s, log.period_s * 1e6);
  if (stage.gaps > 0) {
    std::printf(
        "warning: %lld periods missing between the stage's samples (the drive missed "
        "samples, or the log lost messages): the live run may have seen other data\n",
        static_cast<long long>(stage.gaps));
  }
  if (!r.started_s) {
    return Fail(1,
                "the on-line estimator never started: the stage has no plausible estimate "
                "to start on");
  }
  std::string moved;
  for (const bldc::replay::OnlineRebase& b : rebases) {
    if (b.sample_t_s == stage.samples.front().t_s) continue;
    moved += fmt::format("{}{:.3f} s", moved.empty() ? "" : ", ",
                         b.sample_t_s - stage.samples.front().t_s);
  }
  std::printf(
      "replay: on-line estimator from control time %.3f s on, %d samples; moved to the "
      "refined estimate at %s; voltage %s, encoder count %.3g rad, excitation %s\n",
      *r.started_s, r.samples_used, moved.empty() ? "(never)" : moved.c_str(), req.voltage.c_str(),
      cfg.estimator.encoder_count_rad, cfg.estimator.excitation_enabled ? "allowed" : "off");
  if (r.commanded_fallbacks > 0) {
    std::printf(
        "note: %d samples carry no applied-voltage report: their previous command was "
        "used\n",
        r.commanded_fallbacks);
  }

  const Comparison cmp = Compare(stage.online, r.trace);
  // The end: the last live message's sample when the log has any, else the last sample.
  const bldc::replay::OnlineReplayPoint* end = &r.trace.back();
  const OnlineEstimate* live = nullptr;
  if (!stage.online.empty()) {
    live = &stage.online.back().estimate;
    const auto it = std::lower_bound(
        r.trace.begin(), r.trace.end(), stage.online.back().sample_t_s,
        [](const bldc::replay::OnlineReplayPoint& p, double t) { return p.t_s < t; });
    if (it != r.trace.end()) end = &*it;
  }
  const std::optional<bldc::replay::TrueSample> truth = log.TruthAt(end->t_s);
  const auto rv = Values(end->estimate);
  const auto rs = Sigmas(end->estimate);
  std::printf("\nat control time %.3f s:\n%-12s %16s %16s %10s %12s %10s %12s  %s\n",
              end->stage_time_s, "parameter", "replay", "live", "max diff", "true", "error",
              "sigma", "state");
  for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
    const bool tau = k == bldc::core::kOnlineTauLoad;
    const std::string live_s = live ? fmt::format("{:.10g}", Values(*live)[k]) : "-";
    const std::string diff_s = cmp.messages > 0 ? fmt::format("{:.1e}", cmp.max_diff[k]) : "-";
    const std::string true_s = truth ? fmt::format("{:.6g}", Values(*truth)[k]) : "-";
    std::string err_s = "-";
    if (truth) {
      const double t = Values(*truth)[k];
      err_s = tau ? fmt::format("{:+.2e}", rv[k] - t)
                  : fmt::format("{:+.2f} %", 100.0 * (rv[k] / t - 1.0));
    }
    std::printf("%-12s %16.10g %16s %10s %12s %10s %12.3g  %s\n", kOnlineLabels[k], rv[k],
                live_s.c_str(), diff_s.c_str(), true_s.c_str(), err_s.c_str(), rs[k],
                std::string(bldc::core::ToString(end->estimate.state[k])).c_str());
  }
  if (live != nullptr) {
    std::printf(
        "compared with %d live estimates (ESTIMATOR_ONLINE; max diff relative, tauL in N*m): "
        "%d with another state%s\n",
        cmp.messages, cmp.state_mismatches,
        cmp.unmatched > 0
            ? fmt::format(", {} at a time no logged sample has", cmp.unmatched).c_str()
            : "");
  } else {
    std::printf(
        "live: the log holds no ESTIMATOR_ONLINE estimate for this stage (was the run "
        "made with --online?)\n");
  }
  const auto share = StateShares(r.trace);
  std::printf("share of control time (replay): ");
  for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
    std::printf("%s%s frozen %.0f %% updating %.0f %% exciting %.0f %%", k == 0 ? "" : "; ",
                kOnlineNames[k], 100.0 * share[k][1], 100.0 * share[k][2], 100.0 * share[k][3]);
    if (share[k][4] > 0.0) std::printf(" implausible %.0f %%", 100.0 * share[k][4]);
  }
  std::printf("\n");

  if (!req.json_path.empty()) {
    nlohmann::json j;
    j["log"] = req.log_path;
    j["mode"] = "online";
    j["stage"] = req.stage_number;
    j["stages"] = log.stages.size();
    j["samples_in_stage"] = stage.samples.size();
    j["samples_used"] = r.samples_used;
    j["stage_s"] = stage_s;
    j["period_s"] = log.period_s;
    j["gaps"] = stage.gaps;
    j["started_s"] = *r.started_s;
    j["rebases_applied"] = r.rebases_applied;
    j["commanded_fallbacks"] = r.commanded_fallbacks;
    j["settings"] = {{"voltage", req.voltage},
                     {"encoder_count_rad", cfg.estimator.encoder_count_rad},
                     {"excitation_enabled", cfg.estimator.excitation_enabled},
                     {"period_s", cfg.period_s}};
    j["at_control_time_s"] = end->stage_time_s;
    j["replay"] = ToJson(end->estimate);
    j["live"] = live ? ToJson(*live) : nlohmann::json(nullptr);
    nlohmann::json t(nullptr);
    if (truth) {
      t = nlohmann::json::object();
      for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
        t[kOnlineNames[k]] = Values(*truth)[k];
      }
    }
    j["true"] = t;
    nlohmann::json c = {{"messages", cmp.messages},
                        {"unmatched", cmp.unmatched},
                        {"state_mismatches", cmp.state_mismatches}};
    nlohmann::json shares = nlohmann::json::object();
    for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
      c["max_diff"][kOnlineNames[k]] = cmp.max_diff[k];
      c["max_sigma_diff"][kOnlineNames[k]] = cmp.max_sigma_diff[k];
      for (std::size_t s = 1; s < 5; ++s) {
        shares[kOnlineNames[k]][std::string(bldc::core::ToString(static_cast<OnlineState>(s)))] =
            share[k][s];
      }
    }
    j["compared"] = c;
    j["state_share"] = shares;
    std::ofstream out(req.json_path);
    if (!out) return Fail(2, "cannot write " + req.json_path);
    out << j.dump(2) << "\n";
    std::printf("wrote %s\n", req.json_path.c_str());
  }
  if (!req.trace_path.empty()) {
    std::FILE* f = std::fopen(req.trace_path.c_str(), "w");
    if (f == nullptr) return Fail(2, "cannot write " + req.trace_path);
    std::fprintf(f, "t_s,control_time_s");
    for (const char* n : kOnlineNames) std::fprintf(f, ",%s,%s_sigma,%s_state", n, n, n);
    for (const char* n : kOnlineNames) std::fprintf(f, ",true_%s", n);
    std::fprintf(f, "\n");
    const OnlineEstimate* previous = nullptr;
    for (const auto& p : r.trace) {
      if (previous != nullptr && Same(*previous, p.estimate)) continue;
      previous = &p.estimate;
      std::fprintf(f, "%.17g,%.17g", p.t_s, p.stage_time_s);
      const auto v = Values(p.estimate);
      const auto sd = Sigmas(p.estimate);
      for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
        std::fprintf(f, ",%.17g,%.17g,%s", v[k], sd[k],
                     std::string(bldc::core::ToString(p.estimate.state[k])).c_str());
      }
      const std::optional<bldc::replay::TrueSample> tp = log.TruthAt(p.t_s);
      for (std::size_t k = 0; k < bldc::core::kOnlineParams; ++k) {
        if (tp) {
          std::fprintf(f, ",%.17g", Values(*tp)[k]);
        } else {
          std::fprintf(f, ",");
        }
      }
      std::fprintf(f, "\n");
    }
    const bool ok = std::fclose(f) == 0;
    if (!ok) return Fail(2, "cannot write " + req.trace_path);
    std::printf("wrote %s\n", req.trace_path.c_str());
  }
  return 0;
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
  bool online = false;
  app.add_flag("--online", online,
               "re-run the on-line estimator of CONTROL over a control stage (--stage N: the "
               "Nth) instead of the identifiers over an identification stage");
  app.add_option("--json", json_path, "also write the results here as JSON (full precision)");
  app.add_option("--trace", trace_path,
                 "write the estimate after every sample here (CSV; --online: after every "
                 "sample at which it changed)");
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

  const bldc::core::ControlCoreConfig core =
      bldc::config::MakeDriveStateMachineConfig(loaded.config).core;
  if (online) {
    if (window_s != 0.0)
      return Fail(2, "--window-s is the identification replay's, not --online's");
    return RunOnline(
        {log_path, loaded.config.lcm_name, stage_number, voltage, json_path, trace_path}, core);
  }
  bldc::replay::ReplayConfig cfg;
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

int main(int argc, char** argv) { return bldc::config::RunMain("bldc-replay", Run, argc, argv); }
