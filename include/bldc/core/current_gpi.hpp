#pragma once
/// Inner per-phase GPI current loops, equations (33)–(36), computing the phase voltages.

#include <array>

#include "bldc/core/gpi_gains.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

struct CurrentLoopConfig {
  double zeta = 4.0;
  double omega_n_rad_s = 300.0;
  double voltage_limit_V = 200.0;  ///< |uk| clamp (bus limit); integrators stop winding up
};

struct CurrentLoopOutput {
  PhaseArray u_V{0.0, 0.0, 0.0};          ///< phase voltages to hold, clamped
  PhaseArray error_A{0.0, 0.0, 0.0};      ///< ik − ik*
  PhaseArray integral_As{0.0, 0.0, 0.0};  ///< ∫(ik − ik*) (the GPI integrator states)
  std::array<bool, 3> saturated{false, false, false};
};

/// For each phase k, with the estimated L̂ = L̂s + M̂, R̂s, êp (certainty equivalence):
///   uk = L̂·dik*/dt − êp·ω·e(θk) + R̂s·ik − L̂·(l1·(ik − ik*) + l0·∫(ik − ik*))   (36),
/// which with exact parameters leaves the error dynamics s² + l1·s + l0 (37). dik*/dt is the
/// feed-forward (35), dIp/dt·iS(θk), supplied by the caller. Anti-windup per phase.
/// Single-threaded, noexcept, no allocation.
class CurrentGpi {
 public:
  explicit CurrentGpi(const CurrentLoopConfig& config = {}) noexcept;
  void Reset() noexcept;
  /// Estimated Rs, L, ep used for the cancellation (values as identified).
  void SetParams(const MotorParams& estimate) noexcept { estimate_ = estimate; }
  /// The estimate in use (during a blend: the mix of this step).
  const MotorParams& params() const noexcept { return estimate_; }
  /// i_ref_A, di_ref_A_s: references and their feed-forward derivative; i_meas_A, omega_rad_s:
  /// measured; e_emf: e(θk) at the angle the back-EMF should be cancelled at; dt_s: period.
  CurrentLoopOutput Step(const PhaseArray& i_ref_A, const PhaseArray& di_ref_A_s,
                         const PhaseArray& i_meas_A, double omega_rad_s, const PhaseArray& e_emf,
                         double dt_s) noexcept;
  const GpiGains& gains() const noexcept { return gains_; }

 private:
  CurrentLoopConfig config_;
  GpiGains gains_;
  MotorParams estimate_{};
  PhaseArray integral_As_{0.0, 0.0, 0.0};
};

}  // namespace bldc::core
