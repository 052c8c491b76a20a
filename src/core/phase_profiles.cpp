#include "bldc/core/phase_profiles.hpp"

#include <cmath>

namespace bldc::core {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kLow = -kPi / 6.0;
}  // namespace

double WrapToProfileInterval(double theta_rad) noexcept {
  double x = std::fmod(theta_rad - kLow, kTwoPi);
  if (x < 0.0) x += kTwoPi;
  return x + kLow;
}

double BackEmfShape(double theta_rad) noexcept {
  const double th = WrapToProfileInterval(theta_rad);
  if (th <= kPi / 6.0) return 6.0 * th / kPi;
  if (th <= 5.0 * kPi / 6.0) return 1.0;
  if (th <= 7.0 * kPi / 6.0) return -6.0 * (th - kPi) / kPi;
  return -1.0;
}

double BackEmfShapeSlope(double theta_rad) noexcept {
  const double th = WrapToProfileInterval(theta_rad);
  if (th < kPi / 6.0) return 6.0 / kPi;
  if (th < 5.0 * kPi / 6.0) return 0.0;
  if (th < 7.0 * kPi / 6.0) return -6.0 / kPi;
  return 0.0;
}

double CurrentShape(double theta_rad) noexcept {
  const double th = WrapToProfileInterval(theta_rad);
  if (th <= kPi / 6.0) return 0.0;
  if (th < 5.0 * kPi / 6.0) return -1.0;
  if (th <= 7.0 * kPi / 6.0) return 0.0;
  return 1.0;
}

PhaseArray BackEmfShapes(double theta_rad) noexcept {
  return {BackEmfShape(theta_rad - kPhaseShift_rad[0]),
          BackEmfShape(theta_rad - kPhaseShift_rad[1]),
          BackEmfShape(theta_rad - kPhaseShift_rad[2])};
}

PhaseArray CurrentShapes(double theta_rad) noexcept {
  return {CurrentShape(theta_rad - kPhaseShift_rad[0]),
          CurrentShape(theta_rad - kPhaseShift_rad[1]),
          CurrentShape(theta_rad - kPhaseShift_rad[2])};
}

double TorqueCurrent(const PhaseArray& e, const PhaseArray& i_A) noexcept {
  return e[0] * i_A[0] + e[1] * i_A[1] + e[2] * i_A[2];
}

}  // namespace bldc::core
