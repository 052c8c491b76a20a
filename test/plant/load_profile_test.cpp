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
