#pragma once
/// RAII owner of a SUNDIALS CVODE integrator (BDF, Newton with a dense direct linear solver
/// and a user-supplied analytic Jacobian) for a small ODE system dx/dt = f(t, x).

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "bldc/plant/status.hpp"

namespace bldc::plant {

/// Writable view of a dense n×n matrix stored column-major (SUNDIALS' dense layout).
class DenseMatrixRef {
 public:
  DenseMatrixRef(double* data_col_major, int n) noexcept : data_(data_col_major), n_(n) {}
  /// Element (row, col), 0-based. No bounds check beyond the caller's contract.
  double& operator()(int row, int col) const noexcept {
    return data_[static_cast<std::size_t>(col) * static_cast<std::size_t>(n_) +
                 static_cast<std::size_t>(row)];
  }
  int Size() const noexcept { return n_; }

 private:
  double* data_;
  int n_;
};

/// The seam between a model and the integrator: a fixed-size ODE with its Jacobian.
/// Both callbacks run inside CVODE's C callbacks: they must not throw, allocate or block.
/// Return 0 on success, > 0 for a recoverable failure (CVODE retries with a smaller step),
/// < 0 for an unrecoverable one (the integration call fails).
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  /// Number of states n (constant over the object's life).
  virtual int Size() const noexcept = 0;
  /// dxdt[0..n) = f(t_s, x[0..n)).
  virtual int Derivatives(double t_s, const double* x, double* dxdt) noexcept = 0;
  /// jac(r, c) = ∂f_r/∂x_c at (t_s, x). jac is zeroed on entry: write the non-zeros only.
  virtual int Jacobian(double t_s, const double* x, DenseMatrixRef jac) noexcept = 0;

 protected:
  OdeSystem() = default;
  OdeSystem(const OdeSystem&) = default;
  OdeSystem& operator=(const OdeSystem&) = default;
};

/// Error weights of CVODE's local error test: state k is accurate to about
/// rtol·|x_k| + atol[k] (in the state's own unit).
struct Tolerances {
  double rtol = 1e-6;        ///< relative tolerance, finite and in (0, 1)
  std::vector<double> atol;  ///< absolute tolerance per state, finite and > 0, size n
};

/// Rarely changed knobs of the integrator.
struct IntegratorOptions {
  int max_order = 5;                ///< BDF order limit, 1..5
  long max_steps_per_call = 20000;  ///< step budget of one AdvanceTo (CV_TOO_MUCH_WORK beyond)
  double initial_step_s = 0.0;      ///< first step after (re)initialisation; 0 = CVODE estimates
};

/// Cumulative work counters since construction (CVODE's own counters restart at every Reinit;
/// these do not).
struct IntegratorCounters {
  long steps = 0;             ///< internal integration steps taken
  long rhs_evals = 0;         ///< OdeSystem::Derivatives calls made by CVODE
  long jac_evals = 0;         ///< OdeSystem::Jacobian calls
  long error_test_fails = 0;  ///< rejected steps (local error too large)
  long reinits = 0;           ///< Reinit calls
};

/// CVODE, BDF, dense Newton with the system's analytic Jacobian, for an OdeSystem that must
/// outlive the integrator. Owns the SUNContext, the serial N_Vector, the dense SUNMatrix, the
/// dense SUNLinearSolver and the CVODE memory, and frees them in its destructor.
///
/// Threading: one thread at a time. AdvanceTo, Reinit and the getters are noexcept and do not
/// allocate (CVODE's work space is allocated at construction); CVODE's error messages are
/// captured, not printed.
///
/// Inputs that jump (a zero-order-hold voltage, a load step) must not sit inside one BDF
/// history: the multistep polynomial would straddle the discontinuity, fail error tests and
/// collapse the step size, or silently smear the jump. Integrate up to the jump with
/// AdvanceTo, change the input, then Reinit from the reached state (restart at order 1).
///
/// Movable (the CVODE state lives on the heap, so its callback pointer stays valid); using a
/// moved-from integrator is a bug and aborts.
class CvodeIntegrator {
 public:
  /// Sets up CVODE for `system` from x0 at t0_s.
  /// Throws std::invalid_argument if x0.size() != system.Size(), or tolerances/options are
  /// out of range (message names the field and value); std::runtime_error naming the failing
  /// SUNDIALS call and its flag name (CVodeGetReturnFlagName) if SUNDIALS set-up fails.
  CvodeIntegrator(OdeSystem& system, std::span<const double> x0, const Tolerances& tolerances,
                  double t0_s = 0.0, const IntegratorOptions& options = {});
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;
  CvodeIntegrator(CvodeIntegrator&&) noexcept;
  CvodeIntegrator& operator=(CvodeIntegrator&&) noexcept;

  /// Integrates to exactly t_s (CVODE stop time: no step passes t_s, no interpolation beyond
  /// it). A t_s within round-off of Time_s() is a no-op returning kOk. Returns kInvalidTime if
  /// t_s < Time_s() or is not finite; a 2x code if CVODE fails, with State() / Time_s() at the
  /// last point CVODE reached (callers wanting atomic steps keep their own copy).
  Status AdvanceTo(double t_s) noexcept;

  /// Restarts the method at (t_s, x): discards the BDF history, so an input may change here.
  /// Returns kInvalidInput if x has the wrong size or a non-finite entry, kInvalidTime if t_s
  /// is not finite; the integrator is unchanged then.
  Status Reinit(double t_s, std::span<const double> x) noexcept;

  /// Current state x(Time_s()); a view into the integrator's vector, valid until the next
  /// AdvanceTo / Reinit.
  std::span<const double> State() const noexcept;
  /// Time [s] of State().
  double Time_s() const noexcept;
  /// Number of states n.
  int Size() const noexcept;

  IntegratorCounters Counters() const noexcept;
  /// Raw CVODE flag of the last failed call, CV_SUCCESS (0) if none failed yet.
  int LastFlag() const noexcept;
  /// CVODE's message for the last failure, empty if none (diagnostics; may allocate).
  std::string LastErrorMessage() const;

  /// CVodeGetReturnFlagName(flag) as a std::string (allocates: not for the real-time path).
  static std::string FlagName(int flag);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bldc::plant
