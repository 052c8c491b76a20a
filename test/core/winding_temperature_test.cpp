#include "bldc/core/winding_temperature.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/rk4_drive_motor.hpp"
#include "bldc/core/drive_state_machine.hpp"

namespace bldc::core {
namespace {

WindingTemperatureConfig Protected() {
  WindingTemperatureConfig c;
  c.reference_C = 20.0;
  c.foldback_C = 100.0;
  c.trip_C = 150.0;
  c.min_current_fraction = 0.4;
  return c;
}

TEST(WindingTemperature, ReadsTheRiseFromTheResistanceRatio) {
  WindingTemperature w(Protected());
  w.Update(0.91, 0.0);
  EXPECT_FALSE(w.estimate().valid) << "no Rs0 yet";
  w.SetReference(0.7, 0.0);
  ASSERT_TRUE(w.estimate().valid);
  // +30 % is (0.3 / 0.00393) = 76.3 K.
  EXPECT_NEAR(w.estimate().rise_K, 0.3 / 0.00393, 1e-9);
  EXPECT_NEAR(w.estimate().temperature_C, 20.0 + 0.3 / 0.00393, 1e-9);
  EXPECT_EQ(w.estimate().current_limit_factor, 1.0) << "96 C is below the fold-back";
  EXPECT_FALSE(w.estimate().over_temperature);
}

TEST(WindingTemperature, CarriesTheSigmaOfBothResistances) {
  WindingTemperature w(Protected());
  w.SetReference(0.7, 0.007);  // 1 %
  w.Update(0.7, 0.0);
  EXPECT_NEAR(w.estimate().sigma_K, 0.01 / 0.00393, 1e-9);
  w.Update(0.7, 0.007);
  EXPECT_NEAR(w.estimate().sigma_K, std::sqrt(2.0) * 0.01 / 0.00393, 1e-9);
}

TEST(WindingTemperature, FoldsTheCurrentLimitBackLinearlyThenTrips) {
  WindingTemperature w(Protected());
  w.SetReference(1.0, 0.0);
  const auto at = [&](double t_C) {
    w.Update(1.0 + 0.00393 * (t_C - 20.0), 0.0);
    return w.estimate();
  };
  EXPECT_EQ(at(99.0).current_limit_factor, 1.0);
  EXPECT_NEAR(at(125.0).current_limit_factor, 0.7, 1e-9) << "half-way: 1 - 0.5·0.6";
  EXPECT_FALSE(at(149.9).over_temperature);
  EXPECT_TRUE(at(150.0 + 1e-6).over_temperature);
  EXPECT_NEAR(at(200.0).current_limit_factor, 0.4, 1e-12);
}

TEST(WindingTemperature, AConfiguredRs0IsNotReplacedByTheFirstEstimate) {
  WindingTemperatureConfig c = Protected();
  c.reference_Rs_Ohm = 0.5;
  WindingTemperature w(c);
  w.SetReference(0.7, 0.0);
  w.Update(0.7, 0.0);
  EXPECT_EQ(w.estimate().reference_Rs_Ohm, 0.5);
  EXPECT_NEAR(w.estimate().rise_K, 0.4 / 0.00393, 1e-9);
}

TEST(WindingTemperature, RefusesABadConfigurationNamingTheKey) {
  WindingTemperatureConfig c = Protected();
  c.foldback_C = 160.0;
  EXPECT_EQ(ValidateWindingTemperatureConfig(c).field(), "foldback_C");
  c = Protected();
  c.trip_C = 0.0;
  EXPECT_EQ(ValidateWindingTemperatureConfig(c).field(), "foldback_C") << "needs the trip";
  c = Protected();
  c.trip_C = 10.0;
  EXPECT_EQ(ValidateWindingTemperatureConfig(c).field(), "trip_C") << "below T0";
  c = Protected();
  c.min_current_fraction = 0.0;
  EXPECT_EQ(ValidateWindingTemperatureConfig(c).field(), "min_current_fraction");
  EXPECT_TRUE(ValidateWindingTemperatureConfig({}).empty()) << "the defaults: all off";
}

// The drive: a motor identified hotter than its configured Rs0 folds back, then faults.
using Motor = test::Rk4DriveMotor;

DriveCommand Identify() {
  DriveCommand c;
  c.type = CommandType::kStartIdentification;
  c.seq = 1;
  c.identification_s = 0.05;
  c.control_s = 0.05;
  return c;
}

TEST(DriveWindingTemperature, FoldsTheCurrentLimitBackOnAHotIdentification) {
  DriveStateMachineConfig cfg;
  cfg.core.estimator = Estimator::kAlgebraic;
  cfg.temperature = Protected();
  cfg.temperature.reference_Rs_Ohm = 0.7 / (1.0 + 0.00393 * 105.0);  // identified at ~125 C
  DriveStateMachine dc(cfg);
  Motor motor;
  const DriveCommand start = Identify();
  for (int n = 0; n < 520; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    motor.Advance(out.u_V);
  }
  ASSERT_EQ(dc.state(), DriveState::kControl);
  const WindingTemperatureEstimate& t = dc.winding_temperature();
  ASSERT_TRUE(t.valid);
  EXPECT_NEAR(t.temperature_C, 125.0, 5.0) << "the identified Rs within a few %";
  EXPECT_LT(t.current_limit_factor, 0.8);
  EXPECT_NEAR(dc.core().current_limit_A(), 10.0 * t.current_limit_factor, 1e-12);
}

TEST(DriveWindingTemperature, TripsOverTemperatureWithTheTemperatureAsItsValue) {
  DriveStateMachineConfig cfg;
  cfg.core.estimator = Estimator::kAlgebraic;
  cfg.temperature = Protected();
  cfg.temperature.reference_Rs_Ohm = 0.45;  // the identified 0.7 Ohm is ~141 K above T0
  DriveStateMachine dc(cfg);
  Motor motor;
  const DriveCommand start = Identify();
  for (int n = 0; n < 520 && dc.state() != DriveState::kFault; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    motor.Advance(out.u_V);
  }
  ASSERT_EQ(dc.state(), DriveState::kFault);
  EXPECT_EQ(dc.fault().code, FaultCode::kOverTemperature);
  EXPECT_GT(dc.fault().value, 150.0);
  EXPECT_EQ(dc.fault().value, dc.winding_temperature().temperature_C);
}

TEST(DriveWindingTemperature, TheFirstIdentificationIsRs0AndAnOnlineEstimateReadsTheRise) {
  DriveStateMachineConfig cfg;
  cfg.core.estimator = Estimator::kAlgebraic;
  cfg.temperature = Protected();
  DriveStateMachine dc(cfg);
  Motor motor;
  const DriveCommand start = Identify();
  for (int n = 0; n < 510; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    motor.Advance(out.u_V);
  }
  ASSERT_TRUE(dc.winding_temperature().valid);
  EXPECT_EQ(dc.winding_temperature().rise_K, 0.0);
  const double rs0 = dc.winding_temperature().reference_Rs_Ohm;
  dc.UpdateWindingResistance(1.2 * rs0, 0.0);
  EXPECT_NEAR(dc.winding_temperature().rise_K, 0.2 / 0.00393, 1e-9);
}

}  // namespace
}  // namespace bldc::core
