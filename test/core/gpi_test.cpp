#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <utility>

#include "../support/rk4_motor.hpp"
#include "bldc/core/current_gpi.hpp"
#include "bldc/core/excitation.hpp"
#include "bldc/core/gpi_gains.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/core/reference.hpp"
#include "bldc/core/velocity_gpi.hpp"

namespace bldc::core {
namespace {

/// Solution of ë + c1·ė + c0·e = 0 with e(0) = e0, ė(0) = de0 (roots may be complex).
double SecondOrderResponse(const GpiGains& g, double e0, double de0, double t) {
  using C = std::complex<double>;
  const C disc = std::sqrt(C(g.c1 * g.c1 - 4.0 * g.c0, 0.0));
  const C s1 = (-g.c1 + disc) / 2.0, s2 = (-g.c1 - disc) / 2.0;
  if (std::abs(s1 - s2) < 1e-9) return (e0 + (de0 - s1.real() * e0) * t) * std::exp(s1.real() * t);
  const C b = (C(de0) - s1 * e0) / (s2 - s1);
  const C a = C(e0) - b;
  return (a * std::exp(s1 * t) + b * std::exp(s2 * t)).real();
}

TEST(GainsFromDamping, GivesThePapersOuterAndInnerGains) {
  const GpiGains outer = GainsFromDamping(1.0, 100.0);
  EXPECT_DOUBLE_EQ(outer.c1, 200.0);
  EXPECT_DOUBLE_EQ(outer.c0, 1e4);
  const GpiGains inner = GainsFromDamping(4.0, 300.0);
  EXPECT_DOUBLE_EQ(inner.c1, 2400.0);
  EXPECT_DOUBLE_EQ(inner.c0, 9e4);
  EXPECT_FALSE(ValidateDamping("velocity", 0.0, 100.0).empty());
  EXPECT_FALSE(ValidateDamping("velocity", 1.0, NAN).empty());
}

class VelocityErrorDynamics : public ::testing::TestWithParam<double> {};

TEST_P(VelocityErrorDynamics, FollowTheDesignedCharacteristicPolynomialWithExactParameters) {
  // Ideal inner loop: J·dω/dt = 2·ep·Ip − τL (29). The tracking error must obey
  // ë + k1·ė + k0·e = 0 (32) whatever the constant load.
  const double ep = 0.5128, J = 2e-4, tau_load = 0.01;
  VelocityLoopConfig cfg;
  cfg.zeta = GetParam();
  VelocityGpi loop(cfg);
  loop.SetEpOverJ(ep / J);
  const ReferenceSample ref{100.0, 0.0, 0.0};
  double omega = 80.0;
  const double dt = 1e-6;
  const double e0 = omega - ref.omega_rad_s;
  const double de0 = -loop.gains().c1 * e0 - tau_load / J;
  double worst = 0.0;
  for (int n = 0; n < 60000; ++n) {
    const double t = n * dt;
    worst = std::max(
        worst, std::abs((omega - ref.omega_rad_s) - SecondOrderResponse(loop.gains(), e0, de0, t)));
    const VelocityLoopOutput out = loop.Step(ref, omega, 0.0, dt);
    ASSERT_FALSE(out.saturated);
    omega += dt * (2.0 * ep * out.ip_A - tau_load) / J;
  }
  EXPECT_LT(worst, 2e-3 * std::abs(e0) + 0.01);
}

INSTANTIATE_TEST_SUITE_P(Damping, VelocityErrorDynamics, ::testing::Values(1.0, 0.5, 2.0));

TEST(VelocityGpi, IpDerivativeIsExactWhenTheModelTorqueIsSupplied) {
  const double ep = 0.5128, J = 2e-4, tau_load = 0.01;
  VelocityGpi loop;
  loop.SetEpOverJ(ep / J);
  ReferenceConfig rc;
  rc.paper.t1_s = 0.001;
  rc.paper.t2_s = 0.002;
  double omega = 100.0, ip = 0.0;
  const double dt = 1e-6;
  double prev_ip = 0.0, prev_dip = 0.0, worst = 0.0, scale = 0.0;
  for (int n = 0; n < 300000; ++n) {
    const double t = n * dt;
    // Ideal current tracking: ik = Ip·iS(θk) so τu = Σ e·i = −2·Ip (previous command).
    const VelocityLoopOutput out = loop.Step(EvaluateReference(rc, t), omega, -2.0 * ip, dt);
    if (n > 200000) {
      worst = std::max(worst, std::abs((out.ip_A - prev_ip) / dt - prev_dip));
      scale = std::max(scale, std::abs(prev_dip));
    }
    prev_ip = out.ip_A;
    prev_dip = out.dip_dt_A_s;
    ip = out.ip_A;
    omega += dt * (2.0 * ep * ip - tau_load) / J;
  }
  ASSERT_GT(scale, 10.0);
  EXPECT_LT(worst, 1e-2 * scale);
}

TEST(VelocityGpi, ClampsIpAtTheCurrentLimitAndFreezesTheIntegrator) {
  VelocityLoopConfig cfg;
  cfg.ip_limit_A = 10.0;
  VelocityGpi loop(cfg);
  loop.SetEpOverJ(0.5128 / 2e-4);
  const ReferenceSample ref{1000.0, 0.0, 0.0};
  for (int n = 0; n < 1000; ++n) {
    const VelocityLoopOutput out = loop.Step(ref, 0.0, 0.0, 1e-4);
    EXPECT_DOUBLE_EQ(out.ip_A, 10.0);
    EXPECT_TRUE(out.saturated);
    EXPECT_DOUBLE_EQ(out.dip_dt_A_s, 0.0);
  }
  EXPECT_DOUBLE_EQ(loop.integral_rad(), 0.0) << "integrator wound up while clamped";
  // Once the speed overshoots, the loop leaves the clamp at once (no stored wind-up).
  const VelocityLoopOutput out = loop.Step(ref, 1005.0, 0.0, 1e-4);
  EXPECT_FALSE(out.saturated);
  EXPECT_LT(out.ip_A, 0.0);
  const VelocityLoopOutput neg = loop.Step({-1000.0, 0.0, 0.0}, 0.0, 0.0, 1e-4);
  EXPECT_DOUBLE_EQ(neg.ip_A, -10.0);
}

class CurrentErrorDynamics : public ::testing::TestWithParam<double> {};

TEST_P(CurrentErrorDynamics, FollowTheDesignedCharacteristicPolynomialWithExactParameters) {
  const MotorParams motor = PaperMotor();
  CurrentLoopConfig cfg;
  cfg.zeta = GetParam();
  CurrentGpi loop(cfg);
  loop.SetParams(motor);
  const double omega = 150.0;
  PhaseArray i{0.0, 0.0, 0.0};
  const PhaseArray i_ref{5.0, -5.0, 0.0};
  const double dt = 1e-7;
  double worst = 0.0;
  for (int n = 0; n < 30000; ++n) {
    const double t = n * dt;
    const PhaseArray e = BackEmfShapes(omega * t);
    for (std::size_t k = 0; k < 3; ++k) {
      const double e0 = -i_ref[k];
      const double de0 = -loop.gains().c1 * e0;
      worst = std::max(worst,
                       std::abs((i[k] - i_ref[k]) - SecondOrderResponse(loop.gains(), e0, de0, t)));
    }
    const CurrentLoopOutput out = loop.Step(i_ref, {0.0, 0.0, 0.0}, i, omega, e, dt);
    for (std::size_t k = 0; k < 3; ++k) {
      ASSERT_FALSE(out.saturated[k]);
      i[k] += dt * (motor.ep_Nm_A * omega * e[k] - motor.Rs_Ohm * i[k] + out.u_V[k]) / motor.L_H;
    }
  }
  EXPECT_LT(worst, 5e-3);
}

INSTANTIATE_TEST_SUITE_P(Damping, CurrentErrorDynamics, ::testing::Values(4.0, 1.0, 0.7));

TEST(CurrentGpi, ClampsEachPhaseVoltageAtTheBusLimitAndFreezesItsIntegrator) {
  CurrentLoopConfig cfg;
  cfg.voltage_limit_V = 200.0;
  CurrentGpi loop(cfg);
  loop.SetParams(PaperMotor());
  CurrentLoopOutput out;
  for (int n = 0; n < 100; ++n) {
    out = loop.Step({100.0, -100.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.0, {0.0, 0.0, 0.0},
                    1e-4);
    EXPECT_DOUBLE_EQ(out.u_V[0], 200.0);
    EXPECT_DOUBLE_EQ(out.u_V[1], -200.0);
    EXPECT_TRUE(out.saturated[0]);
    EXPECT_TRUE(out.saturated[1]);
    EXPECT_FALSE(out.saturated[2]);
  }
  EXPECT_DOUBLE_EQ(out.integral_As[0], 0.0);
  EXPECT_DOUBLE_EQ(out.integral_As[1], 0.0);
}

TEST(Reference, FollowsThePapersTrajectoryAndItsDerivatives) {
  const ReferenceConfig rc;
  EXPECT_EQ(EvaluateReference(rc, 0.0).omega_rad_s, 300.0);
  EXPECT_EQ(EvaluateReference(rc, 0.2499).omega_rad_s, 300.0);
  EXPECT_EQ(EvaluateReference(rc, 0.25).omega_rad_s, 100.0);
  EXPECT_EQ(EvaluateReference(rc, 0.5).omega_rad_s, 100.0);
  EXPECT_NEAR(EvaluateReference(rc, 0.5 + std::numbers::pi / 40).omega_rad_s, 360.0, 1e-9);
  EXPECT_NEAR(EvaluateReference(rc, 0.5 + 3 * std::numbers::pi / 40).omega_rad_s, -160.0, 1e-9);
  for (int k = 0; 0.51 + 0.013 * k < 1.0; ++k) {
    const double t = 0.51 + 0.013 * k;
    const ReferenceSample a = EvaluateReference(rc, t), b = EvaluateReference(rc, t + 1e-7);
    EXPECT_NEAR((b.omega_rad_s - a.omega_rad_s) / 1e-7, a.domega_rad_s2, 1e-3 * 5200);
    EXPECT_NEAR((b.domega_rad_s2 - a.domega_rad_s2) / 1e-7, a.ddomega_rad_s3, 1e-3 * 104000);
  }
  ReferenceConfig bad;
  bad.paper.t2_s = 0.1;
  EXPECT_NE(ValidateReference(bad).Message().find("t1_s"), std::string::npos);
}

TEST(IdentificationExcitation, PaperModeIsExactlyEquation38) {
  ExcitationConfig cfg;
  cfg.mode = ExcitationMode::kPaperOpenLoop;
  IdentificationExcitation x(cfg);
  for (int k = 0; 1.7e-4 * k < 0.05; ++k) {
    const double t = 1.7e-4 * k;
    const PhaseArray u = x.Step(t, {50.0, 50.0, 50.0}, 0.0, 1e-4);
    EXPECT_DOUBLE_EQ(u[0], 70.0 * BackEmfShape(600.0 * t));
    EXPECT_DOUBLE_EQ(u[1], 70.0 * BackEmfShape(600.0 * t - 2.0 * std::numbers::pi / 3.0));
    EXPECT_DOUBLE_EQ(u[2], 70.0 * BackEmfShape(600.0 * t - 4.0 * std::numbers::pi / 3.0));
  }
}

TEST(IdentificationExcitation, TurnsTheFieldBackAtItsFractionOfAPlannedIdentification) {
  ExcitationConfig cfg;
  cfg.mode = ExcitationMode::kPaperOpenLoop;  // no fold-back: the voltages are (38)'s shape
  cfg.reversal_fraction = 0.4;
  IdentificationExcitation x(cfg);
  x.Reset(0.05);
  EXPECT_NEAR(x.reversal_s(), 0.02, 1e-15);
  for (int k = 0; k < 500; ++k) {
    const double t = 1e-4 * k;
    const double field = t < 0.02 ? 600.0 * t : 600.0 * (0.04 - t);  // forward, then back
    const PhaseArray u = x.Step(t, {0.0, 0.0, 0.0}, 0.0, 1e-4);
    for (std::size_t p = 0; p < 3; ++p) {
      EXPECT_NEAR(u[p], 70.0 * BackEmfShape(field - kPhaseShift_rad[p]), 1e-9) << "t = " << t;
    }
  }
  // Continuous at the reversal: the field's angle turns, it does not jump.
  x.Reset(0.05);
  const PhaseArray before = x.Step(0.02 - 1e-9, {0.0, 0.0, 0.0}, 0.0, 1e-4);
  const PhaseArray after = x.Step(0.02 + 1e-9, {0.0, 0.0, 0.0}, 0.0, 1e-4);
  for (std::size_t p = 0; p < 3; ++p) EXPECT_NEAR(before[p], after[p], 1e-3);

  x.Reset();  // open-ended: no end to take a fraction of, so (38) throughout
  EXPECT_TRUE(std::isinf(x.reversal_s()));
  cfg.reversal_fraction = 0.0;  // never: (38) as printed
  IdentificationExcitation never(cfg);
  never.Reset(0.05);
  EXPECT_TRUE(std::isinf(never.reversal_s()));
  EXPECT_DOUBLE_EQ(never.Step(0.04, {0.0, 0.0, 0.0}, 0.0, 1e-4)[0],
                   70.0 * BackEmfShape(600.0 * 0.04));

  for (const double bad_fraction : {-0.1, 1.0, std::nan("")}) {
    ExcitationConfig bad;
    bad.reversal_fraction = bad_fraction;
    EXPECT_NE(ValidateExcitation(bad).Message().find("excitation.reversal_fraction"),
              std::string::npos)
        << bad_fraction;
  }
}

TEST(IdentificationExcitation, CurrentLimitedModeFoldsBackWhenACurrentExceedsItsThreshold) {
  IdentificationExcitation x;  // default: current limited, 10 A, fold back above 6 A
  const double g0 = x.gain();
  x.Step(0.0, {1.0, 0.0, 0.0}, 0.0, 1e-4);
  EXPECT_GT(x.gain(), g0);  // recovers while below the threshold
  const double before = x.gain();
  x.Step(1e-4, {0.0, -12.0, 0.0}, 0.0, 1e-4);
  EXPECT_NEAR(x.gain(), before * 6.0 / 12.0, 1e-12);
  for (int n = 0; n < 1000; ++n) x.Step(2e-4, {0.0, 100.0, 0.0}, 0.0, 1e-4);
  EXPECT_DOUBLE_EQ(x.gain(), ExcitationConfig{}.min_gain);
  ExcitationConfig bad;
  bad.foldback_fraction = 1.5;
  EXPECT_NE(ValidateExcitation(bad).Message().find("foldback_fraction"), std::string::npos);
}

// What a commutated identification part does to the motor: the most travel, the peak true
// current and the speed at the end.
struct CommutatedRun {
  double travel_rad = 0.0;
  double peak_A = 0.0;
  double end_omega_rad_s = 0.0;
  double omega_max_rad_s = 0.0;
};

CommutatedRun RunCommutated(const MotorParams& motor, double amplitude_V, double period_s) {
  ExcitationConfig cfg;
  cfg.amplitude_V = amplitude_V;
  cfg.commutation_fraction = 0.5;
  IdentificationExcitation x(cfg);
  x.Reset(0.05);
  MotorStateVector s{};
  PhaseArray u{0.0, 0.0, 0.0};
  CommutatedRun out;
  const int samples = static_cast<int>(std::lround(0.05 / period_s));
  for (int k = 0; k < samples; ++k) {
    const double t = k * period_s;
    const MotorState m = FromVector(s);
    for (double i : m.i_A) out.peak_A = std::max(out.peak_A, std::abs(i));
    out.travel_rad = std::max(out.travel_rad, m.theta_rad);
    out.omega_max_rad_s = std::max(out.omega_max_rad_s, std::abs(m.omega_rad_s));
    // A 12-bit encoder's reading, as the drive sees it.
    const double count = 2.0 * std::numbers::pi / 4096.0;
    u = x.Step(t, m.i_A, std::floor(m.theta_rad / count) * count, period_s);
    test::Rk4Advance(motor, s, u, 0.01, period_s, 20);
  }
  out.end_omega_rad_s = FromVector(s).omega_rad_s;
  return out;
}

TEST(IdentificationExcitation, ItsCommutatedPartTurnsTheRotorAndBrakesItWithinTheCurrentLimit) {
  ExcitationConfig cfg;
  cfg.commutation_fraction = 0.5;
  IdentificationExcitation x(cfg);
  x.Reset(0.05);
  EXPECT_NEAR(x.commutation_s(), 0.025, 1e-15);
  x.Reset();  // open-ended: never commutated
  EXPECT_TRUE(std::isinf(x.commutation_s()));
  cfg.mode = ExcitationMode::kPaperOpenLoop;  // (38) exactly: never commutated
  IdentificationExcitation paper(cfg);
  paper.Reset(0.05);
  EXPECT_TRUE(std::isinf(paper.commutation_s()));

  // The paper's motor and a large slow one (J 10×, ep 2×): the rotor turns through hundreds of
  // counts, the current stays below the limit through the turn to braking, and the rotor ends
  // near rest (a few percent of its top speed).
  const MotorParams large{0.1, 1.2e-3, 1.0, 2.0e-3};
  for (const double period_s : {1e-4, 2.5e-4}) {
    for (const auto& [motor, amplitude_V] :
         {std::pair{PaperMotor(), 70.0}, std::pair{large, 40.0}}) {
      const CommutatedRun r = RunCommutated(motor, amplitude_V, period_s);
      EXPECT_GT(r.travel_rad, 0.3) << motor.J_kgm2 << " " << period_s;
      EXPECT_LT(r.peak_A, 10.0) << motor.J_kgm2 << " " << period_s;
      EXPECT_LT(std::abs(r.end_omega_rad_s), 0.1 * r.omega_max_rad_s)
          << motor.J_kgm2 << " " << period_s;
    }
  }

  for (const double bad_fraction : {-0.1, 1.0, std::nan("")}) {
    ExcitationConfig bad;
    bad.commutation_fraction = bad_fraction;
    EXPECT_NE(ValidateExcitation(bad).Message().find("excitation.commutation_fraction"),
              std::string::npos)
        << bad_fraction;
  }
  ExcitationConfig bad;
  bad.current_loop_gain = 0.0;
  EXPECT_NE(ValidateExcitation(bad).Message().find("excitation.current_loop_gain"),
            std::string::npos);
}

}  // namespace
}  // namespace bldc::core
