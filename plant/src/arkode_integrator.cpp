#include "bldc/plant/arkode_integrator.hpp"

#include <arkode/arkode.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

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
namespace {

using detail::AllFinite;
using detail::kRecoverable;

Status ArkodeStatus(int flag) noexcept {
  switch (flag) {
    case ARK_SUCCESS:
    case ARK_TSTOP_RETURN:
      return Status::kOk;
    case ARK_TOO_MUCH_WORK:
      return Status::kTooMuchWork;
    case ARK_TOO_MUCH_ACC:
      return Status::kTooMuchAccuracy;
    case ARK_ERR_FAILURE:
      return Status::kErrorTestFailure;
    case ARK_RHSFUNC_FAIL:
    case ARK_FIRST_RHSFUNC_ERR:
    case ARK_REPTD_RHSFUNC_ERR:
    case ARK_UNREC_RHSFUNC_ERR:
      return Status::kRhsFailure;
    case ARK_BAD_T:
    case ARK_TOO_CLOSE:
      return Status::kInvalidTime;
    default:
      return Status::kIntegratorFailure;
  }
}

ARKODE_ERKTableID TableOf(ErkMethod m) noexcept {
  switch (m) {
    case ErkMethod::kDormandPrince45:
      return ARKODE_DORMAND_PRINCE_7_4_5;
    case ErkMethod::kCashKarp45:
      return ARKODE_CASH_KARP_6_4_5;
    case ErkMethod::kZonneveld34:
      return ARKODE_ZONNEVELD_5_3_4;
  }
  return ARKODE_ERK_NONE;
}

constexpr const char* kArkodeMovedFrom = "ArkodeErkIntegrator used after move";

}  // namespace

std::string ArkodeErkIntegrator::FlagName(int flag) {
  // ERKStepGetReturnFlagName returns a malloc'ed string the caller frees.
  char* name = ERKStepGetReturnFlagName(flag);
  if (name == nullptr) return "flag " + std::to_string(flag);
  std::string out(name);
  std::free(name);
  return out;
}

struct ArkodeErkIntegrator::Impl {
  OdeSystem* system = nullptr;
  int n = 0;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  void* mem = nullptr;
  double t_s = 0.0;
  bool reuse_step = true;
  bool fixed_step = false;
  double max_step_s = 0.0;
  long max_steps = 0;
  int last_flag = ARK_SUCCESS;
  // ARKODE's last error message, copied into a fixed buffer: the handler runs on the
  // real-time path and must not allocate.
  std::array<char, 256> last_message{};
  IntegratorCounters done{};  // work not visible in ARKODE's counters any more

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  ~Impl() {
    // Reverse order of creation.
    if (mem != nullptr) ERKStepFree(&mem);
    if (y != nullptr) N_VDestroy(y);
    if (ctx != nullptr) static_cast<void>(SUNContext_Free(&ctx));
  }

  void Check(int flag, const char* call) const {
    if (flag >= 0) return;
    std::ostringstream os;
    os << "ArkodeErkIntegrator: " << call << " failed: " << FlagName(flag) << " (" << flag << ")";
    if (last_message[0] != '\0') os << ": " << last_message.data();
    throw std::runtime_error(os.str());
  }

  IntegratorCounters CurrentRun() const noexcept {
    IntegratorCounters c{};
    // Getters only fail on a null memory pointer, which the class invariant excludes.
    static_cast<void>(ERKStepGetNumSteps(mem, &c.steps));
    static_cast<void>(ERKStepGetNumRhsEvals(mem, &c.rhs_evals));
    static_cast<void>(ERKStepGetNumErrTestFails(mem, &c.error_test_fails));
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

  static void ErrorHandler(int error_code, const char* /*module*/, const char* /*function*/,
                           char* msg, void* user_data) noexcept {
    auto* self = static_cast<Impl*>(user_data);
    detail::KeepSundialsError(error_code, msg, self->last_flag, self->last_message);
  }
};

ArkodeErkIntegrator::ArkodeErkIntegrator(OdeSystem& system, std::span<const double> x0,
                                         const Tolerances& tolerances, double t0_s,
                                         const ErkOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const int n = system.Size();
  auto bad = [](const std::string& what) {
    throw std::invalid_argument("ArkodeErkIntegrator: " + what);
  };
  if (const std::string why = detail::CheckIntegratorInputs(n, x0, tolerances, t0_s);
      !why.empty()) {
    bad(why);
  }
  if (TableOf(options.method) == ARKODE_ERK_NONE) {
    bad("method is not an ErkMethod, got " + std::to_string(static_cast<int>(options.method)));
  }
  if (options.max_steps_per_call <= 0) {
    bad("max_steps_per_call must be > 0, got " + std::to_string(options.max_steps_per_call));
  }
  if (!(std::isfinite(options.initial_step_s) && options.initial_step_s >= 0.0)) {
    std::ostringstream os;
    os << "initial_step_s must be finite and >= 0, got " << options.initial_step_s;
    bad(os.str());
  }

  if (!(std::isfinite(options.max_step_s) && options.max_step_s >= 0.0)) {
    std::ostringstream os;
    os << "max_step_s must be finite and >= 0, got " << options.max_step_s;
    bad(os.str());
  }

  Impl& m = *impl_;
  m.system = &system;
  m.n = n;
  m.t_s = t0_s;
  m.reuse_step = options.reuse_step_across_reinit && !options.fixed_step;
  m.fixed_step = options.fixed_step;
  m.max_step_s = options.max_step_s;
  m.max_steps = options.max_steps_per_call;
  if (const int rc = SUNContext_Create(nullptr, &m.ctx); rc != 0 || m.ctx == nullptr) {
    throw std::runtime_error("ArkodeErkIntegrator: SUNContext_Create failed (" +
                             std::to_string(rc) + ")");
  }
  m.y = N_VNew_Serial(n, m.ctx);
  if (m.y == nullptr) throw std::runtime_error("ArkodeErkIntegrator: N_VNew_Serial failed");
  // The fused kernels (one loop for a stage's linear combination instead of one N_VLinearSum
  // per term); ERKStep's work vectors are cloned from y and inherit them.
  m.Check(N_VEnableFusedOps_Serial(m.y, SUNTRUE), "N_VEnableFusedOps_Serial");
  std::copy(x0.begin(), x0.end(), N_VGetArrayPointer(m.y));
  m.mem = ERKStepCreate(&Impl::Rhs, t0_s, m.y, m.ctx);
  if (m.mem == nullptr) throw std::runtime_error("ArkodeErkIntegrator: ERKStepCreate failed");

  m.Check(ERKStepSetErrHandlerFn(m.mem, &Impl::ErrorHandler, &m), "ERKStepSetErrHandlerFn");
  m.Check(ERKStepSetUserData(m.mem, &m), "ERKStepSetUserData");
  {
    N_Vector atol = N_VNew_Serial(n, m.ctx);
    if (atol == nullptr) throw std::runtime_error("ArkodeErkIntegrator: N_VNew_Serial failed");
    std::copy(tolerances.atol.begin(), tolerances.atol.end(), N_VGetArrayPointer(atol));
    // ARKODE copies the vector, so it is destroyed right after (also on the throw path).
    const int rc = ERKStepSVtolerances(m.mem, tolerances.rtol, atol);
    N_VDestroy(atol);
    m.Check(rc, "ERKStepSVtolerances");
  }
  m.Check(ERKStepSetTableNum(m.mem, TableOf(options.method)), "ERKStepSetTableNum");
  m.Check(ERKStepSetMaxNumSteps(m.mem, options.max_steps_per_call), "ERKStepSetMaxNumSteps");
  if (options.max_step_s > 0.0) {
    m.Check(ERKStepSetMaxStep(m.mem, options.max_step_s), "ERKStepSetMaxStep");
  }
  if (options.initial_step_s > 0.0) {
    m.Check(ERKStepSetInitStep(m.mem, options.initial_step_s), "ERKStepSetInitStep");
  }
}

ArkodeErkIntegrator::~ArkodeErkIntegrator() = default;
ArkodeErkIntegrator::ArkodeErkIntegrator(ArkodeErkIntegrator&&) noexcept = default;
ArkodeErkIntegrator& ArkodeErkIntegrator::operator=(ArkodeErkIntegrator&&) noexcept = default;

Status ArkodeErkIntegrator::AdvanceTo(double t_s) noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  Impl& m = *impl_;
  if (!std::isfinite(t_s) || t_s < m.t_s) return Status::kInvalidTime;
  if (detail::WithinRoundOff(t_s, m.t_s)) return Status::kOk;

  if (m.fixed_step) {
    // Equal steps of at most max_step_s ending exactly at t_s: no stop time, so no
    // interpolation to it.
    const double t_start_s = m.t_s;
    const double span_s = t_s - t_start_s;
    const double wanted = m.max_step_s > 0.0 ? std::ceil(span_s / m.max_step_s) : 1.0;
    if (!(wanted <= static_cast<double>(m.max_steps))) return Status::kTooMuchWork;
    const long steps = std::max(1L, static_cast<long>(wanted));
    for (long k = 1; k <= steps; ++k) {
      const double t_target_s =
          k == steps ? t_s
                     : t_start_s + span_s * static_cast<double>(k) / static_cast<double>(steps);
      double t_reached = m.t_s;
      int flag = ERKStepSetFixedStep(m.mem, t_target_s - m.t_s);
      if (flag == ARK_SUCCESS)
        flag = ERKStepEvolve(m.mem, t_target_s, m.y, &t_reached, ARK_ONE_STEP);
      if (flag < 0) {
        m.last_flag = flag;
        return ArkodeStatus(flag);
      }
      m.t_s = t_target_s;
    }
    return Status::kOk;
  }
  int flag = ERKStepSetStopTime(m.mem, t_s);
  if (flag == ARK_SUCCESS) {
    double t_reached = m.t_s;
    flag = ERKStepEvolve(m.mem, t_s, m.y, &t_reached, ARK_NORMAL);
    m.t_s = t_reached;
  }
  if (flag < 0) {
    m.last_flag = flag;
    return ArkodeStatus(flag);
  }
  // With a stop time ARKODE lands on t_s up to round-off; report the requested time exactly.
  m.t_s = t_s;
  return Status::kOk;
}

Status ArkodeErkIntegrator::Reinit(double t_s, std::span<const double> x) noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  Impl& m = *impl_;
  if (x.size() != static_cast<std::size_t>(m.n) || !AllFinite(x.data(), m.n)) {
    return Status::kInvalidInput;
  }
  if (!std::isfinite(t_s)) return Status::kInvalidTime;
  double h_next_s = 0.0;
  // Getters only fail on a null memory pointer, which the class invariant excludes.
  if (m.reuse_step) static_cast<void>(ERKStepGetCurrentStep(m.mem, &h_next_s));
  const IntegratorCounters before = m.CurrentRun();
  double* y = N_VGetArrayPointer(m.y);
  // x may alias the integrator's own vector (x = State()); copy only if it does not.
  if (x.data() != y) std::copy(x.begin(), x.end(), y);
  int flag = ERKStepReset(m.mem, t_s, m.y);
  if (flag == ARK_SUCCESS && m.reuse_step && std::isfinite(h_next_s) && h_next_s > 0.0) {
    flag = ERKStepSetInitStep(m.mem, h_next_s);
  }
  if (flag != ARK_SUCCESS) {
    m.last_flag = flag;
    return ArkodeStatus(flag);
  }
  // Whether a reset clears ARKODE's counters differs between SUNDIALS versions: keep what it
  // cleared.
  const IntegratorCounters after = m.CurrentRun();
  m.done.steps += before.steps - after.steps;
  m.done.rhs_evals += before.rhs_evals - after.rhs_evals;
  m.done.error_test_fails += before.error_test_fails - after.error_test_fails;
  m.done.reinits += 1;
  m.t_s = t_s;
  return Status::kOk;
}

std::span<const double> ArkodeErkIntegrator::State() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  return {N_VGetArrayPointer(impl_->y), static_cast<std::size_t>(impl_->n)};
}

double ArkodeErkIntegrator::Time_s() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  return impl_->t_s;
}

int ArkodeErkIntegrator::Size() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  return impl_->n;
}

IntegratorCounters ArkodeErkIntegrator::Counters() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  const IntegratorCounters run = impl_->CurrentRun();
  IntegratorCounters c = impl_->done;
  c.steps += run.steps;
  c.rhs_evals += run.rhs_evals;
  c.error_test_fails += run.error_test_fails;
  return c;
}

int ArkodeErkIntegrator::LastFlag() const noexcept {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  return impl_->last_flag;
}

std::string ArkodeErkIntegrator::LastErrorMessage() const {
  BLDC_CHECK(impl_ != nullptr, kArkodeMovedFrom);
  return std::string(impl_->last_message.data());
}

}  // namespace bldc::plant
