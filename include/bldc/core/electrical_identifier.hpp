#pragma once
/// Algebraic on-line identifier of the electrical parameters, equations (8)–(18).

#include <Eigen/Core>
#include <array>

#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

struct ElectricalIdentifierConfig {
  /// Phases whose equation (1)–(3) enters the least squares. The paper uses phase 1 only;
  /// stacking all three phases (same γ, three times the data) lowers the noise variance.
  std::array<bool, 3> use_phase{true, false, false};
  /// The Gram matrix counts as well conditioned when the reciprocal condition number of its
  /// Jacobi-scaled form (unit diagonal) exceeds this.
  double min_rcond = 1e-9;
};

/// The estimate γ̂ = [L, Rs, ep] of (18) and whether it can be trusted yet.
struct ElectricalEstimate {
  double L_H = 0.0;
  double Rs_Ohm = 0.0;
  double ep_Nm_A = 0.0;
  double gram_rcond = 0.0;   ///< reciprocal condition number of the scaled Gram matrix
  bool conditioned = false;  ///< gram_rcond > min_rcond and the solve gave finite values
};

/// Implements, for each enabled phase k, the regression of (9)–(11) obtained by multiplying
/// (1) by t and integrating on [0, t] (integration by parts removes ik(0)):
///   L·(t·ik − ∫ik) + Rs·∫t·ik − ep·∫t·ω·e(θk) = ∫t·uk,
///   p = [t·ik − ∫ik, ∫t·ik, −∫t·ω·e(θk)],  q = ∫t·uk,
/// and the least-squares solution (17)–(18): γ̂(t) = (∫₀ᵗ pᵀp)⁻¹ ∫₀ᵗ pᵀq.
/// Every integral is a running sum updated once per sample: trapezoidal rule for the measured
/// signals, exact integration of the zero-order-held voltage. O(1) work, no allocation.
/// Single-threaded: the control thread owns it.
class ElectricalIdentifier {
 public:
  explicit ElectricalIdentifier(const ElectricalIdentifierConfig& config = {}) noexcept;

  /// Forgets all data; the next Update() defines t = 0.
  void Reset() noexcept;

  /// Adds one sample. t_s: time since identification start (the first call after Reset() must
  /// be the origin and its value is taken as t = 0 whatever it is); i_A, omega_rad_s: measured;
  /// e: e(θk) at the measured angle; u_held_V: the voltages held since the previous sample
  /// (ignored on the first call). Samples with t_s not after the previous one are ignored.
  void Update(double t_s, const PhaseArray& i_A, double omega_rad_s, const PhaseArray& e,
              const PhaseArray& u_held_V) noexcept;

  /// Solves (18) with the data so far. No allocation (fixed-size Eigen).
  ElectricalEstimate Solve() const noexcept;

  int samples() const noexcept { return samples_; }
  double elapsed_s() const noexcept { return t_prev_s_; }

 private:
  struct PhaseSums {
    double int_i = 0.0;     // ∫ik
    double int_t_i = 0.0;   // ∫t·ik
    double int_t_we = 0.0;  // ∫t·ω·e(θk)
    double int_t_u = 0.0;   // ∫t·uk
    double prev_i = 0.0, prev_we = 0.0;
    Eigen::Vector3d prev_p = Eigen::Vector3d::Zero();
    double prev_q = 0.0;
  };

  ElectricalIdentifierConfig config_;
  std::array<PhaseSums, 3> phase_{};
  Eigen::Matrix3d gram_ = Eigen::Matrix3d::Zero();  // ∫pᵀp summed over enabled phases
  Eigen::Vector3d rhs_ = Eigen::Vector3d::Zero();   // ∫pᵀq summed over enabled phases
  double t0_s_ = 0.0;
  double t_prev_s_ = 0.0;
  int samples_ = 0;
};

}  // namespace bldc::core
