#include "bldc/replay/replay_identification.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "bldc/core/refiner.hpp"

namespace bldc::replay {

std::string ValidateReplayConfig(const ReplayConfig& c) {
  core::ControlCoreConfig core;
  core.electrical = c.electrical;
  core.mechanical = c.mechanical;
  core.fit = c.fit;
  if (auto m = core::ValidateControlCoreConfig(core); !m.empty()) return m.Message();
  if (!(std::isfinite(c.window_s) && c.window_s >= 0.0)) {
    return "window_s must be >= 0 (0: the whole stage), got " + std::to_string(c.window_s);
  }
  return {};
}

namespace {
// Half a period of slack on the window: stage times are sums of sample steps.
bool InWindow(double stage_time_s, double window_s, double period_s) {
  return window_s == 0.0 || stage_time_s <= window_s + 0.5 * period_s;
}
}  // namespace

double NominalPeriod(const std::vector<LoggedSample>& s) {
  if (s.size() < 2) return 1e-4;
  std::vector<double> dt;
  dt.reserve(s.size() - 1);
  for (std::size_t n = 1; n < s.size(); ++n) dt.push_back(s[n].t_s - s[n - 1].t_s);
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const double p = dt[dt.size() / 2];
  return p > 0.0 && p <= 0.1 ? p : 1e-4;
}

ReplayResult ReplayIdentification(const std::vector<LoggedSample>& samples,
                                  const ReplayConfig& config) {
  if (const std::string msg = ValidateReplayConfig(config); !msg.empty()) {
    throw std::invalid_argument("invalid replay settings: " + msg);
  }
  if (samples.empty()) throw std::invalid_argument("the identification stage has no samples");
  const double period_s = NominalPeriod(samples);
  const double logged_s = samples.back().stage_time_s;
  if (config.window_s > logged_s + 0.5 * period_s) {
    throw std::invalid_argument(fmt::format(
        "a window of {:.3f} ms is longer than the logged identification stage ({:.3f} ms)",
        config.window_s * 1e3, logged_s * 1e3));
  }

  core::ControlCoreConfig cc;
  cc.period_s = period_s;
  cc.electrical = config.electrical;
  cc.mechanical = config.mechanical;
  core::ControlCore drive(cc);
  drive.StartIdentification();

  ReplayResult r;
  if (config.keep_trace) r.trace.reserve(samples.size());
  const LoggedSample* previous = nullptr;
  for (const LoggedSample& s : samples) {
    if (!InWindow(s.stage_time_s, config.window_s, period_s)) break;
    core::Measurement m;
    m.t_s = s.t_s;
    m.i_A = s.i_A;
    m.omega_rad_s = s.omega_rad_s;
    m.theta_rad = s.theta_rad;
    // Always hand ControlCore the voltage explicitly: its own excitation output (what it falls
    // back to otherwise) need not be what the live drive commanded.
    m.u_applied_valid = true;
    if (config.voltage == VoltageSource::kApplied && s.u_applied_valid) {
      m.u_applied_V = s.u_applied_V;
    } else {
      if (config.voltage == VoltageSource::kApplied && previous != nullptr) {
        ++r.commanded_fallbacks;  // the first sample's voltage is not used
      }
      m.u_applied_V = previous != nullptr ? previous->u_V : core::PhaseArray{0.0, 0.0, 0.0};
    }
    drive.Step(m);
    ++r.samples_used;
    r.last_stage_time_s = s.stage_time_s;
    if (config.keep_trace) r.trace.push_back({s.stage_time_s, drive.estimate()});
    previous = &s;
  }
  r.estimate = drive.estimate();
  if (config.estimator == core::Estimator::kOutputError &&
      core::CheckPlausible(r.estimate, cc.bounds) == core::PlausibilityStatus::kOk) {
    // The drive's refinement, run here on the replayed window.
    core::InlineRefiner refiner(config.fit);
    core::RefineOutcome outcome;
    refiner.Submit(drive.window(), r.estimate.params);
    if (refiner.TryTake(outcome) && outcome.fit.status != core::FitStatus::kFailed) {
      r.algebraic = r.estimate.params;
      r.estimate = core::RefinedEstimate(r.estimate, outcome);
    }
  }
  return r;
}

}  // namespace bldc::replay
