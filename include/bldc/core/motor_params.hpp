#pragma once
/// Parameters and limits of the trapezoidal BLDC motor of the paper (section II and V).

#include <string>

#include "bldc/core/invalid.hpp"

namespace bldc::core {

/// The four lumped parameters the algebraic method identifies.
struct MotorParams {
  double Rs_Ohm = 0.7;      ///< stator phase resistance RS [Ω]
  double L_H = 2.87e-3;     ///< lumped inductance LS + M [H]
  double ep_Nm_A = 0.5128;  ///< back-EMF / torque constant ep [N·m/A] = [V·s/rad]
  double J_kgm2 = 2.0e-4;   ///< rotor + load inertia J [kg·m²]
};

/// Ratings a drive protects; the paper gives 200 V peak voltage and 10 A peak current.
struct MotorLimits {
  double phase_voltage_limit_V = 200.0;  ///< |uk| is clamped to this (bus limit)
  double current_limit_A = 10.0;         ///< |Ip| and |ik*| are clamped to this
};

/// The paper's motor (section V): Rs = 0.7 Ω, L + M = 2.72 + 0.15 mH, ep = 0.5128 N·m/A,
/// J = 2e-4 kg·m².
inline MotorParams PaperMotor() noexcept { return MotorParams{}; }

/// Valid (empty) when every parameter is finite and strictly positive, otherwise the first bad
/// field and its value. For start-up validation (may allocate).
Invalid ValidateMotorParams(const MotorParams& p);

/// As ValidateMotorParams, for the limits.
Invalid ValidateMotorLimits(const MotorLimits& l);

}  // namespace bldc::core
