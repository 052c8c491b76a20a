#include "bldc/core/speed_pll.hpp"

#include <cmath>
#include <numbers>

namespace bldc::core {

void SpeedPll::Reset(double theta_rad, double omega_rad_s) noexcept {
  theta_hat_rad_ = theta_rad;
  omega_hat_rad_s_ = omega_rad_s;
  omega_out_rad_s_ = omega_rad_s;
}

double SpeedPll::Step(double theta_rad, double dt_s) noexcept {
  const double kp = 2.0 * kZeta * bandwidth_rad_s_;
  const double ki = bandwidth_rad_s_ * bandwidth_rad_s_;
  theta_hat_rad_ += dt_s * omega_hat_rad_s_;
  const double err = std::remainder(theta_rad - theta_hat_rad_, 2.0 * std::numbers::pi);
  // Keep θ̂ on the measurement's branch, so that it never grows without bound.
  theta_hat_rad_ = theta_rad - err + dt_s * kp * err;
  omega_hat_rad_s_ += dt_s * ki * err;
  omega_out_rad_s_ = omega_hat_rad_s_ + kp * err;
  return omega_out_rad_s_;
}

}  // namespace bldc::core
