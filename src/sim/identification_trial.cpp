#include "bldc/sim/identification_trial.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace bldc::sim {

std::vector<BenchMotor> BenchMotors() {
  return {
      BenchMotor{"paper", core::PaperMotor(), 0.01, 70.0, 600.0, 1.0},
      BenchMotor{"small", core::MotorParams{1.0, 1.0e-3, 0.1, 2.0e-5}, 0.002, 30.0, 600.0, 1.0},
      // ep 1 N·m/A: the paper's 360 rad/s peak would need 360 V of the 200 V bus; a fifth of
      // its speeds keeps the back-EMF at a third of the bus, room for the GPI's transients.
      BenchMotor{"large", core::MotorParams{0.1, 1.2e-3, 1.0, 2.0e-3}, 0.05, 40.0, 300.0, 0.2},
  };
}

namespace {

// σ of each sample as the plant's noise model drew it (NOTES.md: the running RMS of the true
// signal since the stage's first sample, over 10^(snr/20)).
std::vector<core::ChannelSigma> TrueSigma(const std::vector<TraceSample>& trace, std::size_t first,
                                          std::size_t n, double snr_db) {
  std::vector<core::ChannelSigma> out(n);
  if (!std::isfinite(snr_db)) return out;
  const double ratio = std::pow(10.0, -snr_db / 20.0);
  std::array<double, 4> sum{};
  for (std::size_t k = 0; k < n; ++k) {
    const core::MotorState& x = trace[first + k].truth;
    for (std::size_t c = 0; c < 3; ++c) sum[c] += x.i_A[c] * x.i_A[c];
    sum[3] += x.omega_rad_s * x.omega_rad_s;
    const auto m = static_cast<double>(k + 1);
    for (std::size_t c = 0; c < 3; ++c) out[k].i_A[c] = ratio * std::sqrt(sum[c] / m);
    out[k].omega_rad_s = ratio * std::sqrt(sum[3] / m);
  }
  return out;
}

// The trial's scenario: the motor, its load, excitation and reference, the period, window,
// encoder (the plant's and the fit's knowledge of it) and noise.
ScenarioConfig TrialScenario(const TrialConfig& t) {
  ScenarioConfig cfg = PaperScenario();
  cfg.plant.params = t.motor.params;
  cfg.plant.load.constant_Nm = t.motor.tau_load_Nm;
  cfg.drive.core.period_s = t.period_s;
  cfg.drive.core.excitation.amplitude_V = t.motor.excitation_amplitude_V;
  cfg.drive.core.excitation.omega_ref_rad_s = t.motor.excitation_omega_ref_rad_s;
  core::PaperTrajectory& ref = cfg.drive.core.reference.paper;
  ref.step1_rad_s *= t.motor.reference_scale;
  ref.step2_rad_s *= t.motor.reference_scale;
  ref.amplitude_rad_s *= t.motor.reference_scale;
  cfg.identification_s = t.window_s;
  cfg.drive.core.fit = t.fit;
  SetEncoder(cfg, t.encoder_counts_per_rev);
  if (std::isfinite(t.snr_db)) {
    cfg.plant.noise.mode = plant::NoiseMode::kSnr;
    cfg.plant.noise.snr_db = t.snr_db;
    cfg.plant.noise.seed = t.seed;
  }
  return cfg;
}

ControlOutcome RunControl(const TrialConfig& t, ControlOn on) {
  ScenarioConfig cfg = TrialScenario(t);
  cfg.control_s = t.control_s;
  cfg.drive.core.estimator =
      on == ControlOn::kRefined ? core::Estimator::kOutputError : core::Estimator::kAlgebraic;
  if (on == ControlOn::kTruth) cfg.drive.control_params = t.motor.params;
  const ScenarioResult run = RunScenario(cfg);
  ControlOutcome out;
  out.controlled = run.control_status == core::PlausibilityStatus::kOk;
  if (!run.summary.faults.empty()) {
    const report::FaultRecord& f = run.summary.faults.front();
    out.fault = f.name + " at t = " + std::to_string(f.t_s) + " s";
  }
  out.peak_true_current_A = run.summary.peak_abs_i_control_A;
  for (std::size_t w = 0; w < out.rms_rad_s.size(); ++w) {
    const bool reached = w < run.summary.tracking.size() && run.summary.tracking[w].reached();
    out.rms_rad_s[w] =
        reached ? run.summary.tracking[w].rms_rad_s : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace

TrialResult RunIdentificationTrial(const TrialConfig& config) {
  const TrialConfig& t = config;
  ScenarioConfig cfg = TrialScenario(t);
  cfg.control_s = t.period_s;  // one control sample: this run is about identification
  cfg.record_trace = true;
  cfg.drive.core.estimator = core::Estimator::kAlgebraic;  // the trial fits (and times) itself
  const ScenarioResult run = RunScenario(cfg);

  TrialResult out;
  out.truth = t.motor.params;
  out.algebraic = run.estimate.params;
  out.peak_true_current_A = run.summary.peak_abs_i_A;

  // The window: every identification sample, with the voltage held over the period before it.
  std::vector<core::WindowSample> window;
  std::size_t first = 0;
  bool found = false;
  for (std::size_t k = 0; k < run.trace.size(); ++k) {
    const core::StepTelemetry& tel = run.trace[k].telemetry;
    if (tel.stage != core::DriveState::kIdentify) continue;
    if (!found) {
      found = true;
      first = k;
    }
    core::WindowSample s;
    s.t_s = tel.measurement.t_s;
    s.i_A = tel.measurement.i_A;
    s.omega_rad_s = tel.measurement.omega_rad_s;
    s.theta_rad = tel.measurement.theta_rad;
    s.u_V = k > 0 ? run.trace[k - 1].telemetry.u_V : core::PhaseArray{0.0, 0.0, 0.0};
    window.push_back(s);
  }
  out.samples = static_cast<int>(window.size());
  if (window.empty()) throw std::runtime_error("identification trial: no identification samples");

  const core::OutputErrorConfig& fit = cfg.drive.core.fit;
  const auto t0 = std::chrono::steady_clock::now();
  out.refined = core::FitOutputError(window, out.algebraic, fit);
  out.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (std::isfinite(t.snr_db)) {
    core::WindowNuisance truth_nuisance;
    truth_nuisance.x0 = run.trace[first].truth;
    truth_nuisance.tau_load_Nm = run.trace[first].tau_load_Nm;
    const std::vector<core::ChannelSigma> sigma =
        TrueSigma(run.trace, first, window.size(), t.snr_db);
    out.crb_sigma = core::CramerRaoSigma(window, out.truth, truth_nuisance, sigma, fit);
  }
  if (t.control_s > 0.0) {
    for (std::size_t k = 0; k < kControlRuns; ++k) {
      out.control[k] = RunControl(t, static_cast<ControlOn>(k));
    }
  }
  return out;
}

}  // namespace bldc::sim
