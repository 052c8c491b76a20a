#pragma once
/// Trapezoidal back-EMF shape e(θ) and 120° current shape iS(θ) of the paper, in phase
/// (abc) variables. Pure functions, noexcept, no allocation: safe on the real-time path.

#include <array>
#include <numbers>

namespace bldc::core {

/// Three values, one per phase (index 0 = phase 1 of the paper).
using PhaseArray = std::array<double, 3>;

/// Phase shift of phase k (k = 0, 1, 2): θk = θ − k·2π/3 (paper, eqs. (1)–(3) and (25)).
inline constexpr std::array<double, 3> kPhaseShift_rad = {0.0, 2.0 * std::numbers::pi / 3.0,
                                                          4.0 * std::numbers::pi / 3.0};

/// Wraps an angle into [−π/6, 11π/6), the interval on which the paper defines e and iS.
double WrapToProfileInterval(double theta_rad) noexcept;

/// Trapezoidal back-EMF shape e(θ) of section II, dimensionless in [−1, 1], period 2π:
/// 6θ/π on [−π/6, π/6]; 1 on [π/6, 5π/6]; −6(θ−π)/π on [5π/6, 7π/6]; −1 on [7π/6, 11π/6].
double BackEmfShape(double theta_rad) noexcept;

/// Derivative de/dθ of the trapezoid (one-sided at the corners: the left slope is returned at
/// a corner only for the interval ends listed first above). Used by the plant's Jacobian.
double BackEmfShapeSlope(double theta_rad) noexcept;

/// 120° current shape iS(θ) of (26), as NOTES.md fixes its signs: 0 on [−π/6, π/6], −1 on
/// (π/6, 5π/6), 0 on [5π/6, 7π/6], +1 on (7π/6, 11π/6). With it Σk e(θk)·iS(θk) = −2 for every
/// θ, so the torque τ = −ep·Σ e·i = 2·ep·Ip, eq. (28).
double CurrentShape(double theta_rad) noexcept;

/// e(θk) for the three phases.
PhaseArray BackEmfShapes(double theta_rad) noexcept;

/// iS(θk) for the three phases.
PhaseArray CurrentShapes(double theta_rad) noexcept;

/// τu = Σk e(θk)·ik of (19) [A]; the electromagnetic torque is τ = −ep·τu [N·m].
double TorqueCurrent(const PhaseArray& e, const PhaseArray& i_A) noexcept;

}  // namespace bldc::core
