#include "bldc/core/motor_model.hpp"

namespace bldc::core {

MotorStateVector ToVector(const MotorState& s) noexcept {
  return {s.i_A[0], s.i_A[1], s.i_A[2], s.omega_rad_s, s.theta_rad};
}

MotorState FromVector(const MotorStateVector& x) noexcept {
  return MotorState{{x[0], x[1], x[2]}, x[3], x[4]};
}

MotorStateVector MotorDerivatives(const MotorParams& p, const MotorStateVector& x,
                                  const PhaseArray& u_V, double tau_load_Nm) noexcept {
  const double omega = x[3];
  const PhaseArray e = BackEmfShapes(x[4]);
  MotorStateVector dx{};
  for (int k = 0; k < 3; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    dx[ku] = (p.ep_Nm_A * omega * e[ku] - p.Rs_Ohm * x[ku] + u_V[ku]) / p.L_H;
  }
  dx[3] = (-p.ep_Nm_A * TorqueCurrent(e, {x[0], x[1], x[2]}) - tau_load_Nm) / p.J_kgm2;
  dx[4] = omega;
  return dx;
}

MotorJacobian MotorDerivativesJacobian(const MotorParams& p, const MotorStateVector& x) noexcept {
  MotorJacobian jac{};
  const double omega = x[3];
  double dtau_dtheta = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double thk = x[4] - kPhaseShift_rad[k];
    const double e = BackEmfShape(thk);
    const double de = BackEmfShapeSlope(thk);
    jac[k][k] = -p.Rs_Ohm / p.L_H;
    jac[k][3] = p.ep_Nm_A * e / p.L_H;
    jac[k][4] = p.ep_Nm_A * omega * de / p.L_H;
    jac[3][k] = -p.ep_Nm_A * e / p.J_kgm2;
    dtau_dtheta += de * x[k];
  }
  jac[3][4] = -p.ep_Nm_A * dtau_dtheta / p.J_kgm2;
  jac[4][3] = 1.0;
  return jac;
}

double StoredEnergy_J(const MotorParams& p, const MotorState& s) noexcept {
  const double i2 = s.i_A[0] * s.i_A[0] + s.i_A[1] * s.i_A[1] + s.i_A[2] * s.i_A[2];
  return 0.5 * p.L_H * i2 + 0.5 * p.J_kgm2 * s.omega_rad_s * s.omega_rad_s;
}

double InputPower_W(const MotorState& s, const PhaseArray& u_V) noexcept {
  return u_V[0] * s.i_A[0] + u_V[1] * s.i_A[1] + u_V[2] * s.i_A[2];
}

double CopperLoss_W(const MotorParams& p, const MotorState& s) noexcept {
  return p.Rs_Ohm * (s.i_A[0] * s.i_A[0] + s.i_A[1] * s.i_A[1] + s.i_A[2] * s.i_A[2]);
}

double LoadPower_W(const MotorState& s, double tau_load_Nm) noexcept {
  return tau_load_Nm * s.omega_rad_s;
}

}  // namespace bldc::core
