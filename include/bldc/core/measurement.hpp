#pragma once
/// What one sample of the motor's sensors says, as the drive sees it (possibly noisy).

#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

/// One sampled measurement. The sample is taken at t_s; the drive's command computed from it is
/// held (zero-order hold) over the next control period.
struct Measurement {
  double t_s = 0.0;                  ///< sample time [s] on the drive's time base
  PhaseArray i_A{0.0, 0.0, 0.0};     ///< measured phase currents [A]
  double omega_rad_s = 0.0;          ///< measured speed ω [rad/s]
  double theta_rad = 0.0;            ///< measured angle θ [rad] (encoder; noise-free by default)
};

}  // namespace bldc::core
