#include "bldc/replay/replay_online.hpp"

#include <cmath>
#include <stdexcept>

#include "bldc/core/measurement.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::replay {

std::string ValidateOnlineReplayConfig(const OnlineReplayConfig& c) {
  if (auto m = core::ValidateOnlineEstimatorConfig(c.estimator); !m.empty()) {
    return m.Within("online_estimator").Message();
  }
  if (!(std::isfinite(c.period_s) && c.period_s >= 0.0 && c.period_s <= 0.1)) {
    return "period_s must be in [0, 0.1] (0: from the samples), got " + std::to_string(c.period_s);
  }
  return {};
}

std::vector<OnlineRebase> RebasesOf(const std::vector<LoggedSample>& samples,
                                    const std::vector<ControlEstimate>& estimates) {
  std::vector<OnlineRebase> out;
  if (samples.empty()) return out;
  const double start_t_s = samples.front().t_s;
  for (const ControlEstimate& e : estimates) {
    // The drive publishes the estimate control starts on at the stage's first sample (refined
    // there when control waited for the fit), and each refined one as it arrives.
    if (e.sample_t_s == start_t_s ? (!e.refined || e.applied) : e.applied) {
      out.push_back({e.sample_t_s, e.estimate});
    }
  }
  return out;
}

OnlineReplayResult ReplayOnline(const std::vector<LoggedSample>& samples,
                                const std::vector<OnlineRebase>& rebases,
                                const OnlineReplayConfig& config) {
  if (const std::string msg = ValidateOnlineReplayConfig(config); !msg.empty()) {
    throw std::invalid_argument("invalid on-line replay settings: " + msg);
  }
  if (samples.empty()) throw std::invalid_argument("the control stage has no samples");
  const double period_s = config.period_s > 0.0 ? config.period_s : NominalPeriod(samples);

  core::OnlineEstimator estimator(config.estimator, period_s);
  OnlineReplayResult r;
  if (config.keep_trace) r.trace.reserve(samples.size());
  std::size_t next = 0;  // the next rebase
  const LoggedSample* previous = nullptr;
  for (const LoggedSample& s : samples) {
    for (; next < rebases.size() && rebases[next].sample_t_s <= s.t_s; ++next) {
      if (rebases[next].sample_t_s != s.t_s) continue;  // no sample at its time
      const core::IdentifiedParams& e = rebases[next].estimate;
      if (estimator.running()) {
        estimator.Rebase(e.params, e.sigma);
        ++r.rebases_applied;
      } else if (core::CheckPlausible(e, config.bounds) == core::PlausibilityStatus::kOk) {
        estimator.Start(e.params, e.sigma);
        r.started_s = s.stage_time_s;
        ++r.rebases_applied;
      }
    }
    if (estimator.running()) {
      core::Measurement m;
      m.t_s = s.t_s;
      m.i_A = s.i_A;
      m.omega_rad_s = s.omega_rad_s;
      m.theta_rad = s.theta_rad;
      m.u_applied_valid = s.u_applied_valid;
      m.u_applied_V = s.u_applied_V;
      core::PhaseArray u_held_V{0.0, 0.0, 0.0};
      if (config.voltage == VoltageSource::kApplied && s.u_applied_valid) {
        u_held_V = s.u_applied_V;
      } else if (previous != nullptr) {
        if (config.voltage == VoltageSource::kApplied) ++r.commanded_fallbacks;
        u_held_V = previous->u_V;
      }
      const double tau_u_A = core::TorqueCurrent(core::BackEmfShapes(s.theta_rad), s.i_A);
      estimator.Update(m, u_held_V, tau_u_A);
      ++r.samples_used;
      if (config.keep_trace) r.trace.push_back({s.t_s, s.stage_time_s, estimator.estimate()});
    }
    previous = &s;
  }
  r.estimate = estimator.estimate();
  return r;
}

}  // namespace bldc::replay
