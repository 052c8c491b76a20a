#pragma once
/// What the two SUNDIALS wrappers (CvodeIntegrator, ArkodeErkIntegrator) share: the checks of
/// their constructor arguments, the finite-value test of their callbacks, and the capture of
/// SUNDIALS error messages. Internal to bldc_plant.

#include <array>
#include <cstdio>
#include <span>
#include <string>

#include "bldc/plant/cvode_integrator.hpp"

namespace bldc::plant::detail {

/// A callback's return value that asks SUNDIALS to retry with a smaller step.
inline constexpr int kRecoverable = 1;

/// True when all n values are finite. noexcept, no allocation: used inside the callbacks.
bool AllFinite(const double* x, int n) noexcept;

/// True when t_target_s lies within round-off of t_now_s: both SUNDIALS integrators reject a
/// tout that close (CV_TOO_CLOSE / ARK_TOO_CLOSE), and the state cannot change measurably.
bool WithinRoundOff(double t_target_s, double t_now_s) noexcept;

/// Empty when an n-state system may start from x0 at t0_s with these tolerances; otherwise
/// what is wrong, naming the field and its value (start-up only: allocates).
std::string CheckIntegratorInputs(int n, std::span<const double> x0, const Tolerances& tolerances,
                                  double t0_s);

/// The body of a SUNDIALS error handler: keeps a failure's flag (warnings, > 0, are not
/// failures) and copies the message into a fixed buffer. noexcept, no allocation.
template <std::size_t N>
void KeepSundialsError(int error_code, const char* msg, int& last_flag,
                       std::array<char, N>& last_message) noexcept {
  if (error_code < 0) last_flag = error_code;
  if (msg == nullptr) {
    last_message[0] = '\0';
    return;
  }
  std::snprintf(last_message.data(), last_message.size(), "%s", msg);
}

}  // namespace bldc::plant::detail
