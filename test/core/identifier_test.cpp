#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../support/rk4_motor.hpp"
#include "bldc/core/electrical_identifier.hpp"
#include "bldc/core/excitation.hpp"
#include "bldc/core/mechanical_identifier.hpp"
#include "bldc/core/motor_model.hpp"

namespace bldc::core {
namespace {

struct IdentifierRun {
  ElectricalEstimate electrical;
  MechanicalEstimate mechanical;
};

/// Drives the RK4-integrated motor with the paper's open-loop excitation (38) for duration_s,
/// sampling every period_s, and feeds both identifiers with the exact (noise-free) samples.
IdentifierRun RunIdentification(const MotorParams& motor, double tau_load_Nm, double period_s,
                                double duration_s, const ElectricalIdentifierConfig& ecfg = {}) {
  ElectricalIdentifier electrical(ecfg);
  MechanicalIdentifier mechanical;
  ExcitationConfig xcfg;
  xcfg.mode = ExcitationMode::kPaperOpenLoop;
  IdentificationExcitation excitation(xcfg);
  MotorStateVector x{};
  PhaseArray u{0.0, 0.0, 0.0};
  const int samples = static_cast<int>(std::lround(duration_s / period_s));
  for (int n = 0; n <= samples; ++n) {
    const double t = n * period_s;
    const MotorState s = FromVector(x);
    const PhaseArray e = BackEmfShapes(s.theta_rad);
    electrical.Update(t, s.i_A, s.omega_rad_s, e, u);
    mechanical.Update(t, s.omega_rad_s, TorqueCurrent(e, s.i_A));
    u = excitation.Step(t, s.i_A, s.theta_rad, period_s);
    test::Rk4Advance(motor, x, u, tau_load_Nm, period_s, 10);
  }
  return {electrical.Solve(), mechanical.Solve()};
}

double RelErr(double estimate, double truth) { return std::abs(estimate / truth - 1.0); }

TEST(ElectricalIdentifier, RecoversExactParametersFromFinelySampledNoiseFreeData) {
  const MotorParams motor = PaperMotor();
  const IdentifierRun run = RunIdentification(motor, 0.01, 1e-6, 0.05);
  ASSERT_TRUE(run.electrical.conditioned);
  EXPECT_LT(RelErr(run.electrical.Rs_Ohm, motor.Rs_Ohm), 1e-5);
  EXPECT_LT(RelErr(run.electrical.L_H, motor.L_H), 1e-5);
  EXPECT_LT(RelErr(run.electrical.ep_Nm_A, motor.ep_Nm_A), 1e-5);
}

TEST(ElectricalIdentifier, StaysWithinAFractionOfAPercentAtTheDrivesTenKilohertzSampling) {
  const MotorParams motor = PaperMotor();
  const IdentifierRun run = RunIdentification(motor, 0.01, 1e-4, 0.05);
  ASSERT_TRUE(run.electrical.conditioned);
  EXPECT_LT(RelErr(run.electrical.Rs_Ohm, motor.Rs_Ohm), 2e-3);
  EXPECT_LT(RelErr(run.electrical.L_H, motor.L_H), 2e-3);
  EXPECT_LT(RelErr(run.electrical.ep_Nm_A, motor.ep_Nm_A), 2e-3);
}

TEST(ElectricalIdentifier, StackingAllThreePhasesAlsoRecoversTheParameters) {
  const MotorParams motor = PaperMotor();
  ElectricalIdentifierConfig cfg;
  cfg.use_phase = {true, true, true};
  const IdentifierRun run = RunIdentification(motor, 0.01, 1e-6, 0.05, cfg);
  ASSERT_TRUE(run.electrical.conditioned);
  EXPECT_LT(RelErr(run.electrical.Rs_Ohm, motor.Rs_Ohm), 1e-5);
  EXPECT_LT(RelErr(run.electrical.L_H, motor.L_H), 1e-5);
  EXPECT_LT(RelErr(run.electrical.ep_Nm_A, motor.ep_Nm_A), 1e-5);
}

TEST(ElectricalIdentifier, RecoversAnotherMotorToo) {
  const MotorParams motor{2.5, 8e-3, 0.12, 5e-5};
  const IdentifierRun run = RunIdentification(motor, 0.0, 1e-6, 0.05);
  ASSERT_TRUE(run.electrical.conditioned);
  EXPECT_LT(RelErr(run.electrical.Rs_Ohm, motor.Rs_Ohm), 1e-4);
  EXPECT_LT(RelErr(run.electrical.L_H, motor.L_H), 1e-4);
  EXPECT_LT(RelErr(run.electrical.ep_Nm_A, motor.ep_Nm_A), 1e-4);
  EXPECT_LT(RelErr(run.mechanical.ep_over_J, motor.ep_Nm_A / motor.J_kgm2), 1e-4);
}

TEST(ElectricalIdentifier, IsNotConditionedBeforeAnyData) {
  ElectricalIdentifier id;
  EXPECT_FALSE(id.Solve().conditioned);
  id.Update(0.0, {1.0, 0.0, 0.0}, 0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  EXPECT_FALSE(id.Solve().conditioned);
}

TEST(ElectricalIdentifier, ResetForgetsEverything) {
  const MotorParams motor = PaperMotor();
  ElectricalIdentifier id;
  id.Update(0.0, {0.0, 0.0, 0.0}, 0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  id.Update(1e-4, {1.0, 0.0, 0.0}, 5.0, {0.3, 0.0, 0.0}, {10.0, 0.0, 0.0});
  id.Reset();
  EXPECT_EQ(id.samples(), 0);
  EXPECT_FALSE(id.Solve().conditioned);
  (void)motor;
}

TEST(MechanicalIdentifier, RecoversEpOverJDespiteAnUnknownConstantLoad) {
  const MotorParams motor = PaperMotor();
  const double truth = motor.ep_Nm_A / motor.J_kgm2;
  for (double load : {0.0, 0.01, 0.5}) {
    const IdentifierRun run = RunIdentification(motor, load, 1e-6, 0.05);
    ASSERT_TRUE(run.mechanical.conditioned);
    EXPECT_LT(RelErr(run.mechanical.ep_over_J, truth), 1e-5) << "load " << load;
  }
}

TEST(MechanicalIdentifier, IsExactForAnAnalyticConstantTorqueRamp) {
  // dω/dt = −a·τu − c with τu = 2 + 3t gives ω(t) = ω0 − a(2t + 1.5t²) − c·t; (24) must return a
  // for any ω0 and c (initial condition and load are annihilated).
  const double a = 2564.0, c = 50.0, w0 = 17.0;
  MechanicalIdentifier id;
  const double dt = 1e-6;
  for (int n = 0; n <= 20000; ++n) {
    const double t = n * dt;
    id.Update(t, w0 - a * (2 * t + 1.5 * t * t) - c * t, 2.0 + 3.0 * t);
  }
  const MechanicalEstimate est = id.Solve();
  ASSERT_TRUE(est.conditioned);
  EXPECT_LT(RelErr(est.ep_over_J, a), 1e-6);
}

TEST(MechanicalIdentifier, IsNotConditionedBeforeItsMinimumTime) {
  MechanicalIdentifier id;
  for (int n = 0; n < 10; ++n) id.Update(n * 1e-4, 1.0 * n, 1.0);
  EXPECT_FALSE(id.Solve().conditioned);
}

}  // namespace
}  // namespace bldc::core
