#pragma once
/// The simulated motor: equations (1)–(5) integrated by CVODE (or ARKODE ERKStep) under a
/// zero-order-hold input, with a load profile and measurement noise. Stands in for the real
/// motor behind the drive.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/parameter_schedule.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/plant/arkode_integrator.hpp"
#include "bldc/plant/cvode_integrator.hpp"
#include "bldc/plant/load_profile.hpp"
#include "bldc/plant/motor_ode.hpp"
#include "bldc/plant/noise_model.hpp"
#include "bldc/plant/status.hpp"

namespace bldc::plant {

/// Default tolerances of both integrators. Measured at a 100 µs period against CVODE at
/// rtol = atol = 1e-12.
/// CVODE: on the paper's 50 ms identification input the largest state error is ~7e-6 of the
/// signal's RMS (1e-6: ~1e-4; 1e-8: ~5e-7), the locked-rotor RL step is within 1e-5 of U/R,
/// and the energy balance closes to ~5e-6 of the throughput; the cost is ~20 BDF steps, ~33
/// RHS and one Jacobian evaluation per period (1e-6: ~15 steps). Most steps go into
/// re-climbing the BDF order after the Reinit at each period start, so tolerances change the
/// cost only mildly.
/// ARKODE ERK: ~1e-8 of RMS on the paper input and in closed-loop identification, ~1e-7 in
/// closed-loop control; ~1 step (8 RHS) per period, so anything from 1e-5 to 3e-8 costs the
/// same; identified parameters agree with those from the 1e-12 plant to ~1e-9.
inline constexpr double kDefaultRtol = 1e-7;
inline constexpr double kDefaultAtol = 1e-7;

/// Which SUNDIALS integrator advances the plant over each period.
enum class IntegratorKind : std::uint8_t {
  kCvodeBdf = 0,  ///< CVODE BDF, dense Newton, analytic Jacobian: the reference ("cvode")
  /// ARKODE ERKStep, Cash–Karp 5(4) ("arkode-erk") in fixed steps of at most 0.15/ρ (ρ: the
  /// motor's fastest |λ|; one step per 100 µs period on the paper's motor), split at the
  /// corners of e(θ): a restart every period costs a one-step method nothing, so it is ~25×
  /// cheaper than BDF here. The model is not stiff at the
  /// paper's parameters (L/Rs = 4 ms, electromechanical ~1.5 ms, against one ~100 µs step per
  /// period); a motor with L/Rs of a few µs would make it take many steps (kTooMuchWork).
  kArkodeErk = 1,
};

/// "cvode" → kCvodeBdf, "arkode-erk" → kArkodeErk, anything else → nullopt. Never allocates.
std::optional<IntegratorKind> ParseIntegratorKind(std::string_view name) noexcept;
/// The name ParseIntegratorKind accepts ("cvode", "arkode-erk"); "unknown" otherwise.
const char* ToString(IntegratorKind kind) noexcept;

struct PlantConfig {
  core::MotorParams params{};  ///< motor parameters, see core::ValidateMotorParams
  LoadProfile load{};          ///< load torque τL(t) [N·m]
  /// Steps and ramps of the parameters (factors of `params`) and of an added active load.
  core::ParameterSchedule schedule{};
  NoiseConfig noise{};         ///< measurement noise of Sample()
  core::MotorState initial{};  ///< state at t = 0
  /// The integrator; its rtol / atol are the two fields below.
  IntegratorKind integrator = IntegratorKind::kCvodeBdf;
  double rtol = kDefaultRtol;  ///< integrator relative tolerance, in (0, 1)
  /// Integrator absolute tolerance, > 0, applied to every state in its SI unit (A, rad/s, rad, and
  /// J for the energy ledger). The angle is integrated wrapped to [−π, π] (the revolutions are
  /// counted apart), so its error control does not loosen as the rotor turns.
  double atol = kDefaultAtol;
  /// Holds ω at 0 (requires initial.omega_rad_s == 0): bench tests of the electrical part.
  bool lock_rotor = false;
  /// Integrates the energy ledger (input, copper loss, load work) alongside the state.
  bool track_energy = false;
};

/// Returns an empty string if `c` is valid, else a message naming the first bad field and its
/// value (e.g. "params.L_H must be finite and > 0, got 0").
std::string ValidatePlantConfig(const PlantConfig& c);

/// Energy integrals since construction [J] (PlantConfig::track_energy).
struct EnergyLedger {
  double input_J = 0.0;        ///< ∫ Σ uk·ik dt
  double copper_loss_J = 0.0;  ///< ∫ Rs·Σ ik² dt
  double load_J = 0.0;         ///< ∫ τL·ω dt
};

/// Integrates core::MotorDerivatives, eqs. (1)–(5), over each control period with the phase
/// voltages held constant (zero-order hold), with the analytic Jacobian.
///
/// Each period (and each segment inside it: a load step, a scheduled step, a ramp's start or
/// end) starts with CvodeIntegrator::Reinit:
/// the input jumps there, so di/dt jumps, and a BDF history reaching back across the jump
/// fails error tests until CVODE has cut order and step itself (measured: more steps per
/// period than restarting, and CV_ERR_FAILURE at rtol 1e-7). ArkodeErkIntegrator is reset at
/// the same points; with it a segment also gets a step boundary at every corner of e(θ) the
/// rotor passes (an explicit step straddling one can pass its error test 100× off).
///
/// Threading: one thread. Step, Sample and the getters are noexcept and do not allocate.
/// Movable, not copyable.
class MotorPlant {
 public:
  /// Throws std::invalid_argument naming the bad field and value if the config is invalid
  /// (ValidatePlantConfig); std::runtime_error if SUNDIALS cannot be set up.
  explicit MotorPlant(const PlantConfig& config);

  /// Advances exactly one period of period_s [s] with phase voltages u_V [V] held, splitting
  /// the period at load-step times. Returns kOk, or kInvalidInput (non-finite u_V, period not
  /// finite and > 0) or a 2x integrator code; on any failure the state and time are left as
  /// they were before the call (a step is atomic).
  Status Step(const core::PhaseArray& u_V, double period_s) noexcept;

  /// Power stage on/off. Off opens the phases: the currents go to zero at once and stay there
  /// (the free-wheeling diodes conduct only while the back-EMF exceeds the bus voltage, which
  /// the paper's motor never reaches), the voltages passed to Step are ignored and the rotor
  /// coasts against the load (friction only, with LoadActive::kWhileDriven). On (the default)
  /// applies the voltages. Between steps only.
  void SetBridgeEnabled(bool enabled) noexcept;
  bool bridge_enabled() const noexcept { return !ode_->phases_open(); }

  /// The noise-free state at Time_s(); θ unwrapped [rad].
  core::MotorState TrueState() const noexcept;
  /// Plant time [s], the sum of the periods stepped.
  double Time_s() const noexcept { return t_s_; }
  /// A measurement at Time_s(): the true state plus the configured noise.
  core::Measurement Sample() noexcept;
  /// Starts a new RMS window of the SNR noise (NoiseModel::RestartStatistics).
  void RestartNoiseStatistics() noexcept;

  /// τL at Time_s() [N·m]: the active torque with the scheduled one (zero while the bridge is
  /// open, with LoadActive::kWhileDriven) plus the friction at the present speed.
  double LoadTorque_Nm() const noexcept;
  /// The true motor parameters at Time_s(): PlantConfig::params under the schedule (a step at
  /// Time_s() included).
  core::MotorParams TrueParams() const noexcept {
    return config_.schedule.ParamsAt(config_.params, t_s_);
  }
  /// Energy integrals since construction, nullopt unless PlantConfig::track_energy.
  std::optional<EnergyLedger> Energy() const noexcept;
  /// Integrator work since construction.
  IntegratorCounters Counters() const noexcept;
  /// Raw flag of the integrator's last failure (CVODE's CV_*, or ARKODE's ARK_* with
  /// kArkodeErk); 0 if none. Diagnostics, see CvodeIntegrator::LastFlag.
  int LastIntegratorFlag() const noexcept;
  /// Same as LastIntegratorFlag (the older name, from when CVODE was the only integrator).
  int LastCvodeFlag() const noexcept { return LastIntegratorFlag(); }

  const PlantConfig& Config() const noexcept { return config_; }

 private:
  using StateArray = std::array<double, MotorOde::kMaxSize>;

  /// The active torque acting at t_s with the bridge as it is now, without the schedule's
  /// [N·m] (MotorOde adds that, ramps being continuous in time).
  double ActiveTorque_Nm(double t_s) const noexcept;
  /// The active torque (and the scheduled one) act: always, or while the bridge is closed.
  bool ActiveLoadActs() const noexcept;

  PlantConfig config_;
  NoiseModel noise_;
  std::unique_ptr<MotorOde> ode_;  // on the heap: the integrator keeps a pointer to it
  int n_;
  StateArray x_{};          // integrator state, θ wrapped to [−π, π]
  std::int64_t turns_ = 0;  // whole revolutions taken out of θ
  double t_s_ = 0.0;
  std::variant<CvodeIntegrator, ArkodeErkIntegrator> integrator_;  // by config_.integrator
};

}  // namespace bldc::plant
