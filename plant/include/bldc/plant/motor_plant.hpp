#pragma once
/// The simulated motor: equations (1)–(5) integrated by CVODE under a zero-order-hold input,
/// with a load profile and measurement noise. Stands in for the real motor behind the drive.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/plant/cvode_integrator.hpp"
#include "bldc/plant/load_profile.hpp"
#include "bldc/plant/motor_ode.hpp"
#include "bldc/plant/noise_model.hpp"
#include "bldc/plant/status.hpp"

namespace bldc::plant {

/// Default CVODE tolerances. Measured at a 100 µs period against rtol = atol = 1e-12: on the
/// paper's 50 ms identification input the largest state error is ~7e-6 of the signal's RMS
/// (1e-6: ~1e-4; 1e-8: ~5e-7), the locked-rotor RL step is within 1e-5 of U/R, and the energy
/// balance closes to ~5e-6 of the throughput; the cost is ~20 BDF steps, ~33 RHS and one
/// Jacobian evaluation per period (1e-6: ~15 steps). Most steps go into re-climbing the BDF
/// order after the Reinit at each period start, so tolerances change the cost only mildly.
inline constexpr double kDefaultRtol = 1e-7;
inline constexpr double kDefaultAtol = 1e-7;

struct PlantConfig {
  core::MotorParams params{};   ///< motor parameters, see core::ValidateMotorParams
  LoadProfile load{};           ///< load torque τL(t) [N·m]
  NoiseConfig noise{};          ///< measurement noise of Sample()
  core::MotorState initial{};   ///< state at t = 0
  double rtol = kDefaultRtol;   ///< CVODE relative tolerance, in (0, 1)
  /// CVODE absolute tolerance, > 0, applied to every state in its SI unit (A, rad/s, rad, and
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
/// Each period (and each load-step segment inside it) starts with CvodeIntegrator::Reinit:
/// the input jumps there, so di/dt jumps, and a BDF history reaching back across the jump
/// fails error tests until CVODE has cut order and step itself (measured: more steps per
/// period than restarting, and CV_ERR_FAILURE at rtol 1e-7).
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

  /// The noise-free state at Time_s(); θ unwrapped [rad].
  core::MotorState TrueState() const noexcept;
  /// Plant time [s], the sum of the periods stepped.
  double Time_s() const noexcept { return t_s_; }
  /// A measurement at Time_s(): the true state plus the configured noise.
  core::Measurement Sample() noexcept;
  /// Starts a new RMS window of the SNR noise (NoiseModel::RestartStatistics).
  void RestartNoiseStatistics() noexcept;

  /// τL at Time_s() [N·m].
  double LoadTorque_Nm() const noexcept { return config_.load.TorqueAt(t_s_); }
  /// Energy integrals since construction, nullopt unless PlantConfig::track_energy.
  std::optional<EnergyLedger> Energy() const noexcept;
  /// Integrator work since construction.
  IntegratorCounters Counters() const noexcept { return integrator_.Counters(); }
  /// Raw CVODE flag of the last failure (diagnostics, see CvodeIntegrator::LastFlag).
  int LastCvodeFlag() const noexcept { return integrator_.LastFlag(); }

  const PlantConfig& Config() const noexcept { return config_; }

 private:
  using StateArray = std::array<double, MotorOde::kMaxSize>;

  PlantConfig config_;
  NoiseModel noise_;
  std::unique_ptr<MotorOde> ode_;  // on the heap: the integrator keeps a pointer to it
  int n_;
  StateArray x_{};                 // integrator state, θ wrapped to [−π, π]
  std::int64_t turns_ = 0;         // whole revolutions taken out of θ
  double t_s_ = 0.0;
  CvodeIntegrator integrator_;
};

}  // namespace bldc::plant
