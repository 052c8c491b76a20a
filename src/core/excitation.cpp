#include "bldc/core/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace bldc::core {

IdentificationExcitation::IdentificationExcitation(const ExcitationConfig& config) noexcept
    : config_(config) {
  Reset();
}

void IdentificationExcitation::Reset(double planned_s) noexcept {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  const bool limited = config_.mode == ExcitationMode::kCurrentLimited;
  gain_ = limited ? config_.initial_gain : 1.0;
  reversal_s_ = planned_s > 0.0 && config_.reversal_fraction > 0.0
                    ? config_.reversal_fraction * planned_s
                    : kNever;
  commutation_s_ = limited && planned_s > 0.0 && config_.commutation_fraction > 0.0
                       ? config_.commutation_fraction * planned_s
                       : kNever;
  brake_s_ = std::isfinite(commutation_s_) ? 0.5 * (commutation_s_ + planned_s) : kNever;
  loop_integral_V_ = 0.0;
  theta_start_rad_ = 0.0;
  theta_max_rad_ = 0.0;
  stopped_ = false;
  commutating_ = false;
}

PhaseArray IdentificationExcitation::StepCommutated(double t_s, const PhaseArray& i_meas_A,
                                                    double theta_rad, double dt_s) noexcept {
  // The rotor has turned back once the encoder is this far behind its furthest reading: one
  // count of a 12-bit encoder (1.5 mrad), and an exact angle's 1 mrad.
  constexpr double kTurnedBack_rad = 1e-3;
  if (!commutating_) {
    commutating_ = true;
    theta_start_rad_ = theta_rad;
    theta_max_rad_ = theta_rad;
  }
  theta_max_rad_ = std::max(theta_max_rad_, theta_rad);
  const bool braking = t_s >= brake_s_;
  if (braking && theta_rad < theta_max_rad_ - kTurnedBack_rad) stopped_ = true;
  const double c_A = config_.foldback_fraction * config_.current_limit_A;
  // i* = −c·e drives forward (τ = −ep·Σ e·i > 0), +c·e brakes.
  const double ref_A = stopped_ ? 0.0 : (braking ? c_A : -c_A);
  const PhaseArray e = BackEmfShapes(theta_rad);
  const double kp_V_A = config_.current_loop_gain * config_.amplitude_V / config_.current_limit_A;
  // The integral time: a millisecond, below the proportional loop's crossover Kp/L (1.2–1.7
  // krad/s on the bench motors at the default gain), so that the integral takes up the back-EMF
  // without making the loop ring.
  constexpr double kIntegralTime_s = 1e-3;
  const double ki_V_As = kp_V_A / kIntegralTime_s;
  double e2 = 0.0, err_along_e_A = 0.0;
  PhaseArray err_A{};
  for (std::size_t k = 0; k < 3; ++k) {
    err_A[k] = ref_A * e[k] - i_meas_A[k];
    err_along_e_A += e[k] * err_A[k];
    e2 += e[k] * e[k];
  }
  err_along_e_A /= std::max(e2, 1e-6);
  const double limit_V = config_.amplitude_V;
  loop_integral_V_ =
      std::clamp(loop_integral_V_ + ki_V_As * dt_s * err_along_e_A, -limit_V, limit_V);
  PhaseArray u{};
  for (std::size_t k = 0; k < 3; ++k) {
    u[k] = std::clamp(kp_V_A * err_A[k] + loop_integral_V_ * e[k], -limit_V, limit_V);
  }
  return u;
}

PhaseArray IdentificationExcitation::Step(double t_s, const PhaseArray& i_meas_A, double theta_rad,
                                          double dt_s) noexcept {
  if (t_s >= commutation_s_) return StepCommutated(t_s, i_meas_A, theta_rad, dt_s);
  if (config_.mode == ExcitationMode::kCurrentLimited) {
    const double peak =
        std::max({std::abs(i_meas_A[0]), std::abs(i_meas_A[1]), std::abs(i_meas_A[2])});
    const double threshold = config_.foldback_fraction * config_.current_limit_A;
    if (peak > threshold) {
      gain_ *= threshold / peak;  // proportional fold-back
    } else {
      gain_ += config_.recovery_per_s * dt_s;
    }
    gain_ = std::clamp(gain_, config_.min_gain, 1.0);
  }
  const double a = gain_ * config_.amplitude_V;
  // The field's angle runs forward to the reversal and back from there: continuous voltages.
  const double field_s = t_s < reversal_s_ ? t_s : 2.0 * reversal_s_ - t_s;
  const double arg = config_.omega_ref_rad_s * field_s;
  return {a * BackEmfShape(arg - kPhaseShift_rad[0]), a * BackEmfShape(arg - kPhaseShift_rad[1]),
          a * BackEmfShape(arg - kPhaseShift_rad[2])};
}

Invalid ValidateExcitation(const ExcitationConfig& c) {
  if (!(std::isfinite(c.amplitude_V) && c.amplitude_V > 0.0)) {
    return Refuse("excitation.amplitude_V", "must be > 0, got ", c.amplitude_V);
  }
  if (!(std::isfinite(c.omega_ref_rad_s) && c.omega_ref_rad_s > 0.0)) {
    return Refuse("excitation.omega_ref_rad_s", "must be > 0, got ", c.omega_ref_rad_s);
  }
  if (!(c.current_limit_A > 0.0)) {
    return Refuse("excitation.current_limit_A", "must be > 0, got ", c.current_limit_A);
  }
  if (!(c.foldback_fraction > 0.0 && c.foldback_fraction <= 1.0)) {
    return Refuse("excitation.foldback_fraction", "must be in (0, 1], got ", c.foldback_fraction);
  }
  if (!(c.recovery_per_s >= 0.0)) {
    return Refuse("excitation.recovery_per_s", "must be >= 0, got ", c.recovery_per_s);
  }
  if (!(c.min_gain > 0.0 && c.min_gain <= 1.0)) {
    return Refuse("excitation.min_gain", "must be in (0, 1], got ", c.min_gain);
  }
  if (!(c.initial_gain >= c.min_gain && c.initial_gain <= 1.0)) {
    return Refuse("excitation.initial_gain", "must be in [min_gain, 1], got ", c.initial_gain);
  }
  if (!(c.reversal_fraction >= 0.0 && c.reversal_fraction < 1.0)) {
    return Refuse("excitation.reversal_fraction", "must be in [0, 1), got ", c.reversal_fraction);
  }
  if (!(c.commutation_fraction >= 0.0 && c.commutation_fraction < 1.0)) {
    return Refuse("excitation.commutation_fraction", "must be in [0, 1), got ",
                  c.commutation_fraction);
  }
  if (!(c.current_loop_gain > 0.0 && c.current_loop_gain <= 2.0)) {
    return Refuse("excitation.current_loop_gain", "must be in (0, 2], got ", c.current_loop_gain);
  }
  return {};
}

}  // namespace bldc::core
