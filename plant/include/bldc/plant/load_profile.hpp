#pragma once
/// Load torque τL of (4) seen by the plant: an active torque (a constant plus steps) and
/// friction.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace bldc::plant {

/// One load step: from t_s on, τL increases by tau_Nm (a negative tau_Nm decreases it).
struct LoadStep {
  double t_s = 0.0;     ///< step time [s] on the plant's time base
  double tau_Nm = 0.0;  ///< step height [N·m], added to τL for t ≥ t_s
};

/// Friction of the rotor and its bench, a torque opposing ω [N·m]:
///   τf(ω) = [τc + (τs − τc)·exp(−(ω/ωs)²)]·tanh(ω/ωε) + b·ω
/// Coulomb friction τc with stiction τs ≥ τc falling off over the Stribeck speed ωs, and
/// viscous friction b. The sign(ω) of the dry parts is regularised by tanh(ω/ωε): the
/// right-hand side stays smooth (no event inside an integration step, an analytic Jacobian),
/// so CVODE's error control and Newton iteration see no discontinuity. The price: below the
/// breakaway torque a rotor does not stick exactly, it creeps at |ω| ≈ ωε·atanh(τa/τs)
/// (0.0055 rad/s for τa = τs/2 at the default ωε), and the dry friction is a stiff term of
/// slope τs/ωε (an explicit integrator takes more steps when τs/(ωε·J) exceeds ~1/period).
/// All zero (the default): no friction, and τf is not evaluated at all.
struct FrictionModel {
  double coulomb_Nm = 0.0;        ///< τc ≥ 0 [N·m]
  double stiction_Nm = 0.0;       ///< τs ≥ τc: the breakaway torque [N·m]
  double stribeck_rad_s = 1.0;    ///< ωs > 0 [rad/s]
  double viscous_Nm_s = 0.0;      ///< b ≥ 0 [N·m·s/rad]
  double smoothing_rad_s = 0.01;  ///< ωε > 0 [rad/s]

  bool enabled() const noexcept {
    return coulomb_Nm > 0.0 || stiction_Nm > 0.0 || viscous_Nm_s > 0.0;
  }
  /// τf(ω) [N·m]. Allocation-free.
  double Torque_Nm(double omega_rad_s) const noexcept;
  /// dτf/dω [N·m·s/rad], for the Jacobian.
  double Slope_Nm_s(double omega_rad_s) const noexcept;
};

/// When the active torque (constant_Nm and the steps) acts.
enum class LoadActive : std::uint8_t {
  /// Only while the bridge is closed (MotorPlant::SetBridgeEnabled(true)): a bench's load
  /// machine that loads the motor under test while it is driven, so an idle rotor at rest
  /// stays at rest. The paper's experiment drives the motor from its first period on, so it
  /// sees the paper's constant torque throughout.
  kWhileDriven = 0,
  /// Always, as in the paper's equation (4): a rotor left idle is spun by it.
  kAlways = 1,
};

/// τL(t, ω) = active(t) + τf(ω) [N·m]; positive τL opposes positive ω
/// (J·dω/dt = −ep·τu − τL, eq. (4)), with
///   active(t) = constant_Nm + Σ{steps with t_s ≤ t} tau_Nm  (zero while not driven, kWhileDriven).
///
/// How MotorPlant applies it: the active torque is held constant on each integration segment,
/// and a period that contains step times is split at them (integrate to the step, Reinit, go
/// on), so a step acts at its exact time, not at the next period boundary. A step within 1e-9
/// of a period of a boundary is taken at that boundary (below the time base's round-off). The
/// friction is part of the right-hand side (MotorOde), a function of the state.
struct LoadProfile {
  double constant_Nm = 0.0;     ///< active torque present from the start [N·m]
  std::vector<LoadStep> steps;  ///< sorted by t_s (non-decreasing), see ValidateLoadProfile
  LoadActive active = LoadActive::kWhileDriven;
  FrictionModel friction{};

  /// The active torque at t_s [N·m] (whether it acts is `active`'s question). O(number of
  /// steps), no allocation: safe on the real-time path.
  double TorqueAt(double t_s) const noexcept;
  /// Time of the first step strictly after t_s, +∞ if there is none.
  double NextStepAfter(double t_s) const noexcept;
};

/// "driven" → kWhileDriven, "always" → kAlways, else nullopt.
std::optional<LoadActive> ParseLoadActive(std::string_view name) noexcept;

/// Empty string if constant_Nm and every step are finite, the step times non-decreasing and
/// the friction's fields in their ranges (above); otherwise a message naming the first bad
/// field and value.
std::string ValidateLoadProfile(const LoadProfile& load);

}  // namespace bldc::plant
