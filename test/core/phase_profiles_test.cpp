#include "bldc/core/phase_profiles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace bldc::core {
namespace {
constexpr double kPi = std::numbers::pi;

TEST(BackEmfShape, FollowsThePapersTrapezoidOnEachInterval) {
  EXPECT_DOUBLE_EQ(BackEmfShape(0.0), 0.0);
  EXPECT_DOUBLE_EQ(BackEmfShape(kPi / 12), 0.5);
  EXPECT_DOUBLE_EQ(BackEmfShape(kPi / 2), 1.0);
  EXPECT_NEAR(BackEmfShape(kPi), 0.0, 1e-15);
  EXPECT_NEAR(BackEmfShape(kPi + kPi / 12), -0.5, 1e-14);
  EXPECT_DOUBLE_EQ(BackEmfShape(3 * kPi / 2), -1.0);
  EXPECT_NEAR(BackEmfShape(-kPi / 12), -0.5, 1e-15);
}

TEST(BackEmfShape, IsTwoPiPeriodicAndContinuous) {
  for (int k = 0; - 20.0 + 0.0137 * k < 20.0; ++k) {
    const double th = -20.0 + 0.0137 * k;
    EXPECT_NEAR(BackEmfShape(th), BackEmfShape(th + 2 * kPi), 1e-12);
    EXPECT_NEAR(BackEmfShape(th), BackEmfShape(th - 6 * kPi), 1e-12);
    EXPECT_NEAR(BackEmfShape(th), BackEmfShape(th + 1e-9), 1e-8);
  }
}

TEST(BackEmfShapeSlope, MatchesAFiniteDifferenceAwayFromCorners) {
  for (int k = 0; - 3.0 + 0.0311 * k < 9.0; ++k) {
    const double th = -3.0 + 0.0311 * k;
    const double fd = (BackEmfShape(th + 1e-7) - BackEmfShape(th - 1e-7)) / 2e-7;
    const double wrapped = WrapToProfileInterval(th);
    bool near_corner = false;
    for (double c : {-kPi / 6, kPi / 6, 5 * kPi / 6, 7 * kPi / 6, 11 * kPi / 6}) {
      near_corner = near_corner || std::abs(wrapped - c) < 1e-6;
    }
    if (!near_corner) {
      EXPECT_NEAR(BackEmfShapeSlope(th), fd, 1e-5) << th;
    }
  }
}

TEST(CurrentShape, IsZeroMinusOneZeroPlusOneOnTheFourIntervals) {
  EXPECT_EQ(CurrentShape(0.0), 0.0);
  EXPECT_EQ(CurrentShape(kPi / 2), -1.0);
  EXPECT_EQ(CurrentShape(kPi), 0.0);
  EXPECT_EQ(CurrentShape(3 * kPi / 2), 1.0);
  EXPECT_EQ(CurrentShape(3 * kPi / 2 - 2 * kPi), 1.0);
}

TEST(PhaseProfiles, SumOfEmfTimesCurrentShapeIsMinusTwoForEveryAngle) {
  // Σk e(θk)·iS(θk) = −2 makes the torque 2·ep·Ip, eq. (28). The grid avoids the measure-zero
  // commutation instants, where one phase's 120° block switches.
  for (int n = 0; n < 100000; ++n) {
    const double th = -10.0 + n * 2.0e-4 * std::numbers::sqrt2;
    EXPECT_NEAR(TorqueCurrent(BackEmfShapes(th), CurrentShapes(th)), -2.0, 1e-12) << th;
  }
}

TEST(PhaseProfiles, PhasesAreShiftedBy120Degrees) {
  for (int k = 0; k < 70; ++k) {
    const double th = 0.1 * k;
    const PhaseArray e = BackEmfShapes(th);
    EXPECT_NEAR(e[1], BackEmfShape(th - 2 * kPi / 3), 1e-15);
    EXPECT_NEAR(e[2], BackEmfShape(th - 4 * kPi / 3), 1e-15);
  }
}

}  // namespace
}  // namespace bldc::core
