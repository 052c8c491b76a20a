#pragma once
/// The motor model (1)–(5) of bldc::core as an OdeSystem for CvodeIntegrator, with the inputs
/// held constant between calls to SetInputs (zero-order hold), an optional rotor lock and an
/// optional energy ledger.

#include <utility>

#include "bldc/core/motor_model.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/parameter_schedule.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/plant/cvode_integrator.hpp"
#include "bldc/plant/load_profile.hpp"

namespace bldc::plant {

/// State layout: x = [i1, i2, i3, ω, θ] (core::MotorStateVector) and, with the ledger,
/// [E_in, E_cu, E_load] [J]:
///   L·dik/dt = ep·ω·e(θk) − Rs·ik + uk,  J·dω/dt = −ep·Σk e(θk)·ik − τL,  dθ/dt = ω,  (1)–(5)
///   dE_in/dt = Σk uk·ik,  dE_cu/dt = Rs·Σk ik²,  dE_load/dt = τL·ω,
/// where τL = τa + τf(ω): the active torque τa held by SetInputs and the friction
/// (FrictionModel, a smooth function of ω, so E_load includes the friction losses).
/// Since the coupling is lossless, ΔStoredEnergy = E_in − E_cu − E_load exactly; the ledger
/// lets a test (or a report) check the integration against that identity. (Not with a
/// schedule of L or J: changing them changes the stored energy without a power term here.)
/// With a ParameterSchedule the parameters are those of the schedule at the integrator's time
/// t (a ramp inside the segment) with its steps taken as at the segment's start (SetSegment),
/// and the scheduled load is added to the active torque while that acts.
/// With the rotor locked dω/dt = 0 (the lock absorbs the torque; start it at ω = 0).
/// Derivatives and Jacobian never fail (they return 0); the integrator checks finiteness.
class MotorOde final : public OdeSystem {
 public:
  static constexpr int kOmega = 3;  ///< index of ω (core::ToVector's layout: i1, i2, i3, ω, θ)
  static constexpr int kTheta = 4;  ///< index of θ
  static constexpr int kLedgerSize = 3;
  static constexpr int kInputEnergy = core::kMotorStateSize;       ///< index of E_in
  static constexpr int kCopperEnergy = core::kMotorStateSize + 1;  ///< index of E_cu
  static constexpr int kLoadEnergy = core::kMotorStateSize + 2;    ///< index of E_load
  static constexpr int kMaxSize = core::kMotorStateSize + kLedgerSize;

  /// `params` must satisfy core::ValidateMotorParams (the plant checks it).
  MotorOde(const core::MotorParams& params, bool lock_rotor, bool track_energy,
           const FrictionModel& friction = {}) noexcept;

  /// Holds u_V [V] and the active load torque tau_load_Nm [N·m] until the next call. Call it only
  /// between integration segments, followed by CvodeIntegrator::Reinit.
  void SetInputs(const core::PhaseArray& u_V, double tau_load_Nm) noexcept;

  /// The parameter schedule (a copy; empty: the constant parameters). Set-up only: allocates.
  void SetSchedule(core::ParameterSchedule schedule) { schedule_ = std::move(schedule); }
  /// The segment about to be integrated: ramps are evaluated at t clamped to
  /// [ramp_from_s, ramp_to_s] (an integrator may probe past its end), steps as at steps_at_s;
  /// load_acts: the scheduled load torque acts (it follows the active torque's rule). Between
  /// segments only, like SetInputs.
  void SetSegment(double ramp_from_s, double ramp_to_s, double steps_at_s,
                  bool load_acts) noexcept {
    ramp_from_s_ = ramp_from_s;
    ramp_to_s_ = ramp_to_s;
    steps_at_s_ = steps_at_s;
    schedule_load_acts_ = load_acts;
  }

  /// Open phases (power stage off): no current can flow, so the currents' derivatives are
  /// zero; the caller zeroes the current states when it opens them. Between segments only.
  void SetPhasesOpen(bool open) noexcept { phases_open_ = open; }
  bool phases_open() const noexcept { return phases_open_; }

  int Size() const noexcept override;
  int Derivatives(double t_s, const double* x, double* dxdt) noexcept override;
  int Jacobian(double t_s, const double* x, DenseMatrixRef jac) noexcept override;

  /// τL = τa + τf(ω) at speed omega_rad_s [N·m], with the schedule at plant time t_s.
  double LoadTorque_Nm(double t_s, double omega_rad_s) const noexcept;

 private:
  /// The parameters and the active torque at integrator time t_s.
  core::MotorParams ParamsAt(double t_s) const noexcept;
  double ActiveTorqueAt(double t_s) const noexcept;
  double RampTime(double t_s) const noexcept;

  core::ParameterSchedule schedule_;
  double ramp_from_s_ = 0.0;
  double ramp_to_s_ = 0.0;
  double steps_at_s_ = 0.0;
  bool schedule_load_acts_ = false;
  core::MotorParams params_;
  bool lock_rotor_;
  bool track_energy_;
  bool phases_open_ = false;
  FrictionModel friction_;
  core::PhaseArray u_V_{0.0, 0.0, 0.0};
  double tau_load_Nm_ = 0.0;
};

}  // namespace bldc::plant
