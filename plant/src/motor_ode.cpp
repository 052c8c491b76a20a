#include "bldc/plant/motor_ode.hpp"

#include <algorithm>

namespace bldc::plant {
namespace {

core::MotorStateVector MotorPart(const double* x) noexcept {
  return {x[0], x[1], x[2], x[MotorOde::kOmega], x[MotorOde::kTheta]};
}
}  // namespace

MotorOde::MotorOde(const core::MotorParams& params, bool lock_rotor, bool track_energy,
                   const FrictionModel& friction) noexcept
    : params_(params), lock_rotor_(lock_rotor), track_energy_(track_energy), friction_(friction) {}

double MotorOde::RampTime(double t_s) const noexcept {
  return std::clamp(t_s, ramp_from_s_, std::max(ramp_from_s_, ramp_to_s_));
}

core::MotorParams MotorOde::ParamsAt(double t_s) const noexcept {
  // Without a schedule exactly the constant parameters: unscheduled runs stay bit for bit.
  if (schedule_.empty()) return params_;
  const double tr = RampTime(t_s);
  return {params_.Rs_Ohm * schedule_.ValueAt(core::ScheduledParam::kRs, tr, steps_at_s_),
          params_.L_H * schedule_.ValueAt(core::ScheduledParam::kL, tr, steps_at_s_),
          params_.ep_Nm_A * schedule_.ValueAt(core::ScheduledParam::kEp, tr, steps_at_s_),
          params_.J_kgm2 * schedule_.ValueAt(core::ScheduledParam::kJ, tr, steps_at_s_)};
}

double MotorOde::ActiveTorqueAt(double t_s) const noexcept {
  if (schedule_.empty() || !schedule_load_acts_) return tau_load_Nm_;
  return tau_load_Nm_ + schedule_.ValueAt(core::ScheduledParam::kLoad, RampTime(t_s), steps_at_s_);
}

double MotorOde::LoadTorque_Nm(double t_s, double omega_rad_s) const noexcept {
  // Without friction exactly the held torque: the paper's runs stay bit for bit as they were.
  const double active_Nm = ActiveTorqueAt(t_s);
  return friction_.enabled() ? active_Nm + friction_.Torque_Nm(omega_rad_s) : active_Nm;
}

void MotorOde::SetInputs(const core::PhaseArray& u_V, double tau_load_Nm) noexcept {
  u_V_ = u_V;
  tau_load_Nm_ = tau_load_Nm;
}

int MotorOde::Size() const noexcept { return track_energy_ ? kMaxSize : core::kMotorStateSize; }

int MotorOde::Derivatives(double t_s, const double* x, double* dxdt) noexcept {
  const core::MotorParams p = ParamsAt(t_s);
  const double tau_load_Nm = LoadTorque_Nm(t_s, x[kOmega]);
  const core::MotorStateVector d = core::MotorDerivatives(p, MotorPart(x), u_V_, tau_load_Nm);
  for (std::size_t k = 0; k < d.size(); ++k) dxdt[k] = d[k];
  if (lock_rotor_) dxdt[kOmega] = 0.0;
  if (phases_open_) dxdt[0] = dxdt[1] = dxdt[2] = 0.0;
  if (track_energy_) {
    double p_in_W = 0.0;
    double i2_A2 = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
      p_in_W += u_V_[k] * x[k];
      i2_A2 += x[k] * x[k];
    }
    dxdt[kInputEnergy] = p_in_W;
    dxdt[kCopperEnergy] = p.Rs_Ohm * i2_A2;
    dxdt[kLoadEnergy] = tau_load_Nm * x[kOmega];
  }
  return 0;
}

int MotorOde::Jacobian(double t_s, const double* x, DenseMatrixRef jac) noexcept {
  const core::MotorParams p = ParamsAt(t_s);
  const core::MotorJacobian j = core::MotorDerivativesJacobian(p, MotorPart(x));
  for (int r = 0; r < core::kMotorStateSize; ++r) {
    if (lock_rotor_ && r == kOmega) continue;
    if (phases_open_ && r < 3) continue;
    for (int c = 0; c < core::kMotorStateSize; ++c) {
      jac(r, c) = j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
    }
  }
  if (friction_.enabled() && !lock_rotor_) {
    jac(kOmega, kOmega) -= friction_.Slope_Nm_s(x[kOmega]) / p.J_kgm2;
  }
  if (track_energy_) {
    for (int k = 0; k < 3; ++k) {
      jac(kInputEnergy, k) = u_V_[static_cast<std::size_t>(k)];
      jac(kCopperEnergy, k) = 2.0 * p.Rs_Ohm * x[k];
    }
    jac(kLoadEnergy, kOmega) = friction_.enabled() ? LoadTorque_Nm(t_s, x[kOmega]) +
                                                         friction_.Slope_Nm_s(x[kOmega]) * x[kOmega]
                                                   : ActiveTorqueAt(t_s);
  }
  return 0;
}

}  // namespace bldc::plant
