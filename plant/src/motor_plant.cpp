#include "bldc/plant/motor_plant.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>

#include "bldc/core/check.hpp"

namespace bldc::plant {

namespace {
/// std::visit over the integrator variant without std::visit's bad_variant_access path (which
/// clang-tidy's bugprone-exception-escape sees in the noexcept callers): the variant is set in
/// the constructor and never reassigned, so it always holds one of the two; an empty one is a
/// bug and aborts.
template <typename Variant, typename F>
decltype(auto) VisitIntegrator(Variant& v, F&& f) noexcept {
  if (auto* cvode = std::get_if<CvodeIntegrator>(&v)) return f(*cvode);
  auto* erk = std::get_if<ArkodeErkIntegrator>(&v);
  BLDC_CHECK(erk != nullptr, "MotorPlant has no integrator");
  return f(*erk);
}
}  // namespace
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Load-step times closer than this fraction of a period to a segment end are taken at that
// end: the accumulated time base is not more accurate than that.
constexpr double kStepTimeResolution = 1e-9;

// The corners of e(θk) (phase_profiles.hpp: −π/6, π/6, 5π/6, 7π/6 for θk = θ − k·2π/3) fall,
// over the three phases, on θ = π/6 + n·π/3.
constexpr double kCornerOrigin_rad = std::numbers::pi / 6.0;
constexpr double kCornerSpacing_rad = std::numbers::pi / 3.0;
// A corner this close to the current angle counts as passed: the step that still straddles
// it then does so within a few ns of its start (at 300 rad/s), which costs no accuracy.
// A prediction that falls short by more than this just splits again, a short step later.
constexpr double kCornerMargin_rad = 1e-6;
// Splits per segment at most (|ω|·Ts/(π/3) corners per period: 16 at 100 µs is 50 krad/s);
// beyond that the rest of the segment is integrated in one go, accurate to the error test.
constexpr int kMaxCornerSplits = 16;
constexpr double kNever = std::numeric_limits<double>::infinity();

// Smallest τ in (0, tau_max_s] with ω·τ + ½·α·τ² = d_rad, else +inf.
double FirstReach_s(double d_rad, double omega_rad_s, double alpha_rad_s2,
                    double tau_max_s) noexcept {
  double best = kNever;
  const auto consider = [&](double tau_s) {
    if (tau_s > 0.0 && tau_s <= tau_max_s && tau_s < best) best = tau_s;
  };
  const double a = 0.5 * alpha_rad_s2;
  const double b = omega_rad_s;
  const double c = -d_rad;
  if (a == 0.0) {
    if (b != 0.0) consider(-c / b);
    return best;
  }
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return kNever;
  // Cancellation-free roots q/a and c/q.
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  if (q == 0.0) return kNever;
  consider(q / a);
  consider(c / q);
  return best;
}

// Time until θ(τ) ≈ θ + ω·τ + ½·α·τ² first reaches a corner of e, +inf if not within
// tau_max_s. The neglected cubic term (dα/dt)·τ³/6 was measured at ≤ 2e-5 rad over a whole
// 100 µs period in closed loop (3e-6 in identification): at 300 rad/s the step boundary lands
// within ~0.1 µs of the true corner, where the straddling error is ~(0.1 µs / 100 µs)³ of
// what a whole step across it costs.
double TimeToNextCorner_s(double theta_rad, double omega_rad_s, double alpha_rad_s2,
                          double tau_max_s) noexcept {
  const double n_up =
      std::floor((theta_rad + kCornerMargin_rad - kCornerOrigin_rad) / kCornerSpacing_rad) + 1.0;
  const double n_down =
      std::ceil((theta_rad - kCornerMargin_rad - kCornerOrigin_rad) / kCornerSpacing_rad) - 1.0;
  const double up_rad = kCornerOrigin_rad + n_up * kCornerSpacing_rad;
  const double down_rad = kCornerOrigin_rad + n_down * kCornerSpacing_rad;
  return std::min(FirstReach_s(up_rad - theta_rad, omega_rad_s, alpha_rad_s2, tau_max_s),
                  FirstReach_s(down_rad - theta_rad, omega_rad_s, alpha_rad_s2, tau_max_s));
}

// Integrates to t_end_s with a step boundary at every corner of e(θ) the rotor passes. At a
// corner d²i/dt² jumps (e(θ) is only piecewise linear), and an explicit Runge–Kutta step that
// straddles one can pass its embedded error test while missing the tolerance by 100×
// (measured: 2e-5 to 7e-5 of the RMS current in closed loop at rtol 1e-7, against ~5e-8 with
// the split). The RHS is continuous there, so no Reinit is needed: only the step boundary.
Status AdvanceSplitAtCorners(ArkodeErkIntegrator& integrator, OdeSystem& ode, double t_end_s,
                             double min_gap_s) noexcept {
  std::array<double, MotorOde::kMaxSize> dxdt{};
  for (int split = 0; split < kMaxCornerSplits; ++split) {
    const double t_s = integrator.Time_s();
    const std::span<const double> x = integrator.State();
    if (ode.Derivatives(t_s, x.data(), dxdt.data()) != 0) break;  // MotorOde never fails
    const double tau_s = TimeToNextCorner_s(x[MotorOde::kTheta], x[MotorOde::kOmega],
                                            dxdt[MotorOde::kOmega], t_end_s - t_s - min_gap_s);
    if (tau_s == kNever) break;
    if (const Status s = integrator.AdvanceTo(t_s + tau_s); s != Status::kOk) return s;
  }
  return integrator.AdvanceTo(t_end_s);
}

PlantConfig Validated(const PlantConfig& c) {
  if (auto msg = ValidatePlantConfig(c); !msg.empty()) {
    throw std::invalid_argument("PlantConfig: " + msg);
  }
  return c;
}

Tolerances MakeTolerances(const PlantConfig& c, int n) {
  return Tolerances{c.rtol, std::vector<double>(static_cast<std::size_t>(n), c.atol)};
}

// The explicit plant's fixed step: kFixedStepRho / ρ, with ρ the largest |λ| of the Jacobian of
// (1)–(5) at rest. Its current–speed block [−Rs/L·I, ep·e/L; −ep·eᵀ/J, 0] has the eigenvalue
// −Rs/L (currents orthogonal to e(θ)) and the roots of λ² + (Rs/L)·λ + ep²·|e|²/(L·J) = 0;
// |e(θ)|² ≤ 3. The adaptive Cash–Karp pair at rtol 1e-7 accepts h·ρ ≈ 0.12 on the paper's motor
// (1.03 steps per 100 µs period); at 0.15 a fixed step stays in that regime (local error
// ~(h·ρ)^6/720 ≈ 2e-8) and far inside the stability region (|h·λ| ≲ 3).
constexpr double kFixedStepRho = 0.15;
constexpr double kMaxBackEmfNormSquared = 3.0;

double FixedStepBound_s(const core::MotorParams& p) noexcept {
  const double r = p.Rs_Ohm / p.L_H;
  const double k = p.ep_Nm_A * p.ep_Nm_A * kMaxBackEmfNormSquared / (p.L_H * p.J_kgm2);
  const double disc = r * r - 4.0 * k;
  // Complex roots have |λ| = √k; real ones lie in [−r, 0].
  const double rho = disc < 0.0 ? std::max(r, std::sqrt(k)) : r;
  return kFixedStepRho / rho;
}

// The parameters that bound the fastest |λ| over a schedule: the largest Rs and ep, the
// smallest L and J it reaches (exactly `params` without a schedule).
core::MotorParams FastestParams(const PlantConfig& c) noexcept {
  if (c.schedule.empty()) return c.params;
  const core::MotorParams lo = c.schedule.MinFactors();
  const core::MotorParams hi = c.schedule.MaxFactors();
  return {c.params.Rs_Ohm * hi.Rs_Ohm, c.params.L_H * lo.L_H, c.params.ep_Nm_A * hi.ep_Nm_A,
          c.params.J_kgm2 * lo.J_kgm2};
}

std::variant<CvodeIntegrator, ArkodeErkIntegrator> MakeIntegrator(const PlantConfig& c,
                                                                  OdeSystem& ode,
                                                                  std::span<const double> x0) {
  const Tolerances tol = MakeTolerances(c, ode.Size());
  if (c.integrator == IntegratorKind::kArkodeErk) {
    return std::variant<CvodeIntegrator, ArkodeErkIntegrator>(
        std::in_place_type<ArkodeErkIntegrator>, ode, x0, tol, 0.0,
        ErkOptions{.max_step_s = FixedStepBound_s(FastestParams(c)), .fixed_step = true});
  }
  return std::variant<CvodeIntegrator, ArkodeErkIntegrator>(std::in_place_type<CvodeIntegrator>,
                                                            ode, x0, tol);
}

// Takes whole revolutions out of θ so that it stays in [−π, π]; e(θ) is 2π-periodic.
void WrapAngle(double& theta_rad, std::int64_t& turns) noexcept {
  if (std::abs(theta_rad) <= std::numbers::pi) return;
  const double n = std::nearbyint(theta_rad / kTwoPi);
  theta_rad -= n * kTwoPi;
  turns += static_cast<std::int64_t>(n);
}

}  // namespace

std::optional<IntegratorKind> ParseIntegratorKind(std::string_view name) noexcept {
  if (name == "cvode") return IntegratorKind::kCvodeBdf;
  if (name == "arkode-erk") return IntegratorKind::kArkodeErk;
  return std::nullopt;
}

const char* ToString(IntegratorKind kind) noexcept {
  switch (kind) {
    case IntegratorKind::kCvodeBdf:
      return "cvode";
    case IntegratorKind::kArkodeErk:
      return "arkode-erk";
  }
  return "unknown";
}

std::string ValidatePlantConfig(const PlantConfig& c) {
  std::ostringstream os;
  if (auto msg = core::ValidateMotorParams(c.params); !msg.empty()) {
    return msg.Within("params").Message();
  }
  if (auto msg = ValidateLoadProfile(c.load); !msg.empty()) return msg;
  if (auto msg = core::ValidateParameterSchedule(c.schedule); !msg.empty()) {
    return msg.Within("schedule").Message();
  }
  if (auto msg = ValidateNoiseConfig(c.noise); !msg.empty()) return msg;
  const std::pair<const char*, double> initial[] = {{"initial.i_A[0]", c.initial.i_A[0]},
                                                    {"initial.i_A[1]", c.initial.i_A[1]},
                                                    {"initial.i_A[2]", c.initial.i_A[2]},
                                                    {"initial.omega_rad_s", c.initial.omega_rad_s},
                                                    {"initial.theta_rad", c.initial.theta_rad}};
  for (const auto& [name, v] : initial) {
    if (!std::isfinite(v)) {
      os << name << " must be finite, got " << v;
      return os.str();
    }
  }
  if (c.integrator != IntegratorKind::kCvodeBdf && c.integrator != IntegratorKind::kArkodeErk) {
    os << "integrator must be cvode or arkode-erk, got " << static_cast<int>(c.integrator);
    return os.str();
  }
  if (!(std::isfinite(c.rtol) && c.rtol > 0.0 && c.rtol < 1.0)) {
    os << "rtol must be finite and in (0, 1), got " << c.rtol;
    return os.str();
  }
  if (!(std::isfinite(c.atol) && c.atol > 0.0)) {
    os << "atol must be finite and > 0, got " << c.atol;
    return os.str();
  }
  if (c.lock_rotor && c.initial.omega_rad_s != 0.0) {
    os << "initial.omega_rad_s must be 0 with lock_rotor, got " << c.initial.omega_rad_s;
    return os.str();
  }
  return {};
}

MotorPlant::MotorPlant(const PlantConfig& config)
    : config_(Validated(config)),
      noise_(config.noise),
      ode_(std::make_unique<MotorOde>(config.params, config.lock_rotor, config.track_energy,
                                      config.load.friction)),
      n_(ode_->Size()),
      x_{config.initial.i_A[0], config.initial.i_A[1], config.initial.i_A[2],
         config.initial.omega_rad_s, config.initial.theta_rad},
      integrator_(MakeIntegrator(
          config, *ode_, std::span<const double>(x_.data(), static_cast<std::size_t>(n_)))) {
  ode_->SetSchedule(config_.schedule);
  WrapAngle(x_[MotorOde::kTheta], turns_);
}

void MotorPlant::SetBridgeEnabled(bool enabled) noexcept {
  ode_->SetPhasesOpen(!enabled);
  if (!enabled) x_[0] = x_[1] = x_[2] = 0.0;
}

Status MotorPlant::Step(const core::PhaseArray& u_V_in, double period_s) noexcept {
  const core::PhaseArray u_V = ode_->phases_open() ? core::PhaseArray{0.0, 0.0, 0.0} : u_V_in;
  if (!(std::isfinite(period_s) && period_s > 0.0)) return Status::kInvalidInput;
  for (const double u : u_V_in) {
    if (!std::isfinite(u)) return Status::kInvalidInput;
  }
  // Work on copies and commit at the end, so that a failed step leaves the plant unchanged.
  StateArray x = x_;
  std::int64_t turns = turns_;
  WrapAngle(x[MotorOde::kTheta], turns);
  const std::span<double> xs(x.data(), static_cast<std::size_t>(n_));

  const double t_end_s = t_s_ + period_s;
  const double resolution_s = kStepTimeResolution * period_s;
  // The same segment loop for either integrator.
  const auto integrate = [&](auto& integrator) noexcept -> Status {
    double t_s = t_s_;
    for (;;) {
      // Torque on [t_s, segment end): steps within the resolution after t_s count as at t_s.
      // The schedule's steps and ramp corners end segments as the load steps do.
      const double t_probe_s = t_s + resolution_s;
      const double t_next_step_s = std::min(config_.load.NextStepAfter(t_probe_s),
                                            config_.schedule.NextBreakAfter(t_probe_s));
      const double t_seg_end_s = t_next_step_s < t_end_s - resolution_s ? t_next_step_s : t_end_s;
      ode_->SetInputs(u_V, ActiveTorque_Nm(t_probe_s));
      ode_->SetSegment(t_s, t_seg_end_s, t_probe_s, ActiveLoadActs());
      if (const Status s = integrator.Reinit(t_s, xs); s != Status::kOk) return s;
      if constexpr (std::is_same_v<std::decay_t<decltype(integrator)>, ArkodeErkIntegrator>) {
        const Status s = AdvanceSplitAtCorners(integrator, *ode_, t_seg_end_s, resolution_s);
        if (s != Status::kOk) return s;
      } else {
        if (const Status s = integrator.AdvanceTo(t_seg_end_s); s != Status::kOk) return s;
      }
      const std::span<const double> reached = integrator.State();
      std::copy(reached.begin(), reached.end(), xs.begin());
      if (t_seg_end_s == t_end_s) return Status::kOk;
      t_s = t_seg_end_s;
    }
  };
  if (const Status s = VisitIntegrator(integrator_, integrate); s != Status::kOk) return s;
  x_ = x;
  turns_ = turns;
  t_s_ = t_end_s;
  return Status::kOk;
}

bool MotorPlant::ActiveLoadActs() const noexcept {
  return config_.load.active != LoadActive::kWhileDriven || !ode_->phases_open();
}

double MotorPlant::ActiveTorque_Nm(double t_s) const noexcept {
  if (!ActiveLoadActs()) return 0.0;
  return config_.load.TorqueAt(t_s);
}

double MotorPlant::LoadTorque_Nm() const noexcept {
  double active_Nm = ActiveTorque_Nm(t_s_);
  if (!config_.schedule.empty() && ActiveLoadActs()) active_Nm += config_.schedule.LoadAt(t_s_);
  const FrictionModel& f = config_.load.friction;
  return f.enabled() ? active_Nm + f.Torque_Nm(x_[MotorOde::kOmega]) : active_Nm;
}

core::MotorState MotorPlant::TrueState() const noexcept {
  return core::MotorState{
      {x_[0], x_[1], x_[2]}, x_[3], static_cast<double>(turns_) * kTwoPi + x_[MotorOde::kTheta]};
}

core::Measurement MotorPlant::Sample() noexcept { return noise_.Apply(t_s_, TrueState()); }

void MotorPlant::RestartNoiseStatistics() noexcept { noise_.RestartStatistics(); }

IntegratorCounters MotorPlant::Counters() const noexcept {
  return VisitIntegrator(integrator_,
                         [](const auto& integrator) noexcept { return integrator.Counters(); });
}

int MotorPlant::LastIntegratorFlag() const noexcept {
  return VisitIntegrator(integrator_,
                         [](const auto& integrator) noexcept { return integrator.LastFlag(); });
}

std::optional<EnergyLedger> MotorPlant::Energy() const noexcept {
  if (!config_.track_energy) return std::nullopt;
  return EnergyLedger{x_[MotorOde::kInputEnergy], x_[MotorOde::kCopperEnergy],
                      x_[MotorOde::kLoadEnergy]};
}

}  // namespace bldc::plant
