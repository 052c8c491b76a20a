#pragma once
/// One drive sample as a log holds it, free of LCM types.

#include <cstdint>
#include <vector>

#include "bldc/core/phase_profiles.hpp"

namespace bldc::replay {

/// What the estimators need of one logged sample (fields of bldc_lcm::drive_samples_t).
struct LoggedSample {
  double t_s = 0.0;                     ///< sample time on the driver's time base [s]
  double stage_time_s = 0.0;            ///< time since the stage's first sample [s]
  core::PhaseArray i_A{0.0, 0.0, 0.0};  ///< measured phase currents [A]
  double omega_rad_s = 0.0;             ///< measured speed [rad/s]
  double theta_rad = 0.0;               ///< measured angle [rad]
  core::PhaseArray u_V{0.0, 0.0, 0.0};  ///< voltages commanded for the following period [V]
  /// Voltages the power stage reports it applied over the period ending at this sample [V].
  core::PhaseArray u_applied_V{0.0, 0.0, 0.0};
  bool u_applied_valid = false;
};

/// The control period the samples were taken at: their median step, if in (0, 0.1] s, else
/// 100 µs (fewer than two samples) [s].
double NominalPeriod(const std::vector<LoggedSample>& samples);

}  // namespace bldc::replay
