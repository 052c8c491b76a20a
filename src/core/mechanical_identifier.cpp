#include "bldc/core/mechanical_identifier.hpp"

#include <cmath>

namespace bldc::core {

MechanicalIdentifier::MechanicalIdentifier(const MechanicalIdentifierConfig& config) noexcept
    : config_(config) {}

void MechanicalIdentifier::Reset() noexcept { *this = MechanicalIdentifier(config_); }

void MechanicalIdentifier::Update(double t_abs_s, double omega_rad_s, double tau_u_A) noexcept {
  if (samples_ == 0) {
    t0_s_ = t_abs_s;
    prev_w_ = omega_rad_s;
    prev_tau_ = tau_u_A;
    samples_ = 1;
    return;
  }
  const double t = t_abs_s - t0_s_;
  const double tp = t_prev_s_;
  const double dt = t - tp;
  if (!(dt > 0.0)) return;
  const double h = 0.5 * dt;
  const double w = omega_rad_s;
  const double tau = tau_u_A;

  const double int_w_prev = int_w_;
  int_w_ += h * (prev_w_ + w);
  int2_w_ += h * (int_w_prev + int_w_);
  int_t_w_ += h * (tp * prev_w_ + t * w);

  const double int_t_tau_prev = int_t_tau_;
  int_t_tau_ += h * (tp * prev_tau_ + t * tau);
  int2_t_tau_ += h * (int_t_tau_prev + int_t_tau_);
  int_t2_tau_ += h * (tp * tp * prev_tau_ + t * t * tau);

  const double n = -2.0 * int2_w_ + 4.0 * int_t_w_ - t * t * w;
  const double d = int_t2_tau_ - 2.0 * int2_t_tau_;
  sum_nd_ += h * (prev_n_ * prev_d_ + n * d);
  sum_dd_ += h * (prev_d_ * prev_d_ + d * d);

  prev_n_ = n;
  prev_d_ = d;
  prev_w_ = w;
  prev_tau_ = tau;
  t_prev_s_ = t;
  ++samples_;
}

MechanicalEstimate MechanicalIdentifier::Solve() const noexcept {
  MechanicalEstimate out;
  out.denominator = sum_dd_;
  if (!(sum_dd_ > 0.0)) return out;
  out.ep_over_J = sum_nd_ / sum_dd_;
  out.conditioned = std::isfinite(out.ep_over_J) && t_prev_s_ >= config_.min_time_s;
  return out;
}

}  // namespace bldc::core
