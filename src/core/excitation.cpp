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
  gain_ = config_.mode == ExcitationMode::kCurrentLimited ? config_.initial_gain : 1.0;
  reversal_s_ = planned_s > 0.0 && config_.reversal_fraction > 0.0
                    ? config_.reversal_fraction * planned_s
                    : std::numeric_limits<double>::infinity();
}

PhaseArray IdentificationExcitation::Step(double t_s, const PhaseArray& i_meas_A,
                                          double dt_s) noexcept {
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
  return {};
}

}  // namespace bldc::core
