// Uses the installed bldc::core and bldc::lcm_types as another project would: checks the phase
// profiles' torque identity, identifies the paper's motor from 50 ms of samples of the core's
// own model (integrated here by RK4), and encodes the estimate as a bldc_lcm message.
// Prints one line per check; exit 1 when one fails.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "bldc/core/electrical_identifier.hpp"
#include "bldc/core/excitation.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc_lcm/identified_params_t.hpp"

namespace core = bldc::core;

namespace {

/// Advances x by dt_s with constant voltages in `substeps` RK4 steps of the core's model.
void Rk4(const core::MotorParams& p, core::MotorStateVector& x, const core::PhaseArray& u_V,
         double dt_s, int substeps) {
  const double h = dt_s / substeps;
  const auto step = [&](const core::MotorStateVector& y, double s,
                        const core::MotorStateVector& k) {
    core::MotorStateVector r{};
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = y[i] + s * k[i];
    return core::MotorDerivatives(p, r, u_V, 0.0);
  };
  for (int n = 0; n < substeps; ++n) {
    const core::MotorStateVector zero{};
    const auto k1 = step(x, 0.0, zero);
    const auto k2 = step(x, h / 2, k1);
    const auto k3 = step(x, h / 2, k2);
    const auto k4 = step(x, h, k3);
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
}

bool Check(bool ok, const char* what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what);
  return ok;
}

}  // namespace

int main() {
  bool ok = true;

  // Σk e(θk)·iS(θk) = −2 at every angle (the torque identity behind (28)); half-degree
  // offsets keep the grid off the commutation instants (multiples of 30°).
  double worst = 0.0;
  for (int n = 0; n < 360; ++n) {
    const double theta_rad = (n + 0.5) * 2.0 * 3.141592653589793 / 360.0;
    const double sum =
        core::TorqueCurrent(core::BackEmfShapes(theta_rad), core::CurrentShapes(theta_rad));
    worst = std::fmax(worst, std::fabs(sum + 2.0));
  }
  std::printf("phase profiles: max |sum e*iS + 2| over 360 angles = %.3g\n", worst);
  ok &= Check(worst < 1e-12, "phase profiles");

  // 50 ms at 10 kHz of the paper's motor under the identification input, as the drive does.
  const core::MotorParams motor = core::PaperMotor();
  const double period_s = 1e-4;
  core::ElectricalIdentifier identifier;
  core::IdentificationExcitation excitation{core::ExcitationConfig{}};
  core::MotorStateVector x{};
  core::PhaseArray u_V{0.0, 0.0, 0.0};
  for (int n = 0; n <= 500; ++n) {
    const double t_s = n * period_s;
    const core::MotorState s = core::FromVector(x);
    identifier.Update(t_s, s.i_A, s.omega_rad_s, core::BackEmfShapes(s.theta_rad), u_V);
    u_V = excitation.Step(t_s, s.i_A, s.theta_rad, period_s);
    Rk4(motor, x, u_V, period_s, 10);
  }
  const core::ElectricalEstimate est = identifier.Solve();
  const double err_Rs = est.Rs_Ohm / motor.Rs_Ohm - 1.0;
  const double err_L = est.L_H / motor.L_H - 1.0;
  const double err_ep = est.ep_Nm_A / motor.ep_Nm_A - 1.0;
  std::printf(
      "identified from %d samples: Rs %.6f Ohm (%+.3f %%), L %.6e H (%+.3f %%), "
      "ep %.6f N*m/A (%+.3f %%)\n",
      identifier.samples(), est.Rs_Ohm, 100 * err_Rs, est.L_H, 100 * err_L, est.ep_Nm_A,
      100 * err_ep);
  ok &= Check(est.conditioned && std::fabs(err_Rs) < 0.01 && std::fabs(err_L) < 0.01 &&
                  std::fabs(err_ep) < 0.01,
              "electrical identifier within 1 %");

  // The estimate as the drive publishes it on BLDC_IDENTIFIED_PARAMS, encoded and decoded.
  bldc_lcm::identified_params_t msg{};
  msg.utime = 1;
  msg.sample_utime = 1;
  msg.Rs_Ohm = est.Rs_Ohm;
  msg.L_H = est.L_H;
  msg.ep_Nm_A = est.ep_Nm_A;
  msg.electrical_conditioned = est.conditioned;
  msg.gram_rcond = est.gram_rcond;
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  const int encoded = msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  bldc_lcm::identified_params_t back{};
  const int decoded = back.decode(buf.data(), 0, static_cast<int>(buf.size()));
  std::printf("bldc_lcm::identified_params_t: %d bytes encoded, %d decoded, hash 0x%016llx\n",
              encoded, decoded,
              static_cast<unsigned long long>(bldc_lcm::identified_params_t::getHash()));
  ok &= Check(encoded == static_cast<int>(buf.size()) && decoded == encoded &&
                  back.Rs_Ohm == msg.Rs_Ohm && back.L_H == msg.L_H && back.ep_Nm_A == msg.ep_Nm_A &&
                  back.electrical_conditioned == msg.electrical_conditioned,
              "LCM round trip");
  return ok ? 0 : 1;
}
