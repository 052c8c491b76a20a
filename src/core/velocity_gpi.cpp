#include "bldc/core/velocity_gpi.hpp"

#include <algorithm>

namespace bldc::core {

VelocityGpi::VelocityGpi(const VelocityLoopConfig& config) noexcept
    : config_(config), gains_(GainsFromDamping(config.zeta, config.omega_n_rad_s)) {}

void VelocityGpi::Reset() noexcept { integral_rad_ = 0.0; }

VelocityLoopOutput VelocityGpi::Step(const ReferenceSample& ref, double omega_rad_s, double tau_u_A,
                                     double dt_s) noexcept {
  VelocityLoopOutput out;
  const double k1 = gains_.c1;
  const double k0 = gains_.c0;
  const double gain = 1.0 / (2.0 * ep_over_J_);  // J/(2·ep)
  const double e = omega_rad_s - ref.omega_rad_s;
  const double ip_unclamped = gain * (ref.domega_rad_s2 - k1 * e - k0 * integral_rad_);
  const double limit = config_.ip_limit_A;
  out.ip_A = std::clamp(ip_unclamped, -limit, limit);
  out.saturated = out.ip_A != ip_unclamped;

  const double domega_model = -ep_over_J_ * tau_u_A + k0 * integral_rad_;
  out.domega_model_rad_s2 = domega_model;
  if (out.saturated) {
    out.dip_dt_A_s = 0.0;
  } else {
    const double de = domega_model - ref.domega_rad_s2;
    out.dip_dt_A_s = gain * (ref.ddomega_rad_s3 - k1 * de - k0 * e);
  }
  // Integrating e lowers Ip when e > 0: freeze only when that would deepen the saturation.
  const bool winds_up = (ip_unclamped > limit && e < 0.0) || (ip_unclamped < -limit && e > 0.0);
  out.error_rad_s = e;
  out.integral_rad = integral_rad_;
  if (!winds_up) integral_rad_ += e * dt_s;
  return out;
}

}  // namespace bldc::core
