#include "bldc/core/actuation_predictor.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/rk4_motor.hpp"
#include "bldc/core/control_core.hpp"

namespace bldc::core {
namespace {

constexpr double kTs = 1e-4;

/// The motor with a rotor so heavy that ω stays constant over a few periods, as the predictor
/// assumes; the currents then follow (1) exactly.
MotorParams HeavyRotor() {
  MotorParams p = PaperMotor();
  p.J_kgm2 = 1e6;
  return p;
}

TEST(ActuationPredictor, WithoutDelayPredictsTheSampleItself) {
  ActuationPredictor predictor(0.0);
  predictor.Record({50.0, -20.0, 3.0});
  const PhaseArray i{1.0, -2.0, 1.0};
  const ActuationPrediction p = predictor.Predict(PaperMotor(), i, 0.3, 200.0, 0.0, kTs);
  EXPECT_EQ(p.i_A, i);
  EXPECT_EQ(p.theta_rad, 0.3);
  EXPECT_EQ(p.horizon_s, 0.0);
}

TEST(ActuationPredictor, OnePeriodAheadMatchesTheModelUnderTheVoltageStillToAct) {
  const MotorParams motor = HeavyRotor();
  ActuationPredictor predictor(1.0);
  const PhaseArray u_pending{60.0, -35.0, -25.0};
  predictor.Record({-100.0, 100.0, 0.0});  // older: already acted, must not matter
  predictor.Record(u_pending);
  // Angles on a flat of the trapezoid and across a slope of it.
  for (const double theta : {0.4, 1.05}) {
    MotorStateVector x{1.5, -0.5, -1.0, 250.0, theta};
    const ActuationPrediction p =
        predictor.Predict(motor, {x[0], x[1], x[2]}, x[4], x[3], 0.0, kTs);
    test::Rk4Advance(motor, x, u_pending, 0.0, kTs, 200);
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(p.i_A[k], x[k], 2e-4) << "phase " << k << " at θ " << theta;
    }
    EXPECT_NEAR(p.theta_rad, x[4], 1e-12);
    EXPECT_EQ(p.horizon_s, kTs);
  }
}

TEST(ActuationPredictor, AFractionalDelayStartsWithThePartOfTheOlderVoltageStillActing) {
  const MotorParams motor = HeavyRotor();
  ActuationPredictor predictor(1.5);  // u(k−2) for half a period, then u(k−1) for one
  const PhaseArray u_older{80.0, -40.0, -40.0};
  const PhaseArray u_newer{-30.0, 10.0, 20.0};
  predictor.Record(u_older);
  predictor.Record(u_newer);
  MotorStateVector x{0.5, 0.5, -1.0, -150.0, 2.0};
  const ActuationPrediction p = predictor.Predict(motor, {x[0], x[1], x[2]}, x[4], x[3], 0.0, kTs);
  test::Rk4Advance(motor, x, u_older, 0.0, 0.5 * kTs, 100);
  test::Rk4Advance(motor, x, u_newer, 0.0, kTs, 200);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(p.i_A[k], x[k], 2e-4) << "phase " << k;
  EXPECT_NEAR(p.theta_rad, x[4], 1e-12);
  EXPECT_DOUBLE_EQ(p.horizon_s, 1.5 * kTs);
}

TEST(ActuationPredictor, ValidationRefusesADelayOutOfRangeNamingTheField) {
  ControlCoreConfig c;
  for (const double bad : {-0.5, ActuationPredictor::kMaxDelayPeriods + 0.5, std::nan("")}) {
    c.actuation_delay_periods = bad;
    const std::string m = ValidateControlCoreConfig(c).Message();
    EXPECT_NE(m.find("actuation_delay_periods"), std::string::npos) << m;
  }
  c.actuation_delay_periods = ActuationPredictor::kMaxDelayPeriods;
  EXPECT_TRUE(ValidateControlCoreConfig(c).empty());
}

}  // namespace
}  // namespace bldc::core
