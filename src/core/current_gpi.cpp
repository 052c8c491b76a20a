#include "bldc/core/current_gpi.hpp"

#include <algorithm>

namespace bldc::core {

CurrentGpi::CurrentGpi(const CurrentLoopConfig& config) noexcept
    : config_(config), gains_(GainsFromDamping(config.zeta, config.omega_n_rad_s)) {}

void CurrentGpi::Reset() noexcept { integral_As_ = {0.0, 0.0, 0.0}; }

CurrentLoopOutput CurrentGpi::Step(const PhaseArray& i_ref_A, const PhaseArray& di_ref_A_s,
                                   const PhaseArray& i_meas_A, double omega_rad_s,
                                   const PhaseArray& e_emf, double dt_s) noexcept {
  CurrentLoopOutput out;
  const double l1 = gains_.c1;
  const double l0 = gains_.c0;
  const double L = estimate_.L_H;
  const double limit = config_.voltage_limit_V;
  for (std::size_t k = 0; k < 3; ++k) {
    const double err = i_meas_A[k] - i_ref_A[k];
    const double u_unclamped = L * di_ref_A_s[k] - estimate_.ep_Nm_A * omega_rad_s * e_emf[k] +
                               estimate_.Rs_Ohm * i_meas_A[k] -
                               L * (l1 * err + l0 * integral_As_[k]);
    out.u_V[k] = std::clamp(u_unclamped, -limit, limit);
    out.saturated[k] = out.u_V[k] != u_unclamped;
    out.error_A[k] = err;
    out.integral_As[k] = integral_As_[k];
    // uk falls as the integral grows: freeze only when integrating would deepen saturation.
    const bool winds_up = (u_unclamped > limit && err < 0.0) || (u_unclamped < -limit && err > 0.0);
    if (!winds_up) integral_As_[k] += err * dt_s;
  }
  return out;
}

}  // namespace bldc::core
