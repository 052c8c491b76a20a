#include "bldc/plant/load_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace bldc::plant {
namespace {

TEST(LoadProfile, IsTheConstantBeforeTheFirstStepAndAddsEachStepFromItsTimeOn) {
  const LoadProfile load{0.01, {{0.25, 0.02}, {0.5, -0.005}, {0.5, 0.001}}};
  EXPECT_DOUBLE_EQ(load.TorqueAt(-1.0), 0.01);
  EXPECT_DOUBLE_EQ(load.TorqueAt(0.0), 0.01);
  EXPECT_DOUBLE_EQ(load.TorqueAt(std::nextafter(0.25, 0.0)), 0.01);
  EXPECT_DOUBLE_EQ(load.TorqueAt(0.25), 0.03);
  EXPECT_DOUBLE_EQ(load.TorqueAt(0.4), 0.03);
  EXPECT_DOUBLE_EQ(load.TorqueAt(0.5), 0.026);
  EXPECT_DOUBLE_EQ(load.TorqueAt(10.0), 0.026);
}

TEST(FrictionModel, OpposesMotionIsOddAndRunsFromStictionDownToCoulombPlusViscous) {
  FrictionModel f;
  f.coulomb_Nm = 0.01;
  f.stiction_Nm = 0.03;
  f.stribeck_rad_s = 2.0;
  f.viscous_Nm_s = 1e-4;
  f.smoothing_rad_s = 0.01;
  EXPECT_EQ(f.Torque_Nm(0.0), 0.0);
  EXPECT_NEAR(f.Torque_Nm(0.1), 0.03, 1e-4);  // just past the smoothing: the breakaway torque
  EXPECT_NEAR(f.Torque_Nm(100.0), 0.01 + 1e-2, 1e-12);
  for (const double w : {0.001, 0.05, 1.0, 7.0, 300.0}) {
    EXPECT_GT(f.Torque_Nm(w), 0.0) << w;
    EXPECT_EQ(f.Torque_Nm(-w), -f.Torque_Nm(w)) << w;
  }
  EXPECT_FALSE(FrictionModel{}.enabled());
  EXPECT_TRUE(f.enabled());
}

TEST(LoadProfile, ParsesWhenTheActiveTorqueActs) {
  EXPECT_EQ(ParseLoadActive("driven"), LoadActive::kWhileDriven);
  EXPECT_EQ(ParseLoadActive("always"), LoadActive::kAlways);
  EXPECT_EQ(ParseLoadActive("sometimes"), std::nullopt);
  EXPECT_EQ(LoadProfile{}.active, LoadActive::kWhileDriven);
}

TEST(LoadProfile, FindsTheNextStepStrictlyAfterATime) {
  const LoadProfile load{0.0, {{0.25, 0.02}, {0.5, -0.005}}};
  EXPECT_EQ(load.NextStepAfter(0.0), 0.25);
  EXPECT_EQ(load.NextStepAfter(0.25), 0.5);
  EXPECT_EQ(load.NextStepAfter(0.5), std::numeric_limits<double>::infinity());
  EXPECT_EQ(LoadProfile{}.NextStepAfter(0.0), std::numeric_limits<double>::infinity());
}

TEST(LoadProfile, ValidationNamesTheBadField) {
  EXPECT_EQ(ValidateLoadProfile(LoadProfile{0.01, {{0.1, 0.01}, {0.1, 0.02}}}), "");
  EXPECT_NE(
      ValidateLoadProfile(LoadProfile{0.0, {{0.3, 0.01}, {0.1, 0.02}}}).find("load.steps[1].t_s"),
      std::string::npos);
  EXPECT_NE(ValidateLoadProfile(LoadProfile{0.0, {{0.3, std::numeric_limits<double>::infinity()}}})
                .find("load.steps[0].tau_Nm"),
            std::string::npos);
  EXPECT_NE(ValidateLoadProfile(LoadProfile{std::numeric_limits<double>::quiet_NaN(), {}})
                .find("load.constant_Nm"),
            std::string::npos);
}

}  // namespace
}  // namespace bldc::plant
