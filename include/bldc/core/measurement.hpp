#pragma once
/// What one sample of the motor's sensors says, as the drive sees it (possibly noisy).

#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

/// One sampled measurement. The sample is taken at t_s; the drive's command computed from it is
/// held (zero-order hold) over the next control period.
struct Measurement {
  double t_s = 0.0;               ///< sample time [s] on the drive's time base
  PhaseArray i_A{0.0, 0.0, 0.0};  ///< measured phase currents [A]
  double omega_rad_s = 0.0;       ///< measured speed ω [rad/s]
  double theta_rad = 0.0;         ///< measured angle θ [rad] (encoder; noise-free by default)
  /// The voltages the power stage reports it applied over the period that ends at this sample
  /// [V], when it reports them (u_applied_valid). The identifier integrates these rather than
  /// the drive's own last command: over a real link the command takes effect a period late.
  bool u_applied_valid = false;
  PhaseArray u_applied_V{0.0, 0.0, 0.0};
};

}  // namespace bldc::core
