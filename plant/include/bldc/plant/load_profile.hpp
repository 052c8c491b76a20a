#pragma once
/// Load torque τL(t) of (4) seen by the plant: a constant plus steps.

#include <limits>
#include <string>
#include <vector>

namespace bldc::plant {

/// One load step: from t_s on, τL increases by tau_Nm (a negative tau_Nm decreases it).
struct LoadStep {
  double t_s = 0.0;     ///< step time [s] on the plant's time base
  double tau_Nm = 0.0;  ///< step height [N·m], added to τL for t ≥ t_s
};

/// τL(t) = constant_Nm + Σ{steps with t_s ≤ t} tau_Nm  [N·m]; positive τL opposes positive ω
/// (J·dω/dt = −ep·τu − τL, eq. (4)).
///
/// How MotorPlant applies it: the torque is held constant on each integration segment, and
/// a period that contains step times is split at them (integrate to the step, Reinit, go on),
/// so a step acts at its exact time, not at the next period boundary. A step within 1e-9 of a
/// period of a boundary is taken at that boundary (below the time base's round-off).
struct LoadProfile {
  double constant_Nm = 0.0;     ///< torque present from the start [N·m]
  std::vector<LoadStep> steps;  ///< sorted by t_s (non-decreasing), see ValidateLoadProfile

  /// τL at t_s [N·m]. O(number of steps), no allocation: safe on the real-time path.
  double TorqueAt(double t_s) const noexcept;
  /// Time of the first step strictly after t_s, +∞ if there is none.
  double NextStepAfter(double t_s) const noexcept;
};

/// Empty string if constant_Nm and every step are finite and the step times are
/// non-decreasing; otherwise a message naming the first bad field and value.
std::string ValidateLoadProfile(const LoadProfile& load);

}  // namespace bldc::plant
