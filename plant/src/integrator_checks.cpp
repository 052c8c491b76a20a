#include "integrator_checks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace bldc::plant::detail {

bool AllFinite(const double* x, int n) noexcept {
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(x[k])) return false;
  }
  return true;
}

bool WithinRoundOff(double t_target_s, double t_now_s) noexcept {
  const double resolution = 4.0 * std::numeric_limits<double>::epsilon() *
                            std::max({1.0, std::abs(t_target_s), std::abs(t_now_s)});
  return t_target_s - t_now_s <= resolution;
}

std::string CheckIntegratorInputs(int n, std::span<const double> x0, const Tolerances& tolerances,
                                  double t0_s) {
  if (n <= 0) return "system Size() must be > 0, got " + std::to_string(n);
  if (x0.size() != static_cast<std::size_t>(n)) {
    return "x0 has " + std::to_string(x0.size()) + " entries, system Size() is " +
           std::to_string(n);
  }
  for (std::size_t k = 0; k < x0.size(); ++k) {
    if (!std::isfinite(x0[k])) return "x0[" + std::to_string(k) + "] is not finite";
  }
  if (!std::isfinite(t0_s)) return "t0_s is not finite";
  if (!(std::isfinite(tolerances.rtol) && tolerances.rtol > 0.0 && tolerances.rtol < 1.0)) {
    std::ostringstream os;
    os << "rtol must be finite and in (0, 1), got " << tolerances.rtol;
    return os.str();
  }
  if (tolerances.atol.size() != static_cast<std::size_t>(n)) {
    return "atol has " + std::to_string(tolerances.atol.size()) + " entries, system Size() is " +
           std::to_string(n);
  }
  for (std::size_t k = 0; k < tolerances.atol.size(); ++k) {
    const double a = tolerances.atol[k];
    if (!(std::isfinite(a) && a > 0.0)) {
      std::ostringstream os;
      os << "atol[" << k << "] must be finite and > 0, got " << a;
      return os.str();
    }
  }
  return {};
}

}  // namespace bldc::plant::detail
