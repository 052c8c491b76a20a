#pragma once
/// A fine fixed-step RK4 integration of the core motor model, for pure-core tests that need
/// "finely integrated" noise-free data without the SUNDIALS plant.

#include "bldc/core/motor_model.hpp"

namespace bldc::test {

/// Advances x over `duration_s` with constant voltages in `substeps` RK4 steps.
inline void Rk4Advance(const core::MotorParams& p, core::MotorStateVector& x,
                       const core::PhaseArray& u_V, double tau_load_Nm, double duration_s,
                       int substeps) {
  const double h = duration_s / substeps;
  for (int n = 0; n < substeps; ++n) {
    const auto f = [&](const core::MotorStateVector& y) {
      return core::MotorDerivatives(p, y, u_V, tau_load_Nm);
    };
    const auto axpy = [](const core::MotorStateVector& a, double s,
                         const core::MotorStateVector& b) {
      core::MotorStateVector r{};
      for (std::size_t i = 0; i < r.size(); ++i) r[i] = a[i] + s * b[i];
      return r;
    };
    const auto k1 = f(x);
    const auto k2 = f(axpy(x, h / 2, k1));
    const auto k3 = f(axpy(x, h / 2, k2));
    const auto k4 = f(axpy(x, h, k3));
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
}

}  // namespace bldc::test
