#include "bldc/core/actuation_predictor.hpp"

#include <algorithm>
#include <cmath>

namespace bldc::core {
namespace {

/// One piece of h seconds with the voltage u held (ω constant). e(θk) is taken at the centroid
/// of the weight exp(−(h − s)/τe) the current gives the back-EMF at s: h/2 + h²/(12·τe) to
/// first order in h/τe, exact for an e linear in time.
void Advance(const MotorParams& p, const PhaseArray& u_V, double omega_rad_s, double h_s,
             PhaseArray& i_A, double& theta_rad) noexcept {
  if (!(p.Rs_Ohm > 0.0 && p.L_H > 0.0)) {  // no model (never in control): the angle alone
    theta_rad += omega_rad_s * h_s;
    return;
  }
  const double h_over_tau = p.Rs_Ohm * h_s / p.L_H;
  const double centroid_s = h_s * (0.5 + h_over_tau / 12.0);
  const PhaseArray e = BackEmfShapes(theta_rad + omega_rad_s * centroid_s);
  const double a = std::exp(-h_over_tau);
  for (std::size_t k = 0; k < 3; ++k) {
    const double driving_V = u_V[k] + p.ep_Nm_A * omega_rad_s * e[k];
    i_A[k] = i_A[k] * a + (1.0 - a) * driving_V / p.Rs_Ohm;
  }
  theta_rad += omega_rad_s * h_s;
}

}  // namespace

ActuationPredictor::ActuationPredictor(double delay_periods) noexcept
    : delay_periods_(std::clamp(delay_periods, 0.0, kMaxDelayPeriods)),
      whole_(static_cast<std::size_t>(std::floor(delay_periods_))),
      fraction_(delay_periods_ - std::floor(delay_periods_)) {
  if (whole_ >= kHistory) {  // kMaxDelayPeriods itself: n = 8, f = 0
    whole_ = kHistory - 1;
    fraction_ = 0.0;
  }
}

void ActuationPredictor::Record(const PhaseArray& u_V) noexcept {
  newest_ = (newest_ + 1) % kHistory;
  history_[newest_] = u_V;
}

const PhaseArray& ActuationPredictor::Commanded(std::size_t age) const noexcept {
  return history_[(newest_ + kHistory - age) % kHistory];
}

ActuationPrediction ActuationPredictor::Predict(const MotorParams& p, const PhaseArray& i_A,
                                                double theta_rad, double omega_rad_s,
                                                double alpha_rad_s2, double dt_s) const noexcept {
  ActuationPrediction out{i_A, theta_rad, omega_rad_s, 0.0};
  if (delay_periods_ <= 0.0) return out;
  out.horizon_s = delay_periods_ * dt_s;
  // Age 0, the voltage commanded at the previous sample, acts over the last period before the
  // next one; the oldest still acting (age n: over the first f·Ts) comes first.
  double elapsed_s = 0.0;
  const auto piece = [&](const PhaseArray& u_V, double h_s) {
    Advance(p, u_V, omega_rad_s + alpha_rad_s2 * elapsed_s, h_s, out.i_A, out.theta_rad);
    elapsed_s += h_s;
  };
  if (fraction_ > 0.0) piece(Commanded(whole_), fraction_ * dt_s);
  for (std::size_t age = whole_; age-- > 0;) piece(Commanded(age), dt_s);
  out.omega_rad_s = omega_rad_s + alpha_rad_s2 * out.horizon_s;
  return out;
}

}  // namespace bldc::core
