// bldc-identify-bench: the identification benchmark. For every motor × period × window it runs
// N seeds in process and prints, per parameter and estimator (the paper's algebraic one, the
// output-error fit), the bias, the standard deviation and the max |error| over the seeds, the
// Cramér–Rao bound's standard deviation (mean over the seeds) and the ratio sd / CRB; then the
// peak true current and the fit's compute time. Relative figures in % of the true value. With
// --control-s > 0 (default 1 s, the paper's), each seed is also controlled three times after
// the same identification: on the algebraic estimate, on the refined one and given the true
// parameters; printed are the RMS speed errors per window (max and median over the seeds) and
// the refined run's ratio to the truth's in the sine window.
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
#include "bldc/sim/identification_trial.hpp"

namespace {

using bldc::core::MotorParams;

constexpr const char* kParamNames[4] = {"Rs", "L", "ep", "J"};
/// By bldc::sim::ControlOn.
constexpr const char* kControlNames[bldc::sim::kControlRuns] = {"paper", "fit", "truth"};
constexpr auto kRefined = static_cast<std::size_t>(bldc::sim::ControlOn::kRefined);
constexpr auto kTruth = static_cast<std::size_t>(bldc::sim::ControlOn::kTruth);
constexpr std::size_t kSineWindow = 2;  ///< [0.60, 1.00) s of ControlOutcome::rms_rad_s

double Get(const MotorParams& p, int k) {
  switch (k) {
    case 0:
      return p.Rs_Ohm;
    case 1:
      return p.L_H;
    case 2:
      return p.ep_Nm_A;
    default:
      return p.J_kgm2;
  }
}

struct Stats {
  double bias = 0.0, sd = 0.0, max_abs = 0.0;
};

Stats Summarise(const std::vector<double>& e) {
  Stats s;
  if (e.empty()) return s;
  const auto n = static_cast<double>(e.size());
  for (double x : e) s.bias += x / n;
  for (double x : e) {
    s.sd += (x - s.bias) * (x - s.bias);
    s.max_abs = std::max(s.max_abs, std::abs(x));
  }
  s.sd = e.size() > 1 ? std::sqrt(s.sd / (n - 1.0)) : 0.0;
  return s;
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    out.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

// A comma-separated list of numbers in [lo, hi]; false (after saying why) otherwise.
bool ParseList(const char* flag, const std::string& text, double lo, double hi,
               std::vector<double>& out) {
  for (const std::string& item : SplitList(text)) {
    double v = 0.0;
    std::size_t used = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !(v >= lo && v <= hi)) {
      std::fprintf(stderr, "%s: '%s' is not a number in [%g, %g]\n", flag, item.c_str(), lo, hi);
      return false;
    }
    out.push_back(v);
  }
  return true;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

namespace {
int Run(int argc, char** argv) {
  CLI::App app{
      "bldc-identify-bench: identification accuracy over seeds, against the "
      "Cramér–Rao bound"};
  int seeds = 20;
  int first_seed = 1;
  std::string motors_text = "paper,small,large";
  std::string periods_text = "100,50,250";
  std::string windows_text = "10,20,50";
  std::string snr = "20";
  std::int64_t encoder_counts = 4096;
  std::string json_path;
  double control_s = 1.0;
  app.add_option("--seeds", seeds, "seeds per configuration")->check(CLI::Range(1, 10000));
  app.add_option("--first-seed", first_seed, "the first seed")->check(CLI::Range(1, 1 << 30));
  app.add_option("--motors", motors_text, "motors, comma-separated (paper, small, large)");
  app.add_option("--periods-us", periods_text, "control periods [µs], comma-separated");
  app.add_option("--windows-ms", windows_text, "identification windows [ms], comma-separated");
  app.add_option("--snr-db", snr, "SNR of i and ω [dB], or 'none' (noise-free)");
  app.add_option("--encoder-counts", encoder_counts, "encoder counts per revolution (0: exact)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 24));
  app.add_option("--json", json_path, "also write every trial's numbers to this file");
  app.add_option("--control-s", control_s,
                 "control stage of the three control runs per seed [s]; 0: none")
      ->check(CLI::Range(0.0, 10.0));
  if (const auto stop = bldc::config::ParseCommandLine(app, argc, argv)) {
    return bldc::config::PrintCommandLineExit(*stop, "bldc-identify-bench");
  }

  const std::vector<std::string> motors = SplitList(motors_text);
  std::vector<double> periods_us, windows_ms;
  if (!ParseList("--periods-us", periods_text, 10.0, 10000.0, periods_us) ||
      !ParseList("--windows-ms", windows_text, 1.0, 1000.0, windows_ms)) {
    return 2;
  }
  double snr_db = std::numeric_limits<double>::infinity();
  if (snr != "none") {
    try {
      std::size_t used = 0;
      snr_db = std::stod(snr, &used);
      if (used != snr.size() || !std::isfinite(snr_db)) throw std::invalid_argument(snr);
    } catch (const std::exception&) {
      std::fprintf(stderr, "--snr-db: '%s' is not a number of dB or 'none'\n", snr.c_str());
      return 2;
    }
  }
  std::vector<bldc::sim::BenchMotor> chosen;
  for (const std::string& name : motors) {
    bool found = false;
    for (const auto& m : bldc::sim::BenchMotors()) {
      if (m.name == name) {
        chosen.push_back(m);
        found = true;
      }
    }
    if (!found) {
      std::fprintf(stderr, "--motors: unknown motor '%s' (paper, small, large)\n", name.c_str());
      return 2;
    }
  }

  nlohmann::json all = nlohmann::json::array();
  fmt::print(
      "identification benchmark: {} seeds from {}, SNR {}, encoder {} counts/rev; "
      "errors in % of the truth\n",
      seeds, first_seed, snr == "none" ? "none" : snr + " dB", encoder_counts);
  for (const auto& motor : chosen) {
    for (double period_us : periods_us) {
      for (double window_ms : windows_ms) {
        std::vector<double> err[2][4];
        std::vector<double> crb[4];
        std::vector<double> fit_ms, iterations, simulations;
        double peak_A = 0.0;
        int failed = 0, limit = 0;
        // [run][window] RMS speed error per seed; the sine window's refined / truth ratio.
        std::vector<double> speed[bldc::sim::kControlRuns][3];
        std::vector<double> sine_ratio;
        double control_peak_A[bldc::sim::kControlRuns] = {};
        int refused[bldc::sim::kControlRuns] = {}, faulted[bldc::sim::kControlRuns] = {};
        for (int s = 0; s < seeds; ++s) {
          bldc::sim::TrialConfig t;
          t.motor = motor;
          t.period_s = period_us * 1e-6;
          t.window_s = window_ms * 1e-3;
          t.snr_db = snr_db;
          t.seed = static_cast<std::uint64_t>(first_seed) + static_cast<std::uint64_t>(s);
          t.encoder_counts_per_rev = encoder_counts;
          t.control_s = control_s;
          bldc::sim::TrialResult r;
          try {
            r = bldc::sim::RunIdentificationTrial(t);
          } catch (const std::exception& e) {
            std::fprintf(stderr, "bldc-identify-bench: %s\n", e.what());
            return 1;
          }
          if (r.refined.status == bldc::core::FitStatus::kFailed) ++failed;
          if (r.refined.status == bldc::core::FitStatus::kIterationLimit) ++limit;
          peak_A = std::max(peak_A, r.peak_true_current_A);
          fit_ms.push_back(r.fit_time_s * 1e3);
          iterations.push_back(r.refined.iterations);
          simulations.push_back(r.refined.simulations);
          nlohmann::json row{{"motor", motor.name},
                             {"period_us", period_us},
                             {"window_ms", window_ms},
                             {"seed", t.seed},
                             {"status", std::string(ToString(r.refined.status))},
                             {"fit_ms", r.fit_time_s * 1e3},
                             {"peak_true_current_A", r.peak_true_current_A}};
          for (int k = 0; k < 4; ++k) {
            const double truth = Get(r.truth, k);
            err[0][k].push_back(100.0 * (Get(r.algebraic, k) - truth) / truth);
            err[1][k].push_back(100.0 * (Get(r.refined.params, k) - truth) / truth);
            crb[k].push_back(100.0 * Get(r.crb_sigma, k) / truth);
            row[kParamNames[k]] = {{"truth", truth},
                                   {"algebraic", Get(r.algebraic, k)},
                                   {"refined", Get(r.refined.params, k)},
                                   {"refined_sigma", Get(r.refined.sigma, k)},
                                   {"crb_sigma", Get(r.crb_sigma, k)}};
          }
          if (control_s > 0.0) {
            nlohmann::json runs = nlohmann::json::object();
            for (std::size_t c = 0; c < bldc::sim::kControlRuns; ++c) {
              const bldc::sim::ControlOutcome& o = r.control[c];
              if (!o.controlled) ++refused[c];
              if (!o.fault.empty()) ++faulted[c];
              control_peak_A[c] = std::max(control_peak_A[c], o.peak_true_current_A);
              for (std::size_t w = 0; w < 3; ++w) {
                if (std::isfinite(o.rms_rad_s[w])) speed[c][w].push_back(o.rms_rad_s[w]);
              }
              runs[kControlNames[c]] = {{"rms_rad_s", o.rms_rad_s},
                                        {"peak_true_current_A", o.peak_true_current_A},
                                        {"controlled", o.controlled},
                                        {"fault", o.fault}};
            }
            const double fit_sine = r.control[kRefined].rms_rad_s[kSineWindow];
            const double truth_sine = r.control[kTruth].rms_rad_s[kSineWindow];
            if (std::isfinite(fit_sine) && std::isfinite(truth_sine) && truth_sine > 0.0) {
              sine_ratio.push_back(fit_sine / truth_sine);
            }
            row["control"] = runs;
          }
          all.push_back(row);
        }
        std::fprintf(stderr, "[bench] %s %.0f µs %.0f ms: %d seeds done\n", motor.name.c_str(),
                     period_us, window_ms, seeds);
        fmt::print(
            "\n{} motor, {:.0f} µs, {:.0f} ms window: peak true |i| {:.2f} A; fit {:.1f} ms "
            "median, {:.1f} ms max ({:.0f} iterations, {:.0f} simulations median); {} failed, {} "
            "at "
            "the iteration limit\n",
            motor.name, period_us, window_ms, peak_A, Median(fit_ms),
            fit_ms.empty() ? 0.0 : *std::max_element(fit_ms.begin(), fit_ms.end()),
            Median(iterations), Median(simulations), failed, limit);
        fmt::print("  {:<3} | {:>7} {:>6} {:>6} | {:>7} {:>6} {:>6} | {:>6} {:>6} {:>6}\n", "",
                   "paper", "sd", "max", "fit", "sd", "max", "CRB", "sd/CRB", "paper/");
        fmt::print("  {:<3} | {:>7} {:>6} {:>6} | {:>7} {:>6} {:>6} | {:>6} {:>6} {:>6}\n", "",
                   "bias", "", "|err|", "bias", "", "|err|", "sd", "(fit)", "CRB");
        for (int k = 0; k < 4; ++k) {
          const Stats a = Summarise(err[0][k]);
          const Stats f = Summarise(err[1][k]);
          double mean_crb = 0.0;
          for (double c : crb[k]) mean_crb += c / static_cast<double>(crb[k].size());
          const auto ratio = [&](double sd) { return mean_crb > 0.0 ? sd / mean_crb : 0.0; };
          fmt::print(
              "  {:<3} | {:>+7.3f} {:>6.3f} {:>6.3f} | {:>+7.3f} {:>6.3f} {:>6.3f} | {:>6.3f} "
              "{:>6.2f} {:>6.2f}\n",
              kParamNames[k], a.bias, a.sd, a.max_abs, f.bias, f.sd, f.max_abs, mean_crb,
              ratio(f.sd), ratio(std::sqrt(a.sd * a.sd + a.bias * a.bias)));
        }
        if (control_s > 0.0) {
          fmt::print(
              "  RMS speed error [rad/s], max (median) over the seeds, on the true speed:\n");
          fmt::print("  {:<7} | {:>15} | {:>15} | {:>15} | {:>8} | {}\n", "control",
                     "[0.15, 0.25) s", "[0.40, 0.50) s", "[0.60, 1.00) s", "peak |i|",
                     "refused / faulted");
          for (std::size_t c = 0; c < bldc::sim::kControlRuns; ++c) {
            fmt::print("  {:<7}", kControlNames[c]);
            for (std::size_t w = 0; w < 3; ++w) {
              const std::vector<double>& v = speed[c][w];
              if (v.empty()) {
                fmt::print(" | {:>15}", "not reached");
              } else {
                fmt::print(" | {:>7.3f} ({:>5.3f})", *std::max_element(v.begin(), v.end()),
                           Median(v));
              }
            }
            fmt::print(" | {:>6.2f} A | {} / {}\n", control_peak_A[c], refused[c], faulted[c]);
          }
          const std::vector<double>& fs = speed[kRefined][kSineWindow];
          const std::vector<double>& ts = speed[kTruth][kSineWindow];
          if (!fs.empty() && !ts.empty() && !sine_ratio.empty()) {
            fmt::print(
                "  sine window: refined max / truth max {:.2f}; refined / truth per seed max "
                "{:.2f}, "
                "median {:.2f}\n",
                *std::max_element(fs.begin(), fs.end()) / *std::max_element(ts.begin(), ts.end()),
                *std::max_element(sine_ratio.begin(), sine_ratio.end()), Median(sine_ratio));
          }
        }
        std::fflush(stdout);
      }
    }
  }
  if (!json_path.empty()) {
    std::ofstream(json_path) << all.dump(1) << "\n";
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  return bldc::config::RunMain("bldc-identify-bench", Run, argc, argv);
}
