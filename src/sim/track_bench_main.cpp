// bldc-track-bench: the tracking benchmark (scripts/bench track). For N seeds in process, the
// paper's motor is identified and then controlled for seconds on the paper's reference, repeated,
// while it changes (Rs ramped +30 % over 1 s, J stepped +50 % at constant speed and in the sine,
// a load step: bldc::sim::TrackingTimeline), four times per seed: with the on-line estimator,
// the same without its excitation, on the estimate frozen after the first identification, and
// given the true parameters at every sample. Prints, side by side and as median (max) over the
// seeds: each parameter's max |error| against the truth after settling, the winding's ΔT error,
// the RMS speed error per window with the ratios online / truth and frozen / online and the
// excitation's cost (online − online without it), the peak true current; then issue 14's
// targets, each met or missed. --json writes every seed's numbers and the summary.
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bldc/config/command_line.hpp"
#include "bldc/sim/tracking_trial.hpp"

namespace {

using bldc::sim::kTrackingRuns;
using bldc::sim::TrackingOutcome;
using bldc::sim::TrackingRun;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr auto kOnline = static_cast<std::size_t>(TrackingRun::kOnline);
constexpr auto kNoExcitation = static_cast<std::size_t>(TrackingRun::kOnlineNoExcitation);
constexpr auto kFrozen = static_cast<std::size_t>(TrackingRun::kFrozen);
constexpr auto kTruth = static_cast<std::size_t>(TrackingRun::kTruth);

// Issue 14's targets.
constexpr double kRsTarget = 0.02;
constexpr double kJTarget = 0.02;
constexpr double kLEpTarget = 0.01;
constexpr double kOnlineOverTruthTarget = 1.2;
constexpr double kFrozenOverOnlineTarget = 2.0;
constexpr double kPeakCurrentTarget_A = 10.0;
constexpr double kExcitationCostTarget_rad_s = 0.5;

// The finite values of v.
std::vector<double> Finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v) {
    if (std::isfinite(x)) out.push_back(x);
  }
  return out;
}

double Median(const std::vector<double>& values) {
  std::vector<double> v = Finite(values);
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Max(const std::vector<double>& values) {
  const std::vector<double> v = Finite(values);
  return v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
}

double Min(const std::vector<double>& values) {
  const std::vector<double> v = Finite(values);
  return v.empty() ? kNaN : *std::min_element(v.begin(), v.end());
}

// "median (worst)" of the seeds' values, scaled; "—" when none.
std::string Cell(const std::vector<double>& v, double scale, int width, bool worst_is_min = false) {
  const double med = Median(v);
  const double worst = worst_is_min ? Min(v) : Max(v);
  if (std::isnan(med)) return fmt::format("{:>{}}", "—", width);
  return fmt::format("{:>{}}", fmt::format("{:.3f} ({:.3f})", scale * med, scale * worst), width);
}

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json Numbers(const std::vector<double>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (double x : v) out.push_back(Number(x));
  return out;
}

nlohmann::json ToJson(const TrackingOutcome& o) {
  return {{"controlled", o.controlled},
          {"fault", o.fault},
          {"max_rel_error",
           {{"Rs", Number(o.max_rel_error[0])},
            {"L", Number(o.max_rel_error[1])},
            {"ep", Number(o.max_rel_error[2])},
            {"J", Number(o.max_rel_error[3])}}},
          {"j_step_max_rel_error", Numbers(std::vector<double>(o.j_step_max_rel_error.begin(),
                                                               o.j_step_max_rel_error.end()))},
          {"tau_load_max_error_Nm", Number(o.tau_load_max_error_Nm)},
          {"winding_max_error_K", Number(o.winding_max_error_K)},
          {"rms_rad_s", Numbers(o.rms_rad_s)},
          {"peak_true_current_A", o.peak_true_current_A},
          {"peak_true_current_t_s", o.peak_true_current_t_s},
          {"zero_torque_fraction", o.zero_torque_fraction},
          {"dither_fraction", o.dither_fraction},
          {"control_samples", o.control_samples}};
}

std::string Interval(double from_s, double to_s) {
  return fmt::format("[{:.2f}, {:.2f})", from_s, to_s);
}

// What the reference does over a window of one pass (the paper's windows, in order).
const char* WindowSegment(std::size_t w) {
  constexpr const char* kSegments[3] = {"300", "100", "sine"};
  return kSegments[w % 3];
}

// The rows of the parameter table, in order: Rs, L, ep, J (TrackingOutcome::max_rel_error),
// J after each of its three steps, the on-line τL, the winding's ΔT.
constexpr std::size_t kRows = 9;
constexpr std::size_t kJStepRow = 4;
constexpr std::size_t kTauRow = 7;
constexpr const char* kRowNames[kRows] = {"Rs [%]",       "L [%]",        "ep [%]",
                                          "J [%]",        "J step 1 [%]", "J step 2 [%]",
                                          "J step 3 [%]", "tau_L [mN·m]", "winding dT [K]"};
constexpr const char* kRowKeys[kRows] = {
    "Rs", "L", "ep", "J", "J_step_1", "J_step_2", "J_step_3", "tau_load_Nm", "winding_K"};
constexpr double kRowScale[kRows] = {100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 1000.0, 1.0};

double RowValue(const TrackingOutcome& o, std::size_t row) {
  if (row < 4) return o.max_rel_error[row];
  if (row < kTauRow) return o.j_step_max_rel_error[row - kJStepRow];
  return row == kTauRow ? o.tau_load_max_error_Nm : o.winding_max_error_K;
}

// Where each row is scored (TrackingOutcome).
std::vector<std::string> RowScored(const bldc::sim::TrackingTimeline& t) {
  const double end = t.control_s;
  const std::string all = Interval(t.score_from_s, end);
  const std::string rs = Interval(t.score_from_s, t.rs_ramp_start_s) + " " +
                         Interval(t.rs_ramp_start_s + t.rs_settle_s, end);
  const std::string j =
      Interval(t.score_from_s, t.j_step_s[0]) + fmt::format(" & steps +{:.2f}", t.j_settle_s);
  std::vector<std::string> out{rs, all, all, j};
  for (std::size_t k = 0; k < 3; ++k) {
    const double to = k + 1 < 3 ? t.j_step_s[k + 1] : end;
    out.push_back(Interval(t.j_step_s[k] + t.j_settle_s, to) +
                  fmt::format(" x{:.1f}", t.j_factor[k]));
  }
  out.push_back(Interval(t.load_step_s + t.load_settle_s, end));
  out.push_back(rs);
  return out;
}

int Run(int argc, char** argv) {
  CLI::App app{
      "bldc-track-bench: the on-line estimator against the truth while the motor changes "
      "(issue 14)"};
  int seeds = 20;
  int first_seed = 1;
  std::string snr = "20";
  double period_us = 100.0;
  std::int64_t encoder_counts = bldc::core::kDefaultEncoderCountsPerRev;
  std::string json_path;
  bool no_excitation_run = false;
  app.add_option("--seeds", seeds, "seeds")->check(CLI::Range(1, 10000));
  app.add_option("--first-seed", first_seed, "the first seed")->check(CLI::Range(1, 1 << 30));
  app.add_option("--snr-db", snr, "SNR of i and ω [dB], or 'none' (noise-free)");
  app.add_option("--period-us", period_us, "control period [µs]")->check(CLI::Range(20.0, 500.0));
  app.add_option("--encoder-counts", encoder_counts, "encoder counts per revolution (0: exact)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 24));
  app.add_option("--json", json_path, "also write every seed's numbers and the summary here");
  app.add_flag("--no-excitation-run", no_excitation_run,
               "leave out the on-line run without excitation (and the excitation's cost)");
  if (const auto stop = bldc::config::ParseCommandLine(app, argc, argv)) {
    return bldc::config::PrintCommandLineExit(*stop, "bldc-track-bench");
  }
  double snr_db = std::numeric_limits<double>::infinity();
  if (snr != "none") {
    try {
      std::size_t used = 0;
      snr_db = std::stod(snr, &used);
      if (used != snr.size() || !std::isfinite(snr_db)) throw std::invalid_argument(snr);
    } catch (const std::exception&) {
      std::fprintf(stderr, "bldc-track-bench: --snr-db: '%s' is not a number of dB or 'none'\n",
                   snr.c_str());
      return 2;
    }
  }
  std::ofstream json_file;
  if (!json_path.empty()) {
    json_file.open(json_path);
    if (!json_file) {
      std::fprintf(stderr, "bldc-track-bench: --json: cannot write '%s'\n", json_path.c_str());
      return 2;
    }
  }

  bldc::sim::TrackingTrialConfig trial;
  trial.period_s = period_us / 1e6;  // 100 µs: exactly the scenario's 1e-4 s
  trial.snr_db = snr_db;
  trial.encoder_counts_per_rev = encoder_counts;
  trial.excitation_run = !no_excitation_run;
  const bldc::sim::TrackingTimeline& tl = trial.timeline;
  const std::vector<bldc::report::TrackingWindow> windows = bldc::sim::TrackingWindows(tl);
  const std::size_t n_windows = windows.size();

  // [row][run] and [window][run]: the seeds' values.
  std::vector<double> values[kRows][kTrackingRuns];
  std::vector<double> peak[kTrackingRuns], zero_torque[kTrackingRuns], dither[kTrackingRuns];
  std::vector<std::vector<double>> rms[kTrackingRuns];
  for (auto& r : rms) r.assign(n_windows, {});
  std::vector<std::vector<double>> online_over_truth(n_windows), frozen_over_online(n_windows),
      excitation_cost(n_windows);
  int refused[kTrackingRuns] = {}, faulted[kTrackingRuns] = {};
  std::vector<std::string> fault_lines;
  nlohmann::json seed_rows = nlohmann::json::array();

  fmt::print(
      "tracking benchmark: {} seeds from {}, SNR {}, encoder {} counts/rev, {:.0f} µs; {:.1f} s "
      "of control on the paper's reference repeated every {:.1f} s\n",
      seeds, first_seed, snr == "none" ? "none" : snr + " dB", encoder_counts, period_us,
      tl.control_s, tl.repeat_s);
  fmt::print(
      "changes (control time): Rs ×{:.2f} ramp over [{:.2f}, {:.2f}] s; J ×{:.2f} at {:.2f} s "
      "(100 rad/s), ×{:.2f} at {:.2f} s (sine), ×{:.2f} at {:.2f} s (sine); load {:+.3f} N·m "
      "at {:.2f} s (100 rad/s)\n",
      tl.rs_factor, tl.rs_ramp_start_s, tl.rs_ramp_start_s + tl.rs_ramp_s, tl.j_factor[0],
      tl.j_step_s[0], tl.j_factor[1], tl.j_step_s[1], tl.j_factor[2], tl.j_step_s[2],
      tl.load_step_Nm, tl.load_step_s);
  std::fflush(stdout);

  for (int s = 0; s < seeds; ++s) {
    trial.seed = static_cast<std::uint64_t>(first_seed) + static_cast<std::uint64_t>(s);
    const bldc::sim::TrackingTrialResult r = bldc::sim::RunTrackingTrial(trial);
    nlohmann::json runs = nlohmann::json::object();
    for (std::size_t k = 0; k < kTrackingRuns; ++k) {
      if (!r.ran[k]) continue;
      const TrackingOutcome& o = r.runs[k];
      const char* name = bldc::sim::ToString(static_cast<TrackingRun>(k));
      runs[name] = ToJson(o);
      if (!o.controlled) ++refused[k];
      if (!o.fault.empty()) {
        ++faulted[k];
        fault_lines.push_back(fmt::format("seed {} {}: {}", trial.seed, name, o.fault));
      }
      for (std::size_t row = 0; row < kRows; ++row) values[row][k].push_back(RowValue(o, row));
      peak[k].push_back(o.peak_true_current_A);
      zero_torque[k].push_back(o.zero_torque_fraction);
      dither[k].push_back(o.dither_fraction);
      for (std::size_t w = 0; w < n_windows; ++w) rms[k][w].push_back(o.rms_rad_s[w]);
    }
    for (std::size_t w = 0; w < n_windows; ++w) {
      const double on = r.runs[kOnline].rms_rad_s[w];
      const double truth = r.runs[kTruth].rms_rad_s[w];
      const double frozen = r.runs[kFrozen].rms_rad_s[w];
      online_over_truth[w].push_back(truth > 0.0 ? on / truth : kNaN);
      frozen_over_online[w].push_back(on > 0.0 ? frozen / on : kNaN);
      if (r.ran[kNoExcitation]) {
        excitation_cost[w].push_back(on - r.runs[kNoExcitation].rms_rad_s[w]);
      }
    }
    seed_rows.push_back({{"seed", trial.seed}, {"runs", runs}});
    const TrackingOutcome& on = r.runs[kOnline];
    std::fprintf(stderr,
                 "[track] seed %llu (%d of %d): online Rs %.2f %%, J %.2f %%, peak %.2f A%s\n",
                 static_cast<unsigned long long>(trial.seed), s + 1, seeds,
                 100.0 * on.max_rel_error[0], 100.0 * on.max_rel_error[3], on.peak_true_current_A,
                 on.fault.empty() ? "" : (", " + on.fault).c_str());
  }

  std::vector<std::size_t> shown;  // the runs printed
  for (std::size_t k = 0; k < kTrackingRuns; ++k) {
    if (k != kNoExcitation || !no_excitation_run) shown.push_back(k);
  }
  constexpr int kCol = 16;
  const auto run_header = [&] {
    for (std::size_t k : shown) {
      fmt::print(" | {:>{}}", bldc::sim::ToString(static_cast<TrackingRun>(k)), kCol);
    }
  };

  fmt::print(
      "\nparameters: max |error| against the truth after settling, median (max) over the seeds;"
      "\n  on line: the on-line estimate; frozen: the estimate in use; truth: the parameters "
      "given\n");
  fmt::print("  {:<16} {:<30}", "", "scored over [s]");
  run_header();
  fmt::print("\n");
  const std::vector<std::string> scored = RowScored(tl);
  nlohmann::json summary_rows = nlohmann::json::object();
  for (std::size_t row = 0; row < kRows; ++row) {
    // τL is the on-line estimator's alone; the winding's ΔT the drive's, which the truth
    // run's given parameters do not feed.
    const bool on_line_only = row == kTauRow;
    const bool drive_only = row == kRows - 1;
    fmt::print("  {:<16} {:<30}", kRowNames[row], scored[row]);
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t k : shown) {
      const bool applies =
          (!on_line_only || k == kOnline || k == kNoExcitation) && (!drive_only || k != kTruth);
      fmt::print(" | {}", applies ? Cell(values[row][k], kRowScale[row], kCol)
                                  : fmt::format("{:>{}}", "", kCol));
      j[bldc::sim::ToString(static_cast<TrackingRun>(k))] = {
          {"median", Number(Median(values[row][k]))}, {"max", Number(Max(values[row][k]))}};
    }
    summary_rows[kRowKeys[row]] = j;
    fmt::print("\n");
  }

  fmt::print(
      "\nRMS speed error on the true speed [rad/s], median (max) over the seeds; ratios per "
      "seed, median (worst)\n");
  fmt::print("  {:<18}", "window [s]");
  run_header();
  fmt::print(" | {:>{}} | {:>{}} | {:>{}}\n", "online / truth", kCol, "frozen / online", kCol,
             "exc. cost", kCol);
  nlohmann::json summary_windows = nlohmann::json::array();
  for (std::size_t w = 0; w < n_windows; ++w) {
    fmt::print("  {:<13} {:<4}", Interval(windows[w].from_s, windows[w].to_s), WindowSegment(w));
    nlohmann::json j{{"from_s", windows[w].from_s}, {"to_s", windows[w].to_s}};
    for (std::size_t k : shown) {
      fmt::print(" | {}", Cell(rms[k][w], 1.0, kCol));
      j[bldc::sim::ToString(static_cast<TrackingRun>(k))] = {{"median", Number(Median(rms[k][w]))},
                                                             {"max", Number(Max(rms[k][w]))}};
    }
    fmt::print(
        " | {} | {} | {}\n", Cell(online_over_truth[w], 1.0, kCol),
        Cell(frozen_over_online[w], 1.0, kCol, true),
        no_excitation_run ? fmt::format("{:>{}}", "", kCol) : Cell(excitation_cost[w], 1.0, kCol));
    j["online_over_truth"] = {{"median", Number(Median(online_over_truth[w]))},
                              {"max", Number(Max(online_over_truth[w]))}};
    j["frozen_over_online"] = {{"median", Number(Median(frozen_over_online[w]))},
                               {"min", Number(Min(frozen_over_online[w]))}};
    j["excitation_cost_rad_s"] = {{"median", Number(Median(excitation_cost[w]))},
                                  {"max", Number(Max(excitation_cost[w]))}};
    summary_windows.push_back(j);
  }

  fmt::print("\n  {:<47}", "peak true |i| in control [A]");
  run_header();
  fmt::print("\n  {:<47}", "");
  nlohmann::json summary_runs = nlohmann::json::object();
  for (std::size_t k : shown) {
    fmt::print(" | {}", Cell(peak[k], 1.0, kCol));
    summary_runs[bldc::sim::ToString(static_cast<TrackingRun>(k))] = {
        {"peak_true_current_A",
         {{"median", Number(Median(peak[k]))}, {"max", Number(Max(peak[k]))}}},
        {"zero_torque_fraction", Number(Median(zero_torque[k]))},
        {"dither_fraction", Number(Median(dither[k]))},
        {"refused", refused[k]},
        {"faulted", faulted[k]}};
  }
  fmt::print("\n  {:<47}", "share of control exciting: zero-torque, dither");
  for (std::size_t k : shown) {
    fmt::print(
        " | {:>{}}",
        fmt::format("{:.1f} / {:.1f} %", 100.0 * Median(zero_torque[k]), 100.0 * Median(dither[k])),
        kCol);
  }
  fmt::print("\n  {:<47}", "refused / faulted");
  for (std::size_t k : shown)
    fmt::print(" | {:>{}}", fmt::format("{} / {}", refused[k], faulted[k]), kCol);
  fmt::print("\n");
  for (const std::string& line : fault_lines) fmt::print("  fault: {}\n", line);

  // Issue 14's targets on the on-line run. "After the changes": the windows that start once
  // the last change has settled.
  const double changed_s =
      std::max({tl.rs_ramp_start_s + tl.rs_ramp_s, tl.j_step_s.back() + tl.j_settle_s,
                tl.load_step_s + tl.load_settle_s});
  double worst_ratio = kNaN, worst_frozen_ratio = kNaN, worst_cost = kNaN;
  for (std::size_t w = 0; w < n_windows; ++w) {
    const double r = Max(online_over_truth[w]);
    if (std::isfinite(r)) worst_ratio = std::isnan(worst_ratio) ? r : std::max(worst_ratio, r);
    if (windows[w].from_s >= changed_s) {
      const double f = Min(frozen_over_online[w]);
      if (std::isfinite(f)) {
        worst_frozen_ratio = std::isnan(worst_frozen_ratio) ? f : std::min(worst_frozen_ratio, f);
      }
    }
    const double c = Max(excitation_cost[w]);
    if (std::isfinite(c)) worst_cost = std::isnan(worst_cost) ? c : std::max(worst_cost, c);
  }
  const double worst_j = Max({Max(values[kJStepRow][kOnline]), Max(values[kJStepRow + 1][kOnline]),
                              Max(values[kJStepRow + 2][kOnline])});
  const double worst_l_ep = Max({Max(values[1][kOnline]), Max(values[2][kOnline])});
  struct Target {
    std::string what;
    double value;
    double bound;
    bool at_most;  // value <= bound; else value >= bound
    std::string unit;
  };
  const std::vector<Target> targets{
      {"Rs within 2 % from 200 ms after the ramp's start", 100.0 * Max(values[0][kOnline]),
       100.0 * kRsTarget, true, "%"},
      {"J within 2 % from 100 ms after each step", 100.0 * worst_j, 100.0 * kJTarget, true, "%"},
      {"L and ep within 1 % throughout", 100.0 * worst_l_ep, 100.0 * kLEpTarget, true, "%"},
      {"speed RMS within 1.2x the truth's, every window", worst_ratio, kOnlineOverTruthTarget, true,
       "x"},
      {fmt::format("speed RMS 2x better than frozen, windows from {:.2f} s", changed_s),
       worst_frozen_ratio, kFrozenOverOnlineTarget, false, "x"},
      {fmt::format("peak true |i| <= 10 A (given the truth: {:.2f} A)", Max(peak[kTruth])),
       Max(peak[kOnline]), kPeakCurrentTarget_A, true, "A"},
      {"excitation costs <= 0.5 rad/s RMS, every window", worst_cost, kExcitationCostTarget_rad_s,
       true, "rad/s"},
  };
  fmt::print("\nissue 14's targets (the on-line run, worst seed{}):\n",
             faulted[kOnline] > 0 ? fmt::format("; {} faulted", faulted[kOnline]) : "");
  nlohmann::json summary_targets = nlohmann::json::array();
  for (const Target& t : targets) {
    const bool measured = std::isfinite(t.value);
    const bool met =
        measured && faulted[kOnline] == 0 && (t.at_most ? t.value <= t.bound : t.value >= t.bound);
    fmt::print("  {:<58} {:>9} {:<5} {}\n", t.what,
               measured ? fmt::format("{:.3f}", t.value) : std::string("—"), t.unit,
               !measured ? "not measured"
               : met     ? "met"
                         : "MISSED");
    summary_targets.push_back({{"target", t.what},
                               {"value", Number(t.value)},
                               {"bound", t.bound},
                               {"unit", t.unit},
                               {"met", met}});
  }
  std::fflush(stdout);

  if (json_file.is_open()) {
    nlohmann::json timeline{
        {"control_s", tl.control_s},        {"repeat_s", tl.repeat_s},
        {"score_from_s", tl.score_from_s},  {"rs_ramp_start_s", tl.rs_ramp_start_s},
        {"rs_ramp_s", tl.rs_ramp_s},        {"rs_factor", tl.rs_factor},
        {"rs_settle_s", tl.rs_settle_s},    {"j_step_s", tl.j_step_s},
        {"j_factor", tl.j_factor},          {"j_settle_s", tl.j_settle_s},
        {"load_step_s", tl.load_step_s},    {"load_step_Nm", tl.load_step_Nm},
        {"load_settle_s", tl.load_settle_s}};
    const nlohmann::json all{
        {"config",
         {{"seeds", seeds},
          {"first_seed", first_seed},
          {"snr_db", std::isfinite(snr_db) ? nlohmann::json(snr_db) : nlohmann::json("none")},
          {"period_us", period_us},
          {"encoder_counts_per_rev", encoder_counts},
          {"timeline", timeline}}},
        {"summary",
         {{"parameters", summary_rows},
          {"windows", summary_windows},
          {"runs", summary_runs},
          {"targets", summary_targets}}},
        {"seeds", seed_rows}};
    json_file << all.dump(1) << "\n";
    if (!json_file) {
      std::fprintf(stderr, "bldc-track-bench: --json: cannot write '%s'\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bldc::config::RunMain("bldc-track-bench", Run, argc, argv);
}
