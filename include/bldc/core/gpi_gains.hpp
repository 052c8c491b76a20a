#pragma once
/// Gains of a second-order GPI loop from a damping ratio and natural frequency.

#include <string>

#include "bldc/core/invalid.hpp"

namespace bldc::core {

/// Closed-loop error polynomial s² + c1·s + c0 = s² + 2ζωn·s + ωn² (paper, (32) and (37)).
struct GpiGains {
  double c1 = 0.0;  ///< [1/s]
  double c0 = 0.0;  ///< [1/s²]
};

/// c1 = 2ζωn, c0 = ωn². The paper: outer ζ = 1, ωn = 100 → k1 = 200, k0 = 1e4;
/// inner ζ = 4, ωn = 300 → l1 = 2400, l0 = 9e4.
constexpr GpiGains GainsFromDamping(double zeta, double omega_n_rad_s) noexcept {
  return GpiGains{2.0 * zeta * omega_n_rad_s, omega_n_rad_s * omega_n_rad_s};
}

/// Valid (empty) when ζ > 0 and ωn > 0 (both finite), otherwise `what`.zeta / `what`.omega_n_rad_s
/// and the bad value.
Invalid ValidateDamping(const char* what, double zeta, double omega_n_rad_s);

}  // namespace bldc::core
