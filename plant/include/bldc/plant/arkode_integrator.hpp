#pragma once
/// RAII owner of a SUNDIALS ARKODE ERKStep integrator (explicit adaptive Runge–Kutta) for a
/// small non-stiff ODE system dx/dt = f(t, x): the same role as CvodeIntegrator, behind the
/// same OdeSystem, an order of magnitude cheaper for a restart every control period (more in
/// ErkOptions::fixed_step).

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "bldc/plant/cvode_integrator.hpp"
#include "bldc/plant/status.hpp"

namespace bldc::plant {

/// The embedded explicit Runge–Kutta pair ERKStep uses.
enum class ErkMethod : std::uint8_t {
  kDormandPrince45 = 0,  ///< ARKODE_DORMAND_PRINCE_7_4_5: 7 stages, order 5 (embedded 4)
  kCashKarp45 = 1,       ///< ARKODE_CASH_KARP_6_4_5: 6 stages, order 5 (ERKStep's order-5 default)
  kZonneveld34 = 2,      ///< ARKODE_ZONNEVELD_5_3_4: 5 stages, order 4 (ERKStep's default)
};

/// Rarely changed knobs of the explicit integrator.
struct ErkOptions {
  /// Cash–Karp by default: on the motor plant at 100 µs it needs fewer steps than
  /// Dormand–Prince (1.03 against 1.10 per period at rtol 1e-7) at a third of the error.
  ErkMethod method = ErkMethod::kCashKarp45;
  long max_steps_per_call = 20000;  ///< step budget of one AdvanceTo (kTooMuchWork beyond)
  /// First step after construction; 0 = ARKODE estimates it (conservatively: the motor plant's
  /// first 100 µs period then takes ~10 steps instead of 1).
  double initial_step_s = 0.0;
  /// Upper bound of the internal step [s]; 0 = none.
  double max_step_s = 0.0;
  /// After a Reinit, restart the step-size controller at the step it proposed last
  /// (ERKStepGetCurrentStep → ERKStepSetInitStep) instead of letting ERKStepReset carry its
  /// error history across the input jump. Measured on the motor plant at 100 µs, rtol 1e-7,
  /// Dormand–Prince: 1.10 instead of 1.36 steps per period. An input jump that needs a smaller
  /// step costs an error-test failure.
  bool reuse_step_across_reinit = true;
  /// Equal steps over each AdvanceTo interval, as few as max_step_s allows (one if it is 0),
  /// the last ending exactly at the target (ERKStepSetFixedStep with ARK_ONE_STEP): no error
  /// estimate, step-size controller, stop time or interpolation. For a caller that bounds the
  /// step by the system's time constants itself (MotorPlant); the tolerances then only weigh
  /// ARKODE's unused error norm.
  bool fixed_step = false;
};

/// ARKODE ERKStep for an OdeSystem that must outlive the integrator; OdeSystem::Jacobian is
/// never called (Counters().jac_evals stays 0). Owns the SUNContext, the serial N_Vector and
/// the ERKStep memory, and frees them in its destructor.
///
/// For non-stiff systems only: an explicit method's step is bounded by stability
/// (|h·λ| ≲ 3 for the fifth-order pairs), so a stiff system exhausts max_steps_per_call and
/// AdvanceTo returns kTooMuchWork; use CvodeIntegrator then.
///
/// Threading: one thread at a time. AdvanceTo, Reinit and the getters are noexcept and do not
/// allocate (ARKODE's work space is allocated at construction; Reinit is ERKStepReset, which
/// keeps it); ARKODE's error messages are captured, not printed.
///
/// A one-step method has no multistep history, but ERKStep keeps f at the last step's end and
/// the step controller's state: after an input jump call Reinit from the reached state, as
/// with CvodeIntegrator.
///
/// Movable (the ARKODE state lives on the heap, so its callback pointer stays valid); using a
/// moved-from integrator is a bug and aborts.
class ArkodeErkIntegrator {
 public:
  /// Sets up ERKStep for `system` from x0 at t0_s. Error control as CVODE's: state k is kept
  /// to about rtol·|x_k| + atol[k] per step.
  /// Throws std::invalid_argument if x0.size() != system.Size(), or tolerances/options are
  /// out of range (message names the field and value); std::runtime_error naming the failing
  /// SUNDIALS call and its flag name (ERKStepGetReturnFlagName) if SUNDIALS set-up fails.
  ArkodeErkIntegrator(OdeSystem& system, std::span<const double> x0, const Tolerances& tolerances,
                      double t0_s = 0.0, const ErkOptions& options = {});
  ~ArkodeErkIntegrator();
  ArkodeErkIntegrator(const ArkodeErkIntegrator&) = delete;
  ArkodeErkIntegrator& operator=(const ArkodeErkIntegrator&) = delete;
  ArkodeErkIntegrator(ArkodeErkIntegrator&&) noexcept;
  ArkodeErkIntegrator& operator=(ArkodeErkIntegrator&&) noexcept;

  /// Integrates to exactly t_s (ARKODE stop time: no step passes t_s; with
  /// ErkOptions::fixed_step, one step of t_s − Time_s()). A t_s within round-off
  /// of Time_s() is a no-op returning kOk. Returns kInvalidTime if t_s < Time_s() or is not
  /// finite; a 2x code if ARKODE fails (ARK_TOO_MUCH_WORK → kTooMuchWork, ARK_TOO_MUCH_ACC →
  /// kTooMuchAccuracy, ARK_ERR_FAILURE → kErrorTestFailure, RHS failures → kRhsFailure), with
  /// State() / Time_s() at the last point ARKODE reached.
  Status AdvanceTo(double t_s) noexcept;

  /// Restarts the method at (t_s, x) (ERKStepReset): an input may change here. Returns
  /// kInvalidInput if x has the wrong size or a non-finite entry, kInvalidTime if t_s is not
  /// finite; the integrator is unchanged then.
  Status Reinit(double t_s, std::span<const double> x) noexcept;

  /// Current state x(Time_s()); a view into the integrator's vector, valid until the next
  /// AdvanceTo / Reinit.
  std::span<const double> State() const noexcept;
  /// Time [s] of State().
  double Time_s() const noexcept;
  /// Number of states n.
  int Size() const noexcept;

  /// Work since construction (steps = accepted steps; jac_evals always 0).
  IntegratorCounters Counters() const noexcept;
  /// Raw ARKODE flag of the last failed call, ARK_SUCCESS (0) if none failed yet.
  int LastFlag() const noexcept;
  /// ARKODE's message for the last failure, empty if none (diagnostics; may allocate).
  std::string LastErrorMessage() const;

  /// ERKStepGetReturnFlagName(flag) as a std::string (allocates: not for the real-time path).
  static std::string FlagName(int flag);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::plant
