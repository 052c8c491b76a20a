#include "bldc/core/speed_pll.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "bldc/core/control_core.hpp"

namespace bldc::core {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// The angle as a 12-bit encoder reads it: wrapped to [0, 2π) and truncated to its count.
double Encoder(double theta_rad) {
  const double count_rad = kTwoPi / 4096.0;
  const double wrapped = theta_rad - kTwoPi * std::floor(theta_rad / kTwoPi);
  return count_rad * std::floor(wrapped / count_rad);
}

TEST(SpeedPll, FollowsASpeedRampThroughTheWrapWithoutLag) {
  // ω = 50 + 2000·t rad/s: a type-2 loop's output has no steady-state error on a ramp; it is
  // the rate θ̂ is predicted with, the mean speed over the coming period, ω(t + dt/2).
  SpeedPll pll(1000.0);
  const double dt = 1e-4;
  pll.Reset(0.0, 50.0);
  double worst = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    const double t = k * dt;
    const double theta = 50.0 * t + 1000.0 * t * t;
    const double w = pll.Step(std::remainder(theta, kTwoPi), dt);
    if (t > 0.02) worst = std::max(worst, std::abs(w - (50.0 + 2000.0 * (t + dt / 2))));
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(SpeedPll, FromA12BitEncoderIsTenfoldQuieterThanA20DecibelMeasurement) {
  // The paper's ω noise: σ = RMS/10; at a steady 300 rad/s that is 30 rad/s.
  SpeedPll pll(1000.0);
  const double dt = 1e-4;
  const double w_true = 300.0;
  pll.Reset(Encoder(0.0), w_true);
  double sum2 = 0.0;
  int n = 0;
  for (int k = 1; k <= 5000; ++k) {
    const double w = pll.Step(Encoder(w_true * k * dt), dt);
    if (k > 500) {
      sum2 += (w - w_true) * (w - w_true);
      ++n;
    }
  }
  EXPECT_LT(std::sqrt(sum2 / n), 3.0);
}

TEST(SpeedPll, LocksOnFromAWrongSpeedWithinAFewTimeConstants) {
  SpeedPll pll(1000.0);
  const double dt = 1e-4;
  pll.Reset(0.0, 0.0);  // the rotor turns at 200 rad/s
  double w = 0.0;
  for (int k = 1; k <= 100; ++k) w = pll.Step(std::remainder(200.0 * k * dt, kTwoPi), dt);
  EXPECT_NEAR(w, 200.0, 0.5);  // 10 ms = 10/ωb
}

TEST(SpeedPll, ABandwidthTheDiscreteLoopCannotHoldIsRefusedNamingTheField) {
  ControlCoreConfig c;
  c.period_s = 1e-4;
  c.speed_pll_bandwidth_rad_s = 5000.0;  // ωb·Ts = 0.5: the limit
  EXPECT_TRUE(ValidateControlCoreConfig(c).empty());
  c.speed_pll_bandwidth_rad_s = 5001.0;
  const Invalid bad = ValidateControlCoreConfig(c);
  ASSERT_FALSE(bad.empty());
  EXPECT_NE(bad.Message().find("speed_pll_bandwidth_rad_s"), std::string::npos) << bad.Message();
  c.speed_pll_bandwidth_rad_s = -1.0;
  EXPECT_FALSE(ValidateControlCoreConfig(c).empty());
  c.speed_pll_bandwidth_rad_s = 0.0;  // the measured ω, as the paper
  EXPECT_TRUE(ValidateControlCoreConfig(c).empty());
}

}  // namespace
}  // namespace bldc::core
