/// bldc-sim: the paper's experiment in one process: the drive's state machine against the
/// SUNDIALS plant, configured as bldc-drive and bldc-plant are (--config and the same flags).
/// Prints the identified parameters and tracking errors; optionally writes a JSON summary.

#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/config/command_line.hpp"
#include "bldc/sim/scenario.hpp"
#include "plant_app_options.hpp"

namespace {
using bldc::sim::ScenarioConfig;
using bldc::sim::ScenarioResult;

/// The in-process experiment the configuration describes: the drive's controller (lockstep: no
/// sample is ever missed) against the plant bldc-plant would build from the same keys.
ScenarioConfig MakeScenario(bldc::config::BenchConfig bench) {
  bench.loop.timing = "lockstep";
  ScenarioConfig cfg;
  cfg.drive = bldc::config::MakeDriveStateMachineConfig(bench);
  cfg.plant = bldc::plant::app::MakePlantConfig(bldc::plant::app::MakePlantAppOptions(bench));
  cfg.identification_s = bench.identification.duration_s;
  cfg.control_s = bench.scenario.control_s;
  cfg.setpoint_delay_periods = bench.plant.setpoint_delay_periods;
  return cfg;
}

int Run(int argc, char** argv) {
  using bldc::config::ConfigError;
  // defaults < --config FILE < flags, as in bldc-drive and bldc-plant.
  bldc::config::LoadedConfig loaded;
  try {
    loaded = bldc::config::LoadOrDefaults(bldc::config::FindConfigPath(argc, argv), {});
  } catch (const ConfigError& e) {
    std::cerr << "bldc-sim: " << e.what() << "\n";
    return 2;
  }
  const bldc::config::BenchConfig& bench = loaded.config;
  CLI::App app{"bldc-sim: the paper's identification + GPI control experiment, in one process"};
  bldc::config::CliOverrides flags(app, loaded);
  flags.AddConfigFlags();
  flags.DeclareFlags(bldc::config::kSim);
  int seeds = 1;
  std::string summary_path;
  app.add_option("--seeds", seeds,
                 "run this many seeds (scenario.seed, +1, ...) and print statistics")
      ->check(CLI::Range(1, 1000));
  app.add_option("--summary", summary_path, "write a JSON summary here");
  if (const auto stop = bldc::config::ParseCommandLine(app, argc, argv)) {
    return bldc::config::PrintCommandLineExit(*stop, "bldc-sim");
  }
  try {
    flags.Finish();
    bldc::config::ValidateBench(loaded);
  } catch (const ConfigError& e) {
    std::cerr << "bldc-sim: " << e.what() << "\n";
    return 2;
  }
  if (flags.print_config()) {
    std::cout << bldc::config::ToToml(bench,
                                      "bldc-sim --print-config: the effective configuration "
                                      "(defaults < --config FILE < flags).");
    return 0;
  }
  ScenarioConfig cfg = MakeScenario(bench);
  if (const std::string msg = bldc::sim::ValidateScenario(cfg); !msg.empty()) {
    std::cerr << "bldc-sim: invalid configuration: " << msg << "\n";
    return 2;
  }
  const bool noise = cfg.plant.noise.mode != bldc::plant::NoiseMode::kNone;
  fmt::print(
      "bldc-sim: period {} us, {}, {}, identification {} s ({}), control {} s\n",
      bench.loop.period_us,
      noise ? fmt::format("{} dB SNR", bench.scenario.snr_db) : std::string("no noise"),
      bench.plant.integrator, cfg.identification_s,
      bench.identification.excitation == "paper" ? "paper's 70 V input" : "current-limited input",
      cfg.control_s);
  const auto seed = static_cast<std::uint64_t>(bench.scenario.seed);

  std::vector<ScenarioResult> results;
  for (int s = 0; s < seeds; ++s) {
    cfg.plant.noise.seed = seed + static_cast<std::uint64_t>(s);
    results.push_back(bldc::sim::RunScenario(cfg));
    const ScenarioResult& r = results.back();
    if (seeds > 1) {
      const auto err = bldc::report::RelativeErrors(r.estimate.params, r.true_params);
      const auto rms = [&r](std::size_t w) {
        const bldc::report::TrackingWindow& t = r.summary.tracking[w];
        return t.reached() ? fmt::format("{:.3f}", t.rms_rad_s) : std::string("—");
      };
      fmt::print(
          "  seed {:4d}: Rs {:+7.3f} %  L {:+7.3f} %  ep {:+7.3f} %  J {:+7.3f} %  "
          "rms {} / {} / {} rad/s\n",
          cfg.plant.noise.seed, 100 * err[0], 100 * err[1], 100 * err[2], 100 * err[3], rms(0),
          rms(1), rms(2));
    }
  }
  int exit_code = 0;
  for (const ScenarioResult& r : results) {
    // The drive's faults (an implausible identification refuses control) and a plant failure.
    for (const bldc::report::FaultRecord& f : r.summary.faults) {
      std::cerr << fmt::format("bldc-sim: FAULT {} ({}) at t = {} s\n", f.name, f.reason, f.t_s);
      exit_code = 1;
    }
  }
  if (seeds > 1) {
    std::array<double, 4> mean{}, worst{};
    for (const ScenarioResult& r : results) {
      const auto err = bldc::report::RelativeErrors(r.estimate.params, r.true_params);
      for (std::size_t k = 0; k < 4; ++k) {
        mean[k] += std::abs(err[k]) / seeds;
        worst[k] = std::max(worst[k], std::abs(err[k]));
      }
    }
    fmt::print(
        "\n  |error| over {} seeds:  mean  Rs {:.3f} %  L {:.3f} %  ep {:.3f} %  J {:.3f} %\n",
        seeds, 100 * mean[0], 100 * mean[1], 100 * mean[2], 100 * mean[3]);
    fmt::print("                          max   Rs {:.3f} %  L {:.3f} %  ep {:.3f} %  J {:.3f} %\n",
               100 * worst[0], 100 * worst[1], 100 * worst[2], 100 * worst[3]);
  }
  std::fputs(bldc::report::FormatSummaryTable(results.front().summary).c_str(), stdout);
  if (!summary_path.empty()) {
    std::ofstream out(summary_path);
    if (!out) {
      std::cerr << "bldc-sim: cannot write summary file " << summary_path << "\n";
      return 2;
    }
    out << bldc::report::ToJson(results.front().summary).dump(2) << "\n";
    fmt::print("  summary written to {}\n", summary_path);
  }
  return exit_code;
}
}  // namespace

int main(int argc, char** argv) { return bldc::config::RunMain("bldc-sim", Run, argc, argv); }
