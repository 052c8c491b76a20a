#include "bldc/plant/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "bldc/core/check.hpp"
#include "integrator_checks.hpp"

namespace bldc::plant {

const char* ToString(Status s) noexcept {
  switch (s) {
    case Status::kOk:
      return "kOk";
    case Status::kInvalidInput:
      return "kInvalidInput";
    case Status::kInvalidTime:
      return "kInvalidTime";
    case Status::kTooMuchWork:
      return "kTooMuchWork";
    case Status::kTooMuchAccuracy:
      return "kTooMuchAccuracy";
    case Status::kErrorTestFailure:
      return "kErrorTestFailure";
    case Status::kConvergenceFailure:
      return "kConvergenceFailure";
    case Status::kLinearSolverFailure:
      return "kLinearSolverFailure";
    case Status::kRhsFailure:
      return "kRhsFailure";
    case Status::kIntegratorFailure:
      return "kIntegratorFailure";
  }
  return "kUnknown";
}

namespace {

using detail::AllFinite;
using detail::kRecoverable;

Status CvodeStatus(int flag) noexcept {
  switch (flag) {
    case CV_SUCCESS:
    case CV_TSTOP_RETURN:
      return Status::kOk;
    case CV_TOO_MUCH_WORK:
      return Status::kTooMuchWork;
    case CV_TOO_MUCH_ACC:
      return Status::kTooMuchAccuracy;
    case CV_ERR_FAILURE:
      return Status::kErrorTestFailure;
    case CV_CONV_FAILURE:
    case CV_NLS_FAIL:
      return Status::kConvergenceFailure;
    case CV_LINIT_FAIL:
    case CV_LSETUP_FAIL:
    case CV_LSOLVE_FAIL:
      return Status::kLinearSolverFailure;
    case CV_RHSFUNC_FAIL:
    case CV_FIRST_RHSFUNC_ERR:
    case CV_REPTD_RHSFUNC_ERR:
    case CV_UNREC_RHSFUNC_ERR:
      return Status::kRhsFailure;
    case CV_BAD_T:
    case CV_TOO_CLOSE:
      return Status::kInvalidTime;
    default:
      return Status::kIntegratorFailure;
  }
}

constexpr const char* kCvodeMovedFrom = "CvodeIntegrator used after move";

}  // namespace

std::string CvodeIntegrator::FlagName(int flag) {
  // CVodeGetReturnFlagName returns a malloc'ed string the caller frees.
  char* name = CVodeGetReturnFlagName(flag);
  if (name == nullptr) return "flag " + std::to_string(flag);
  std::string out(name);
  std::free(name);
  return out;
}

struct CvodeIntegrator::Impl {
  OdeSystem* system = nullptr;
  int n = 0;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  SUNMatrix a = nullptr;
  SUNLinearSolver ls = nullptr;
  void* mem = nullptr;
  double t_s = 0.0;
  int last_flag = CV_SUCCESS;
  // CVODE's last error message, copied into a fixed buffer: the handler runs on the
  // real-time path and must not allocate.
  std::array<char, 256> last_message{};
  IntegratorCounters done{};  // totals of the runs before the last Reinit

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  ~Impl() {
    // Reverse order of creation; the destroy functions of SUNDIALS 6 return nothing useful
    // to act on in a destructor.
    if (mem != nullptr) CVodeFree(&mem);
    if (ls != nullptr) static_cast<void>(SUNLinSolFree(ls));
    if (a != nullptr) SUNMatDestroy(a);
    if (y != nullptr) N_VDestroy(y);
    if (ctx != nullptr) static_cast<void>(SUNContext_Free(&ctx));
  }

  void Check(int flag, const char* call) const {
    if (flag >= 0) return;
    std::ostringstream os;
    os << "CvodeIntegrator: " << call << " failed: " << FlagName(flag) << " (" << flag << ")";
    if (last_message[0] != '\0') os << ": " << last_message.data();
    throw std::runtime_error(os.str());
  }

  IntegratorCounters CurrentRun() const noexcept {
    IntegratorCounters c{};
    // Getters only fail on a null memory pointer, which the class invariant excludes.
    static_cast<void>(CVodeGetNumSteps(mem, &c.steps));
    static_cast<void>(CVodeGetNumRhsEvals(mem, &c.rhs_evals));
    static_cast<void>(CVodeGetNumJacEvals(mem, &c.jac_evals));
    static_cast<void>(CVodeGetNumErrTestFails(mem, &c.error_test_fails));
    return c;
  }

  static int Rhs(double t, N_Vector y_in, N_Vector ydot, void* user_data) noexcept {
    auto* self = static_cast<Impl*>(user_data);
    const double* x = N_VGetArrayPointer(y_in);
    double* dx = N_VGetArrayPointer(ydot);
    if (!AllFinite(x, self->n)) return kRecoverable;
    const int rc = self->system->Derivatives(t, x, dx);
    if (rc != 0) return rc;
    return AllFinite(dx, self->n) ? 0 : kRecoverable;
  }

  static int Jac(double t, N_Vector y_in, N_Vector /*fy*/, SUNMatrix jac, void* user_data,
                 N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) noexcept {
    auto* self = static_cast<Impl*>(user_data);
    const double* x = N_VGetArrayPointer(y_in);
    if (!AllFinite(x, self->n)) return kRecoverable;
    if (SUNMatZero(jac) != 0) return -1;
    double* data = SUNDenseMatrix_Data(jac);
    const int rc = self->system->Jacobian(t, x, DenseMatrixRef(data, self->n));
    if (rc != 0) return rc;
    return AllFinite(data, self->n * self->n) ? 0 : kRecoverable;
  }

  static void ErrorHandler(int error_code, const char* /*module*/, const char* /*function*/,
                           char* msg, void* user_data) noexcept {
    auto* self = static_cast<Impl*>(user_data);
    detail::KeepSundialsError(error_code, msg, self->last_flag, self->last_message);
  }
};

CvodeIntegrator::CvodeIntegrator(OdeSystem& system, std::span<const double> x0,
                                 const Tolerances& tolerances, double t0_s,
                                 const IntegratorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const int n = system.Size();
  auto bad = [](const std::string& what) {
    throw std::invalid_argument("CvodeIntegrator: " + what);
  };
  if (const std::string why = detail::CheckIntegratorInputs(n, x0, tolerances, t0_s);
      !why.empty()) {
    bad(why);
  }
  if (options.max_order < 1 || options.max_order > 5) {
    bad("max_order must be in 1..5, got " + std::to_string(options.max_order));
  }
  if (options.max_steps_per_call <= 0) {
    bad("max_steps_per_call must be > 0, got " + std::to_string(options.max_steps_per_call));
  }
  if (!(std::isfinite(options.initial_step_s) && options.initial_step_s >= 0.0)) {
    std::ostringstream os;
    os << "initial_step_s must be finite and >= 0, got " << options.initial_step_s;
    bad(os.str());
  }

  Impl& m = *impl_;
  m.system = &system;
  m.n = n;
  m.t_s = t0_s;
  if (const int rc = SUNContext_Create(nullptr, &m.ctx); rc != 0 || m.ctx == nullptr) {
    throw std::runtime_error("CvodeIntegrator: SUNContext_Create failed (" + std::to_string(rc) +
                             ")");
  }
  m.y = N_VNew_Serial(n, m.ctx);
  if (m.y == nullptr) throw std::runtime_error("CvodeIntegrator: N_VNew_Serial failed");
  std::copy(x0.begin(), x0.end(), N_VGetArrayPointer(m.y));
  m.a = SUNDenseMatrix(n, n, m.ctx);
  if (m.a == nullptr) throw std::runtime_error("CvodeIntegrator: SUNDenseMatrix failed");
  m.ls = SUNLinSol_Dense(m.y, m.a, m.ctx);
  if (m.ls == nullptr) throw std::runtime_error("CvodeIntegrator: SUNLinSol_Dense failed");
  m.mem = CVodeCreate(CV_BDF, m.ctx);
  if (m.mem == nullptr) throw std::runtime_error("CvodeIntegrator: CVodeCreate failed");

  m.Check(CVodeSetErrHandlerFn(m.mem, &Impl::ErrorHandler, &m), "CVodeSetErrHandlerFn");
  m.Check(CVodeInit(m.mem, &Impl::Rhs, t0_s, m.y), "CVodeInit");
  m.Check(CVodeSetUserData(m.mem, &m), "CVodeSetUserData");
  {
    N_Vector atol = N_VNew_Serial(n, m.ctx);
    if (atol == nullptr) throw std::runtime_error("CvodeIntegrator: N_VNew_Serial failed");
    std::copy(tolerances.atol.begin(), tolerances.atol.end(), N_VGetArrayPointer(atol));
    // CVODE copies the vector, so it is destroyed right after (also on the throw path).
    const int rc = CVodeSVtolerances(m.mem, tolerances.rtol, atol);
    N_VDestroy(atol);
    m.Check(rc, "CVodeSVtolerances");
  }
  m.Check(CVodeSetLinearSolver(m.mem, m.ls, m.a), "CVodeSetLinearSolver");
  m.Check(CVodeSetJacFn(m.mem, &Impl::Jac), "CVodeSetJacFn");
  m.Check(CVodeSetMaxOrd(m.mem, options.max_order), "CVodeSetMaxOrd");
  m.Check(CVodeSetMaxNumSteps(m.mem, options.max_steps_per_call), "CVodeSetMaxNumSteps");
  if (options.initial_step_s > 0.0) {
    m.Check(CVodeSetInitStep(m.mem, options.initial_step_s), "CVodeSetInitStep");
  }
}

CvodeIntegrator::~CvodeIntegrator() = default;
CvodeIntegrator::CvodeIntegrator(CvodeIntegrator&&) noexcept = default;
CvodeIntegrator& CvodeIntegrator::operator=(CvodeIntegrator&&) noexcept = default;

Status CvodeIntegrator::AdvanceTo(double t_s) noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  Impl& m = *impl_;
  if (!std::isfinite(t_s) || t_s < m.t_s) return Status::kInvalidTime;
  if (detail::WithinRoundOff(t_s, m.t_s)) return Status::kOk;

  int flag = CVodeSetStopTime(m.mem, t_s);
  if (flag == CV_SUCCESS) {
    double t_reached = m.t_s;
    flag = CVode(m.mem, t_s, m.y, &t_reached, CV_NORMAL);
    m.t_s = t_reached;
  }
  if (flag < 0) {
    m.last_flag = flag;
    return CvodeStatus(flag);
  }
  // With a stop time CVODE lands on t_s up to round-off; report the requested time exactly.
  m.t_s = t_s;
  return Status::kOk;
}

Status CvodeIntegrator::Reinit(double t_s, std::span<const double> x) noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  Impl& m = *impl_;
  if (x.size() != static_cast<std::size_t>(m.n) || !AllFinite(x.data(), m.n)) {
    return Status::kInvalidInput;
  }
  if (!std::isfinite(t_s)) return Status::kInvalidTime;
  const IntegratorCounters run = m.CurrentRun();
  double* y = N_VGetArrayPointer(m.y);
  // x may alias the integrator's own vector (x = State()); copy only if it does not.
  if (x.data() != y) std::copy(x.begin(), x.end(), y);
  const int flag = CVodeReInit(m.mem, t_s, m.y);
  if (flag != CV_SUCCESS) {
    m.last_flag = flag;
    return CvodeStatus(flag);
  }
  m.done.steps += run.steps;
  m.done.rhs_evals += run.rhs_evals;
  m.done.jac_evals += run.jac_evals;
  m.done.error_test_fails += run.error_test_fails;
  m.done.reinits += 1;
  m.t_s = t_s;
  return Status::kOk;
}

std::span<const double> CvodeIntegrator::State() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  return {N_VGetArrayPointer(impl_->y), static_cast<std::size_t>(impl_->n)};
}

double CvodeIntegrator::Time_s() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  return impl_->t_s;
}

int CvodeIntegrator::Size() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  return impl_->n;
}

IntegratorCounters CvodeIntegrator::Counters() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  const IntegratorCounters run = impl_->CurrentRun();
  IntegratorCounters c = impl_->done;
  c.steps += run.steps;
  c.rhs_evals += run.rhs_evals;
  c.jac_evals += run.jac_evals;
  c.error_test_fails += run.error_test_fails;
  return c;
}

int CvodeIntegrator::LastFlag() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  return impl_->last_flag;
}

std::string CvodeIntegrator::LastErrorMessage() const {
  BLDC_CHECK(impl_ != nullptr, kCvodeMovedFrom);
  return std::string(impl_->last_message.data());
}

}  // namespace bldc::plant
