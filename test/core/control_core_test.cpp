#include "bldc/core/control_core.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/alloc_counter.hpp"
#include "../support/rk4_motor.hpp"

namespace bldc::core {
namespace {

/// Closes the loop between ControlCore and the RK4 motor for `samples` periods.
struct Bench {
  MotorParams motor = PaperMotor();
  MotorStateVector x{};
  double t_s = 0.0;
  double period_s = 1e-4;

  Measurement Sample() const {
    const MotorState s = FromVector(x);
    return Measurement{t_s, s.i_A, s.omega_rad_s, s.theta_rad};
  }
  void Run(ControlCore& core, int samples, StepTelemetry* tel = nullptr) {
    for (int n = 0; n < samples; ++n) {
      const PhaseArray u = core.Step(Sample(), tel);
      test::Rk4Advance(motor, x, u, 0.01, period_s, 4);
      t_s += period_s;
    }
  }
};

TEST(ControlCore, IdleCommandsZeroVoltage) {
  ControlCore core(ControlCoreConfig{});
  Bench bench;
  const PhaseArray u = core.Step(bench.Sample());
  EXPECT_EQ(u, (PhaseArray{0.0, 0.0, 0.0}));
  EXPECT_EQ(core.stage(), DriveState::kIdle);
}

TEST(ControlCore, RefusesControlBeforeAConditionedIdentification) {
  ControlCore core(ControlCoreConfig{});
  EXPECT_EQ(core.StartControl(), PlausibilityStatus::kNotConditioned);
  EXPECT_EQ(core.stage(), DriveState::kIdle);
  core.StartIdentification();
  Bench bench;
  bench.Run(core, 2);
  EXPECT_EQ(core.StartControl(), PlausibilityStatus::kNotConditioned);
  EXPECT_EQ(core.stage(), DriveState::kIdentify);
}

TEST(ControlCore, RefusesImplausibleParametersAndNamesTheField) {
  ControlCore core(ControlCoreConfig{});
  IdentifiedParams id;
  id.params = PaperMotor();
  id.ep_over_J = id.params.ep_Nm_A / id.params.J_kgm2;
  id.electrical_conditioned = id.mechanical_conditioned = true;
  id.params.Rs_Ohm = -0.7;
  std::string_view field;
  EXPECT_EQ(CheckPlausible(id, PlausibilityBounds{}, &field), PlausibilityStatus::kNonPositive);
  EXPECT_EQ(field, "Rs_Ohm");
  EXPECT_EQ(core.StartControlWith(id), PlausibilityStatus::kNonPositive);
  id.params.Rs_Ohm = 0.7;
  id.params.J_kgm2 = NAN;
  EXPECT_EQ(core.StartControlWith(id), PlausibilityStatus::kNotFinite);
  id.params.J_kgm2 = 50.0;
  EXPECT_EQ(CheckPlausible(id, PlausibilityBounds{}, &field), PlausibilityStatus::kOutOfBounds);
  EXPECT_EQ(field, "J_kgm2");
  EXPECT_EQ(core.stage(), DriveState::kIdle);
}

TEST(ControlCore, IdentifiesThenTracksTheFirstReferenceStep) {
  ControlCore core(ControlCoreConfig{});
  Bench bench;
  core.StartIdentification();
  bench.Run(core, 501);
  ASSERT_EQ(core.StartControl(), PlausibilityStatus::kOk);
  const IdentifiedParams& est = core.estimate();
  EXPECT_NEAR(est.params.Rs_Ohm, 0.7, 0.7 * 2e-3);
  EXPECT_NEAR(est.params.L_H, 2.87e-3, 2.87e-3 * 2e-3);
  EXPECT_NEAR(est.params.ep_Nm_A, 0.5128, 0.5128 * 2e-3);
  EXPECT_NEAR(est.params.J_kgm2, 2e-4, 2e-4 * 3e-3);
  StepTelemetry tel;
  bench.Run(core, 2000, &tel);  // 0.2 s at ω* = 300 rad/s
  EXPECT_EQ(tel.stage, DriveState::kControl);
  EXPECT_NEAR(bench.Sample().omega_rad_s, 300.0, 3.0);
  EXPECT_LE(std::abs(tel.ip_A), 10.0);
}

TEST(ControlCore, StepDoesNotAllocateInAnyMode) {
  ControlCoreConfig config;
  config.actuation_delay_periods = 1.5;  // the prediction too
  config.predict_currents = true;
  ControlCore core(config);
  Bench bench;
  StepTelemetry tel;
  {
    test::AllocationScope scope;
    bench.Run(core, 10, &tel);
    core.StartIdentification();
    bench.Run(core, 501, &tel);
    ASSERT_EQ(core.StartControl(), PlausibilityStatus::kOk);
    bench.Run(core, 3000, &tel);
    core.Stop();
    bench.Run(core, 10, &tel);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  // The guard itself works: a vector allocates.
  test::AllocationScope scope;
  std::vector<int> v(10);
  EXPECT_GE(scope.allocations(), 1u);
}

TEST(ControlCore, WithoutDelayTheCurrentLoopWorksOnTheSampleItself) {
  ControlCore core(ControlCoreConfig{});
  Bench bench;
  core.StartIdentification();
  bench.Run(core, 501);
  ASSERT_EQ(core.StartControl(), PlausibilityStatus::kOk);
  StepTelemetry tel;
  for (int n = 0; n < 200; ++n) {
    bench.Run(core, 1, &tel);
    ASSERT_EQ(tel.i_control_A, tel.measurement.i_A) << "sample " << n;
    const PhaseArray shape = CurrentShapes(tel.measurement.theta_rad);
    for (std::size_t k = 0; k < 3; ++k) ASSERT_EQ(tel.i_ref_A[k], tel.ip_A * shape[k]);
  }
}

TEST(ControlCore, WithADelayTheReferencesAreTakenWhereTheVoltageActs) {
  ControlCoreConfig c;
  c.actuation_delay_periods = 1.0;
  ControlCore core(c);
  Bench bench;
  core.StartIdentification();
  bench.Run(core, 501);
  ASSERT_EQ(core.StartControl(), PlausibilityStatus::kOk);
  StepTelemetry tel;
  int commutations_seen_early = 0;
  for (int n = 0; n < 2000; ++n) {
    bench.Run(core, 1, &tel);
    EXPECT_EQ(tel.i_control_A, tel.measurement.i_A) << "the measured currents by default";
    const PhaseArray now = CurrentShapes(tel.measurement.theta_rad);
    for (std::size_t k = 0; k < 3; ++k) {
      if (tel.ip_A != 0.0 && tel.i_ref_A[k] != 0.0 && now[k] == 0.0) ++commutations_seen_early;
    }
  }
  // θ advances ~0.03 rad per period at 300 rad/s: the reference commutes a sample early.
  EXPECT_GT(commutations_seen_early, 10);
  c.predict_currents = true;
  ControlCore predicting(c);
  Bench b2;
  predicting.StartIdentification();
  b2.Run(predicting, 501);
  ASSERT_EQ(predicting.StartControl(), PlausibilityStatus::kOk);
  b2.Run(predicting, 100, &tel);
  EXPECT_NE(tel.i_control_A, tel.measurement.i_A) << "predicted currents when asked for";
}

TEST(ValidateControlCoreConfig, NamesTheBadField) {
  ControlCoreConfig c;
  c.period_s = -1.0;
  EXPECT_NE(ValidateControlCoreConfig(c).Message().find("period_s"), std::string::npos);
  c = {};
  c.current.zeta = 0.0;
  EXPECT_NE(ValidateControlCoreConfig(c).Message().find("current.zeta"), std::string::npos);
  c = {};
  c.electrical.use_phase = {false, false, false};
  EXPECT_NE(ValidateControlCoreConfig(c).Message().find("use_phase"), std::string::npos);
  c = {};
  c.limits.current_limit_A = 0.0;
  EXPECT_NE(ValidateControlCoreConfig(c).Message().find("current_limit_A"), std::string::npos);
  EXPECT_TRUE(ValidateControlCoreConfig(ControlCoreConfig{}).empty());
}

}  // namespace
}  // namespace bldc::core

namespace bldc::core {
namespace {

TEST(ValidateControlCoreConfig, RefusesAnExcitationAboveTheBusLimit) {
  ControlCoreConfig c;
  c.limits.phase_voltage_limit_V = 48.0;  // a low-voltage bench; the excitation's 70 V
  const std::string m = ValidateControlCoreConfig(c).Message();
  EXPECT_NE(m.find("excitation.amplitude_V"), std::string::npos) << m;
  c.excitation.amplitude_V = 40.0;
  EXPECT_EQ(ValidateControlCoreConfig(c).Message(), "");
}

}  // namespace
}  // namespace bldc::core
