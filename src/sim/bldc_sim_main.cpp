/// bldc-sim: the paper's experiment in one process (DriveCore against the SUNDIALS plant).
/// Prints the identified parameters and tracking errors; optionally writes a JSON summary.

#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bldc/sim/scenario.hpp"

namespace {
using bldc::sim::ScenarioConfig;
using bldc::sim::ScenarioResult;

int Run(int argc, char** argv) {
  CLI::App app{"bldc-sim: the paper's identification + GPI control experiment, in one process"};
  double period_us = 100.0;
  double snr_db = 20.0;
  bool no_noise = false;
  std::uint64_t seed = 1;
  int seeds = 1;
  bool paper_excitation = false;
  bool all_phases = false;
  double emf_advance = 0.5;
  double identification_s = 0.05;
  double control_s = 1.0;
  std::string summary_path;
  std::string integrator = "cvode";
  app.add_option("--integrator", integrator,
                 "plant integrator: cvode (BDF, reference) or arkode-erk")
      ->check(CLI::IsMember({"cvode", "arkode-erk"}));
  app.add_option("--period-us", period_us, "control period [us]")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--snr-db", snr_db, "measurement SNR [dB] (NOTES.md definition)");
  app.add_flag("--no-noise", no_noise, "noise-free measurements");
  app.add_option("--seed", seed, "noise seed");
  app.add_option("--seeds", seeds, "run this many seeds (seed, seed+1, ...) and print statistics")
      ->check(CLI::Range(1, 1000));
  app.add_flag("--paper-excitation", paper_excitation,
               "the paper's exact 70 V open-loop input (38): ~66 A, emulator only");
  app.add_flag("--all-phases", all_phases, "stack all three phase equations in (18)");
  app.add_option("--emf-advance", emf_advance, "back-EMF cancellation advance [periods]")
      ->check(CLI::Range(0.0, 2.0));
  app.add_option("--identification-s", identification_s, "identification time [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--control-s", control_s, "control time [s]")->check(CLI::NonNegativeNumber);
  app.add_option("--summary", summary_path, "write a JSON summary here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is exit 0; any bad flag or value is exit 2, with CLI11's message naming it.
    return app.exit(e) == 0 ? 0 : 2;
  }

  ScenarioConfig cfg = bldc::sim::PaperScenario();
  cfg.drive.period_s = period_us / 1e6;  // division: 100 / 1e6 is exactly the double 1e-4
  cfg.identification_s = identification_s;
  cfg.control_s = control_s;
  cfg.drive.emf_advance_periods = emf_advance;
  cfg.plant.integrator = *bldc::plant::ParseIntegratorKind(integrator);
  if (paper_excitation) cfg.drive.excitation.mode = bldc::core::ExcitationMode::kPaperOpenLoop;
  if (all_phases) cfg.drive.electrical.use_phase = {true, true, true};
  if (!no_noise) {
    cfg.plant.noise.mode = bldc::plant::NoiseMode::kSnr;
    cfg.plant.noise.snr_db = snr_db;
  }
  if (const std::string msg = bldc::sim::ValidateScenario(cfg); !msg.empty()) {
    std::cerr << "bldc-sim: invalid configuration: " << msg << "\n";
    return 2;
  }
  fmt::print("bldc-sim: period {} us, {}, identification {} s ({}), control {} s\n", period_us,
             no_noise ? std::string("no noise") : fmt::format("{} dB SNR", snr_db),
             identification_s, paper_excitation ? "paper's 70 V input" : "current-limited input",
             control_s);

  std::vector<ScenarioResult> results;
  for (int s = 0; s < seeds; ++s) {
    cfg.plant.noise.seed = seed + static_cast<std::uint64_t>(s);
    results.push_back(bldc::sim::RunScenario(cfg));
    const ScenarioResult& r = results.back();
    if (seeds > 1) {
      const auto err = bldc::report::RelativeErrors(r.estimate.params, r.true_params);
      fmt::print(
          "  seed {:4d}: Rs {:+7.3f} %  L {:+7.3f} %  ep {:+7.3f} %  J {:+7.3f} %  "
          "rms {:.3f} / {:.3f} / {:.3f} rad/s\n",
          cfg.plant.noise.seed, 100 * err[0], 100 * err[1], 100 * err[2], 100 * err[3],
          r.summary.tracking[0].rms_rad_s, r.summary.tracking[1].rms_rad_s,
          r.summary.tracking[2].rms_rad_s);
    }
  }
  int exit_code = 0;
  for (const ScenarioResult& r : results) {
    if (r.control_status != bldc::core::PlausibilityStatus::kOk) {
      std::cerr << "bldc-sim: control refused: " << bldc::core::ToString(r.control_status) << "\n";
      exit_code = 1;
    }
    if (r.plant_status != bldc::plant::Status::kOk) {
      std::cerr << "bldc-sim: plant failed: " << bldc::plant::ToString(r.plant_status) << "\n";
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

int main(int argc, char** argv) {
  // Nothing may escape main: a failure (SUNDIALS set-up, the summary file) is a message and
  // exit code 1, not std::terminate.
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bldc-sim: %s\n", e.what());
    return 1;
  }
}
