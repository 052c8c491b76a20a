#include "bldc/sim/tracking_trial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "bldc/sim/scenario.hpp"

namespace bldc::sim {

core::ParameterSchedule TrackingSchedule(const TrackingTimeline& t, double identification_s) {
  using core::ChangeKind;
  using core::ScheduledParam;
  const double t0 = identification_s;  // control time 0 in plant time
  core::ParameterSchedule s;
  const double rs_start = t0 + t.rs_ramp_start_s;
  s.changes.push_back(core::ParameterChange{ScheduledParam::kRs, ChangeKind::kRamp, rs_start,
                                            rs_start + t.rs_ramp_s, t.rs_factor});
  for (std::size_t k = 0; k < t.j_step_s.size(); ++k) {
    const double at = t0 + t.j_step_s[k];
    s.changes.push_back(
        core::ParameterChange{ScheduledParam::kJ, ChangeKind::kStep, at, at, t.j_factor[k]});
  }
  const double load_at = t0 + t.load_step_s;
  s.changes.push_back(core::ParameterChange{ScheduledParam::kLoad, ChangeKind::kStep, load_at,
                                            load_at, t.load_step_Nm});
  return s;
}

std::vector<report::TrackingWindow> TrackingWindows(const TrackingTimeline& t) {
  std::vector<report::TrackingWindow> out;
  const auto passes = static_cast<int>(std::floor(t.control_s / t.repeat_s + 1e-9));
  for (int pass = 0; pass < passes; ++pass) {
    const double pass_s = pass * t.repeat_s;
    for (const report::TrackingWindow& w : report::PaperTrackingWindows()) {
      out.push_back(report::TrackingWindow{pass_s + w.from_s, pass_s + w.to_s});
    }
  }
  return out;
}

const char* ToString(TrackingRun run) noexcept {
  switch (run) {
    case TrackingRun::kOnline:
      return "online";
    case TrackingRun::kOnlineNoExcitation:
      return "online-noexc";
    case TrackingRun::kFrozen:
      return "frozen";
    case TrackingRun::kTruth:
      return "truth";
  }
  return "unknown";
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// m = max(m, v), NaN m: none yet.
void KeepMax(double& m, double v) { m = std::isnan(m) ? v : std::max(m, v); }

double RelError(double estimate, double truth) { return std::abs(estimate - truth) / truth; }

// Scores one run sample by sample against the truth the plant reports with it.
class RunScorer {
 public:
  RunScorer(const TrackingTimeline& timeline, TrackingRun run, const core::MotorParams& nominal,
            double alpha_per_K)
      : t_(timeline),
        run_(run),
        nominal_(nominal),
        alpha_per_K_(alpha_per_K),
        windows_(TrackingWindows(timeline)),
        sum_sq_(windows_.size(), 0.0),
        count_(windows_.size(), 0) {
    out_.max_rel_error.fill(kNaN);
    out_.j_step_max_rel_error.fill(kNaN);
    out_.tau_load_max_error_Nm = kNaN;
    out_.winding_max_error_K = kNaN;
  }

  void Add(const TraceSample& s) {
    const core::StepTelemetry& tel = s.telemetry;
    if (tel.stage != core::DriveState::kControl) return;
    const double t = tel.stage_time_s;
    ++out_.control_samples;
    for (const double i : s.truth.i_A) {
      if (std::abs(i) > out_.peak_true_current_A) {
        out_.peak_true_current_A = std::abs(i);
        out_.peak_true_current_t_s = t;
      }
    }
    if (tel.online.state[core::kOnlineRs] == core::OnlineState::kExciting) ++zero_torque_;
    if (tel.online.state[core::kOnlineJ] == core::OnlineState::kExciting) ++dither_;
    const double e_rad_s = s.truth.omega_rad_s - tel.reference.omega_rad_s;
    for (std::size_t w = 0; w < windows_.size(); ++w) {
      if (t >= windows_[w].from_s && t < windows_[w].to_s) {
        sum_sq_[w] += e_rad_s * e_rad_s;
        ++count_[w];
      }
    }
    if (t < t_.score_from_s) return;

    const bool on_line = run_ == TrackingRun::kOnline || run_ == TrackingRun::kOnlineNoExcitation;
    const core::MotorParams& est = on_line                       ? tel.online.params
                                   : run_ == TrackingRun::kTruth ? s.params_in_use
                                                                 : tel.estimate.params;
    const core::MotorParams& truth = s.true_params;
    KeepMax(out_.max_rel_error[1], RelError(est.L_H, truth.L_H));
    KeepMax(out_.max_rel_error[2], RelError(est.ep_Nm_A, truth.ep_Nm_A));

    const bool rs_scored = t < t_.rs_ramp_start_s || t >= t_.rs_ramp_start_s + t_.rs_settle_s;
    if (rs_scored) {
      KeepMax(out_.max_rel_error[0], RelError(est.Rs_Ohm, truth.Rs_Ohm));
      if (s.winding.valid) {
        const double true_rise_K = (truth.Rs_Ohm / nominal_.Rs_Ohm - 1.0) / alpha_per_K_;
        KeepMax(out_.winding_max_error_K, std::abs(s.winding.rise_K - true_rise_K));
      }
    }

    // The J step in force (none before the first), scored from j_settle_s after it.
    std::size_t steps = 0;
    while (steps < t_.j_step_s.size() && t >= t_.j_step_s[steps]) ++steps;
    if (steps == 0 || t >= t_.j_step_s[steps - 1] + t_.j_settle_s) {
      const double e = RelError(est.J_kgm2, truth.J_kgm2);
      KeepMax(out_.max_rel_error[3], e);
      if (steps > 0) KeepMax(out_.j_step_max_rel_error[steps - 1], e);
    }

    if (on_line && t >= t_.load_step_s + t_.load_settle_s) {
      KeepMax(out_.tau_load_max_error_Nm, std::abs(tel.online.tau_load_Nm - s.tau_load_Nm));
    }
  }

  TrackingOutcome Finish() {
    out_.rms_rad_s.resize(windows_.size());
    for (std::size_t w = 0; w < windows_.size(); ++w) {
      out_.rms_rad_s[w] =
          count_[w] > 0 ? std::sqrt(sum_sq_[w] / static_cast<double>(count_[w])) : kNaN;
    }
    if (out_.control_samples > 0) {
      const auto n = static_cast<double>(out_.control_samples);
      out_.zero_torque_fraction = static_cast<double>(zero_torque_) / n;
      out_.dither_fraction = static_cast<double>(dither_) / n;
    }
    return out_;
  }

 private:
  TrackingTimeline t_;
  TrackingRun run_;
  core::MotorParams nominal_;
  double alpha_per_K_;
  std::vector<report::TrackingWindow> windows_;
  std::vector<double> sum_sq_;
  std::vector<std::int64_t> count_;
  std::int64_t zero_torque_ = 0;
  std::int64_t dither_ = 0;
  TrackingOutcome out_{};
};

ScenarioConfig TrackingScenario(const TrackingTrialConfig& t, TrackingRun run) {
  ScenarioConfig cfg = PaperScenario();
  cfg.drive.core.period_s = t.period_s;
  cfg.control_s = t.timeline.control_s;
  cfg.drive.core.reference.repeat_s = t.timeline.repeat_s;
  cfg.plant.schedule = TrackingSchedule(t.timeline, cfg.identification_s);
  SetEncoder(cfg, t.encoder_counts_per_rev);
  if (std::isfinite(t.snr_db)) {
    cfg.plant.noise.mode = plant::NoiseMode::kSnr;
    cfg.plant.noise.snr_db = t.snr_db;
    cfg.plant.noise.seed = t.seed;
  }
  switch (run) {
    case TrackingRun::kOnline:
      cfg.drive.core.online = true;
      cfg.drive.core.online_estimator.excitation_enabled = true;
      break;
    case TrackingRun::kOnlineNoExcitation:
      cfg.drive.core.online = true;
      cfg.drive.core.online_estimator.excitation_enabled = false;
      break;
    case TrackingRun::kFrozen:
      cfg.drive.core.online = false;
      break;
    case TrackingRun::kTruth:
      cfg.drive.core.online = false;
      cfg.control_on_truth = true;
      break;
  }
  return cfg;
}

}  // namespace

TrackingTrialResult RunTrackingTrial(const TrackingTrialConfig& config) {
  TrackingTrialResult result;
  for (std::size_t k = 0; k < kTrackingRuns; ++k) {
    const auto run = static_cast<TrackingRun>(k);
    if (run == TrackingRun::kOnlineNoExcitation && !config.excitation_run) continue;
    ScenarioConfig cfg = TrackingScenario(config, run);
    result.nominal = cfg.plant.params;
    RunScorer scorer(config.timeline, run, cfg.plant.params, cfg.drive.temperature.alpha_per_K);
    cfg.on_sample = [&scorer](const TraceSample& s) { scorer.Add(s); };
    const ScenarioResult r = RunScenario(cfg);
    TrackingOutcome out = scorer.Finish();
    out.controlled = r.control_status == core::PlausibilityStatus::kOk;
    if (!r.summary.faults.empty()) {
      const report::FaultRecord& f = r.summary.faults.front();
      out.fault = f.name + " at t = " + std::to_string(f.t_s) + " s";
    }
    result.runs[k] = std::move(out);
    result.ran[k] = true;
  }
  return result;
}

}  // namespace bldc::sim
