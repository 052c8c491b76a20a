#pragma once
/// The BLDC motor model (1)–(5) as a pure derivatives function, separate from any integrator
/// (the plant integrates it with CVODE; tests integrate it with whatever they like).

#include <array>

#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

/// State vector layout of the model: x = [i1, i2, i3, ω, θ].
struct MotorState {
  PhaseArray i_A{0.0, 0.0, 0.0};  ///< phase currents [A]
  double omega_rad_s = 0.0;       ///< rotor speed ω [rad/s] (electrical = mechanical here)
  double theta_rad = 0.0;         ///< rotor angle θ [rad], unwrapped
};

inline constexpr int kMotorStateSize = 5;
using MotorStateVector = std::array<double, kMotorStateSize>;

MotorStateVector ToVector(const MotorState& s) noexcept;
MotorState FromVector(const MotorStateVector& x) noexcept;

/// dx/dt of (1)–(5) for phase voltages u_V and load torque tau_load_Nm:
///   L·dik/dt = ep·ω·e(θk) − Rs·ik + uk,   J·dω/dt = −ep·Σk e(θk)·ik − τL,   dθ/dt = ω.
MotorStateVector MotorDerivatives(const MotorParams& p, const MotorStateVector& x,
                                  const PhaseArray& u_V, double tau_load_Nm) noexcept;

/// ∂f/∂x of MotorDerivatives, row-major [row][col], for implicit integrators.
using MotorJacobian = std::array<std::array<double, kMotorStateSize>, kMotorStateSize>;
MotorJacobian MotorDerivativesJacobian(const MotorParams& p, const MotorStateVector& x) noexcept;

/// Magnetic plus kinetic energy L·|i|²/2 + J·ω²/2 [J]; with the power terms below,
/// d/dt(StoredEnergy) = InputPower − CopperLoss − LoadPower exactly (the coupling is lossless).
double StoredEnergy_J(const MotorParams& p, const MotorState& s) noexcept;
double InputPower_W(const MotorState& s, const PhaseArray& u_V) noexcept;
double CopperLoss_W(const MotorParams& p, const MotorState& s) noexcept;
double LoadPower_W(const MotorState& s, double tau_load_Nm) noexcept;

}  // namespace bldc::core
