#include "bldc/core/control_core.hpp"

#include <algorithm>
#include <cmath>

#include "bldc/core/check.hpp"

namespace bldc::core {

Invalid ValidateControlCoreConfig(const ControlCoreConfig& c) {
  if (!(std::isfinite(c.period_s) && c.period_s > 0.0 && c.period_s <= 0.1)) {
    return Refuse("period_s", "must be in (0, 0.1], got ", c.period_s);
  }
  if (auto m = ValidateMotorLimits(c.limits); !m.empty()) return m.Within("limits");
  if (auto m = ValidateExcitation(c.excitation); !m.empty()) return m;
  if (c.excitation.amplitude_V > c.limits.phase_voltage_limit_V) {
    // The excitation is not clamped (the identifier needs the input it was given): an
    // amplitude beyond the bus limit is a configuration error, not something to clip.
    return Refuse("excitation.amplitude_V", c.excitation.amplitude_V,
                  " V exceeds limits.phase_voltage_limit_V ", c.limits.phase_voltage_limit_V, " V");
  }
  if (auto m = ValidateDamping("velocity", c.velocity.zeta, c.velocity.omega_n_rad_s); !m.empty())
    return m;
  if (auto m = ValidateDamping("current", c.current.zeta, c.current.omega_n_rad_s); !m.empty())
    return m;
  if (auto m = ValidateReference(c.reference); !m.empty()) return m;
  if (!(c.electrical.use_phase[0] || c.electrical.use_phase[1] || c.electrical.use_phase[2])) {
    return Refuse("electrical.use_phase", "at least one phase must be used");
  }
  if (!(c.electrical.min_rcond > 0.0 && c.electrical.min_rcond < 1.0)) {
    return Refuse("electrical.min_rcond", "must be in (0, 1), got ", c.electrical.min_rcond);
  }
  if (!(c.mechanical.min_time_s >= 0.0)) {
    return Refuse("mechanical.min_time_s", "must be >= 0, got ", c.mechanical.min_time_s);
  }
  if (!(std::isfinite(c.emf_advance_periods) && c.emf_advance_periods >= 0.0 &&
        c.emf_advance_periods <= 2.0)) {
    return Refuse("emf_advance_periods", "must be in [0, 2], got ", c.emf_advance_periods);
  }
  if (!(std::isfinite(c.actuation_delay_periods) && c.actuation_delay_periods >= 0.0 &&
        c.actuation_delay_periods <= ActuationPredictor::kMaxDelayPeriods)) {
    return Refuse("actuation_delay_periods", "must be in [0, ",
                  ActuationPredictor::kMaxDelayPeriods, "], got ", c.actuation_delay_periods);
  }
  if (!(std::isfinite(c.speed_pll_bandwidth_rad_s) && c.speed_pll_bandwidth_rad_s >= 0.0 &&
        c.speed_pll_bandwidth_rad_s * c.period_s <= SpeedPll::kMaxBandwidthTimesPeriod)) {
    return Refuse("speed_pll_bandwidth_rad_s", "must be in [0, ",
                  SpeedPll::kMaxBandwidthTimesPeriod / c.period_s, "] at a period of ", c.period_s,
                  " s, got ", c.speed_pll_bandwidth_rad_s);
  }
  if (c.window_capacity < 20 || c.window_capacity > 10'000'000) {
    return Refuse("window_capacity", "must be in [20, 10000000], got ", c.window_capacity);
  }
  if (!(std::isfinite(c.refine_blend_s) && c.refine_blend_s >= 0.0 && c.refine_blend_s <= 1.0)) {
    return Refuse("refine_blend_s", "must be in [0, 1], got ", c.refine_blend_s);
  }
  if (!(std::isfinite(c.bounds.max_relative_sigma) && c.bounds.max_relative_sigma > 0.0)) {
    return Refuse("bounds.max_relative_sigma", "must be finite and > 0, got ",
                  c.bounds.max_relative_sigma);
  }
  if (auto m = ValidateOutputErrorConfig(c.fit); !m.empty()) return m.Within("fit");
  if (c.solve_every < 1) return Refuse("solve_every", "must be >= 1, got ", c.solve_every);
  if (auto m = ValidateOnlineEstimatorConfig(c.online_estimator); !m.empty()) {
    return m.Within("online_estimator");
  }
  if (!(std::isfinite(c.online_max_rate_per_s) && c.online_max_rate_per_s > 0.0)) {
    return Refuse("online_max_rate_per_s", "must be > 0, got ", c.online_max_rate_per_s);
  }
  return {};
}

namespace {
// A longer silence than this re-locks the speed PLL instead of stepping it over the gap.
constexpr double kPllMaxGapPeriods = 4.0;

ControlCoreConfig WithLimits(ControlCoreConfig c) {
  const std::string config_error = ValidateControlCoreConfig(c).Message();
  BLDC_CHECK(config_error.empty(), config_error.c_str());
  c.velocity.ip_limit_A = c.limits.current_limit_A;
  c.current.voltage_limit_V = c.limits.phase_voltage_limit_V;
  c.excitation.current_limit_A = c.limits.current_limit_A;
  c.online_estimator.encoder_count_rad = c.fit.sensor.encoder_count_rad;
  return c;
}
}  // namespace

ControlCore::ControlCore(const ControlCoreConfig& config)
    : config_(WithLimits(config)),
      electrical_(config_.electrical),
      mechanical_(config_.mechanical),
      excitation_(config_.excitation),
      velocity_(config_.velocity),
      current_(config_.current),
      speed_pll_(config_.speed_pll_bandwidth_rad_s),
      predictor_(config_.actuation_delay_periods),
      current_limit_A_(config_.limits.current_limit_A),
      online_(config_.online_estimator, config_.period_s) {
  window_.reserve(static_cast<std::size_t>(config_.window_capacity));
}

void ControlCore::SetCurrentLimitFactor(double factor) noexcept {
  const double f = std::isfinite(factor) ? std::clamp(factor, 0.0, 1.0) : 0.0;
  current_limit_A_ = config_.limits.current_limit_A * f;
  velocity_.SetIpLimit(current_limit_A_);
}

void ControlCore::Stop() noexcept {
  online_.Stop();
  stage_ = DriveState::kIdle;
  stage_started_ = false;
  u_V_ = {0.0, 0.0, 0.0};
}

void ControlCore::StartIdentification(double planned_s) noexcept {
  electrical_.Reset();
  mechanical_.Reset();
  excitation_.Reset(planned_s);
  estimate_ = {};
  window_.clear();
  online_.Stop();
  blending_ = false;
  identify_samples_ = 0;
  speed_pll_locked_ = false;
  stage_ = DriveState::kIdentify;
  stage_started_ = false;
  u_V_ = {0.0, 0.0, 0.0};
}

void ControlCore::UpdateEstimate() noexcept {
  const ElectricalEstimate el = electrical_.Solve();
  const MechanicalEstimate me = mechanical_.Solve();
  estimate_.params.Rs_Ohm = el.Rs_Ohm;
  estimate_.params.L_H = el.L_H;
  estimate_.params.ep_Nm_A = el.ep_Nm_A;
  estimate_.ep_over_J = me.ep_over_J;
  estimate_.params.J_kgm2 = me.ep_over_J != 0.0 ? el.ep_Nm_A / me.ep_over_J : 0.0;
  estimate_.gram_rcond = el.gram_rcond;
  estimate_.electrical_conditioned = el.conditioned;
  estimate_.mechanical_conditioned = me.conditioned;
  estimate_.elapsed_s = electrical_.elapsed_s();
}

PlausibilityStatus ControlCore::StartControl() noexcept {
  if (stage_ == DriveState::kIdentify) UpdateEstimate();
  return StartControlWith(estimate_);
}

PlausibilityStatus ControlCore::StartControlWith(const IdentifiedParams& params) noexcept {
  const PlausibilityStatus status = CheckPlausible(params, config_.bounds, &refused_field_);
  if (status != PlausibilityStatus::kOk) return status;
  estimate_ = params;
  blending_ = false;
  velocity_.Reset();
  velocity_.SetEpOverJ(params.ep_over_J);
  hold_until_refined_ = false;
  current_.Reset();
  current_.SetParams(params.params);
  if (config_.online) {
    online_.Start(params.params, params.sigma);
    online_in_use_ = params.params;
  }
  stage_ = DriveState::kControl;
  stage_started_ = false;
  return status;
}

void ControlCore::HoldUntilRefined(bool hold) noexcept { hold_until_refined_ = hold; }

void ControlCore::ApplyRefined(const IdentifiedParams& params) noexcept {
  if (stage_ != DriveState::kControl) return;
  blend_from_ = blending_ ? blend_from_ : estimate_.params;
  estimate_ = params;
  blending_ = true;
  blend_started_ = false;
  hold_until_refined_ = false;
  if (online_.running()) online_.Rebase(params.params, params.sigma);
}

void ControlCore::FollowOnline(double dt) noexcept {
  const OnlineEstimate& est = online_.estimate();
  if (!est.plausible) return;  // held; DriveStateMachine trips on it
  const OnlineEstimatorConfig& oc = config_.online_estimator;
  const MotorParams& p0 = online_.start();
  const auto follow = [&](double& in_use, double target, double start) {
    const double goal = std::clamp(target, oc.min_ratio * start, oc.max_ratio * start);
    const double step = config_.online_max_rate_per_s * start * dt;
    in_use += std::clamp(goal - in_use, -step, step);
  };
  follow(online_in_use_.Rs_Ohm, est.params.Rs_Ohm, p0.Rs_Ohm);
  follow(online_in_use_.L_H, est.params.L_H, p0.L_H);
  follow(online_in_use_.ep_Nm_A, est.params.ep_Nm_A, p0.ep_Nm_A);
  follow(online_in_use_.J_kgm2, est.params.J_kgm2, p0.J_kgm2);
  current_.SetParams(online_in_use_);
  velocity_.SetEpOverJ(online_in_use_.ep_Nm_A / online_in_use_.J_kgm2);
}

const PhaseArray& ControlCore::Step(const Measurement& m, StepTelemetry* tel) noexcept {
  double dt = config_.period_s;
  if (!stage_started_) {
    stage_started_ = true;
    stage_origin_s_ = m.t_s;
  } else if (const double measured = m.t_s - prev_t_s_; measured > 0.0) {
    dt = measured;
  }
  prev_t_s_ = m.t_s;
  const double t = m.t_s - stage_origin_s_;
  if (config_.speed_pll_bandwidth_rad_s > 0.0) StepSpeedPll(m);
  if (tel != nullptr) {
    *tel = StepTelemetry{};
    tel->stage = stage_;
    tel->stage_time_s = t;
    tel->measurement = m;
  }
  switch (stage_) {
    case DriveState::kIdle:
      u_V_ = {0.0, 0.0, 0.0};
      break;
    case DriveState::kIdentify:
      StepIdentify(m, t, dt, tel);
      break;
    case DriveState::kControl:
      StepControl(m, t, dt, tel);
      break;
    case DriveState::kFault:
      BLDC_ABORT("ControlCore's stage is never FAULT");
  }
  predictor_.Record(u_V_);
  if (tel != nullptr) {
    tel->u_V = u_V_;
    tel->estimate = estimate_;
  }
  return u_V_;
}

void ControlCore::StepSpeedPll(const Measurement& m) noexcept {
  // The PLL runs on every sample, so that it is locked when control starts; it locks on
  // afresh (at the measured ω) after a gap of more than kPllMaxGapPeriods periods.
  const double gap_s = m.t_s - pll_prev_t_s_;
  if (speed_pll_locked_ && gap_s > 0.0 && gap_s <= kPllMaxGapPeriods * config_.period_s) {
    speed_pll_.Step(m.theta_rad, gap_s);
  } else {
    speed_pll_locked_ = true;
    speed_pll_.Reset(m.theta_rad, m.omega_rad_s);
  }
  pll_prev_t_s_ = m.t_s;
}

void ControlCore::StepIdentify(const Measurement& m, double t, double dt,
                               StepTelemetry* tel) noexcept {
  const PhaseArray e = BackEmfShapes(m.theta_rad);
  const double tau_u = TorqueCurrent(e, m.i_A);
  // The voltages held over the period that ends at this sample: as the power stage reports
  // them, else the last command (exact in lockstep, where it takes effect at once).
  const PhaseArray& u_held = m.u_applied_valid ? m.u_applied_V : u_V_;
  electrical_.Update(t, m.i_A, m.omega_rad_s, e, u_held);
  if (window_.size() < window_.capacity()) {
    window_.push_back(WindowSample{m.t_s, m.i_A, m.omega_rad_s, m.theta_rad, u_held});
  }
  mechanical_.Update(t, m.omega_rad_s, tau_u);
  if (++identify_samples_ % config_.solve_every == 0) UpdateEstimate();
  u_V_ = excitation_.Step(t, m.i_A, m.theta_rad, dt);
  if (tel != nullptr) {
    tel->tau_u_A = tau_u;
    tel->excitation_gain = excitation_.gain();
  }
}

void ControlCore::StepControl(const Measurement& m, double t, double dt,
                              StepTelemetry* tel) noexcept {
  if (blending_) {
    if (!blend_started_) {
      blend_started_ = true;
      blend_t0_s_ = t;
    }
    const double s = config_.refine_blend_s > 0.0
                         ? std::clamp((t - blend_t0_s_) / config_.refine_blend_s, 0.0, 1.0)
                         : 1.0;
    const MotorParams& to = estimate_.params;
    const MotorParams mix{blend_from_.Rs_Ohm + s * (to.Rs_Ohm - blend_from_.Rs_Ohm),
                          blend_from_.L_H + s * (to.L_H - blend_from_.L_H),
                          blend_from_.ep_Nm_A + s * (to.ep_Nm_A - blend_from_.ep_Nm_A),
                          blend_from_.J_kgm2 + s * (to.J_kgm2 - blend_from_.J_kgm2)};
    current_.SetParams(mix);
    velocity_.SetEpOverJ(mix.ep_Nm_A / mix.J_kgm2);
    if (s >= 1.0) {
      blending_ = false;
      online_in_use_ = to;
    }
  } else if (online_.running()) {
    FollowOnline(dt);
  }
  if (given_pending_) {
    given_pending_ = false;
    current_.SetParams(given_params_);
    velocity_.SetEpOverJ(given_params_.ep_Nm_A / given_params_.J_kgm2);
  }
  const PhaseArray e = BackEmfShapes(m.theta_rad);
  const double tau_u = TorqueCurrent(e, m.i_A);
  if (online_.running()) online_.Update(m, m.u_applied_valid ? m.u_applied_V : u_V_, tau_u);
  const double omega =
      config_.speed_pll_bandwidth_rad_s > 0.0 ? speed_pll_.omega_rad_s() : m.omega_rad_s;
  const ReferenceSample ref =
      hold_until_refined_ ? ReferenceSample{} : EvaluateReference(config_.reference, t);
  const VelocityLoopOutput vel = velocity_.Step(ref, omega, tau_u, dt);
  // The moment the voltage computed now starts to act: the sample itself without delay.
  double theta_act = m.theta_rad;
  double ip_act = vel.ip_A;
  PhaseArray i_act = m.i_A;
  double omega_act = omega;
  double emf_advance_periods = config_.emf_advance_periods;
  if (config_.actuation_delay_periods > 0.0) {
    const ActuationPrediction p = predictor_.Predict(current_.params(), m.i_A, m.theta_rad, omega,
                                                     vel.domega_model_rad_s2, dt);
    theta_act = p.theta_rad;
    if (config_.predict_currents) i_act = p.i_A;
    omega_act = p.omega_rad_s;
    const double limit = current_limit_A_;
    ip_act = std::clamp(vel.ip_A + p.horizon_s * vel.dip_dt_A_s, -limit, limit);
    emf_advance_periods += config_.actuation_delay_periods;
  }
  const double limit_A = current_limit_A_;  // the injections stay within the folded-back limit
  double dip_act = vel.dip_dt_A_s;
  const ExcitationRequest& req = online_.request();
  if (req.ip_dither_A > 0.0) {
    const double phase = req.dither_frequency_rad_s * t;
    ip_act = std::clamp(ip_act + req.ip_dither_A * std::sin(phase), -limit_A, limit_A);
    dip_act += req.ip_dither_A * req.dither_frequency_rad_s * std::cos(phase);
  }
  const PhaseArray shape = CurrentShapes(theta_act);
  PhaseArray i_ref{};
  PhaseArray di_ref{};
  for (std::size_t k = 0; k < 3; ++k) {
    i_ref[k] = ip_act * shape[k];
    di_ref[k] = dip_act * shape[k];  // (35): the impulses of diS/dθ are left out
  }
  if (req.zero_torque_A > 0.0) {
    const PhaseArray z = ZeroTorqueShapes(theta_act);
    const PhaseArray z_next = ZeroTorqueShapes(theta_act + omega_act * dt);
    for (std::size_t k = 0; k < 3; ++k) {
      i_ref[k] = std::clamp(i_ref[k] + req.zero_torque_A * z[k], -limit_A, limit_A);
      di_ref[k] += req.zero_torque_A * (z_next[k] - z[k]) / dt;
    }
  }
  const double advance_rad = emf_advance_periods * omega * dt;
  const PhaseArray e_emf = BackEmfShapes(m.theta_rad + advance_rad);
  const CurrentLoopOutput cur = current_.Step(i_ref, di_ref, i_act, omega_act, e_emf, dt);
  u_V_ = cur.u_V;
  if (tel != nullptr) {
    tel->online = online_.estimate();
    tel->reference = ref;
    tel->omega_control_rad_s = omega;
    tel->ip_A = vel.ip_A;
    tel->dip_dt_A_s = vel.dip_dt_A_s;
    tel->i_ref_A = i_ref;
    tel->i_control_A = i_act;
    tel->tau_u_A = tau_u;
    tel->velocity_integral_rad = vel.integral_rad;
    tel->current_integral_As = cur.integral_As;
    std::uint8_t mask = vel.saturated ? 0x8 : 0x0;
    for (std::size_t k = 0; k < 3; ++k) {
      if (cur.saturated[k]) mask = static_cast<std::uint8_t>(mask | (1u << k));
    }
    tel->saturation_mask = mask;
  }
}

}  // namespace bldc::core
