#pragma once
/// Status codes of the plant's real-time calls (CvodeIntegrator::AdvanceTo, MotorPlant::Step).
/// Those calls are noexcept: they report failure through these codes and never throw.

#include <cstdint>

namespace bldc::plant {

/// Numbered, banded result of an integration call: 0 ok, 1x bad call arguments, 2x the
/// integrator failed to reach the requested time.
enum class Status : std::uint8_t {
  kOk = 0,
  kInvalidInput = 10,         ///< non-finite input, or a period that is not finite and > 0
  kInvalidTime = 11,          ///< requested time is before the current time, or not finite
  kTooMuchWork = 20,          ///< CV_TOO_MUCH_WORK: step budget for one call exhausted
  kTooMuchAccuracy = 21,      ///< CV_TOO_MUCH_ACC: tolerances unreachable in double precision
  kErrorTestFailure = 22,     ///< CV_ERR_FAILURE: repeated local error test failures
  kConvergenceFailure = 23,   ///< CV_CONV_FAILURE / CV_NLS_FAIL: Newton iteration failed
  kLinearSolverFailure = 24,  ///< CV_LSETUP_FAIL / CV_LSOLVE_FAIL (includes Jacobian failure)
  kRhsFailure = 25,           ///< right-hand side kept failing (e.g. non-finite derivatives)
  kIntegratorFailure = 29,    ///< any other CVODE failure (see CvodeIntegrator::LastFlag)
};

/// Short constant name of a status, e.g. "kRhsFailure". Never allocates.
const char* ToString(Status s) noexcept;

}  // namespace bldc::plant
