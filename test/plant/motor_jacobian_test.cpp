#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>

#include "bldc/core/motor_model.hpp"
#include "bldc/plant/motor_ode.hpp"

namespace bldc {
namespace {

constexpr double kPi = std::numbers::pi;

// The trapezoids of the three phases have corners at θ = π/6 + m·π/3; e(θ) is not
// differentiable there, so the check keeps every perturbed angle at least 1e-3 rad away.
bool NearACorner(double theta_rad) {
  const double r = std::remainder(theta_rad - kPi / 6.0, kPi / 3.0);
  return std::abs(r) < 1e-3;
}

// Random states, seeded, away from the corners.
template <typename Visit>
void ForRandomStates(int count, Visit visit) {
  std::mt19937_64 rng(8675309);
  std::uniform_real_distribution<double> current(-20.0, 20.0);
  std::uniform_real_distribution<double> speed(-400.0, 400.0);
  std::uniform_real_distribution<double> angle(-10.0, 10.0);
  int done = 0;
  while (done < count) {
    const core::MotorStateVector x{current(rng), current(rng), current(rng), speed(rng),
                                   angle(rng)};
    if (NearACorner(x[4])) continue;
    visit(x);
    ++done;
  }
}

// Central differences are exact (to rounding) for the bilinear ω·e(θ) terms on a linear piece
// of the trapezoid, so the tolerance only has to cover rounding: ε·|f|/h.
double Tolerance(double analytic, double f_scale, double h) {
  return 1e-9 * std::abs(analytic) + 1e3 * std::numeric_limits<double>::epsilon() * f_scale / h;
}

TEST(MotorDerivativesJacobian, MatchesFiniteDifferencesAwayFromTheTrapezoidCorners) {
  const core::MotorParams p = core::PaperMotor();
  const core::PhaseArray u_V{40.0, -25.0, 10.0};
  constexpr double kTau_Nm = 0.01;
  ForRandomStates(300, [&](const core::MotorStateVector& x) {
    const core::MotorJacobian jac = core::MotorDerivativesJacobian(p, x);
    for (std::size_t c = 0; c < x.size(); ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(x[c]));
      core::MotorStateVector xp = x, xm = x;
      xp[c] += h;
      xm[c] -= h;
      const core::MotorStateVector fp = core::MotorDerivatives(p, xp, u_V, kTau_Nm);
      const core::MotorStateVector fm = core::MotorDerivatives(p, xm, u_V, kTau_Nm);
      for (std::size_t r = 0; r < x.size(); ++r) {
        const double fd = (fp[r] - fm[r]) / (2.0 * h);
        const double f_scale = std::max(std::abs(fp[r]), std::abs(fm[r]));
        ASSERT_NEAR(jac[r][c], fd, Tolerance(jac[r][c], f_scale, h))
            << "d f[" << r << "] / d x[" << c << "] at θ = " << x[4] << ", ω = " << x[3];
      }
    }
  });
}

TEST(MotorOde, JacobianMatchesFiniteDifferencesWithTheEnergyLedgerAndTheRotorLock) {
  const core::MotorParams p = core::PaperMotor();
  for (const bool lock : {false, true}) {
    plant::MotorOde ode(p, lock, /*track_energy=*/true);
    ode.SetInputs({40.0, -25.0, 10.0}, 0.02);
    const int n = ode.Size();
    ASSERT_EQ(n, plant::MotorOde::kMaxSize);
    ForRandomStates(100, [&](const core::MotorStateVector& xm5) {
      std::array<double, plant::MotorOde::kMaxSize> x{};
      std::copy(xm5.begin(), xm5.end(), x.begin());
      x[5] = 1.0;  // ledger values do not enter f
      std::array<double, plant::MotorOde::kMaxSize * plant::MotorOde::kMaxSize> jac{};
      ASSERT_EQ(ode.Jacobian(0.0, x.data(), plant::DenseMatrixRef(jac.data(), n)), 0);
      for (int c = 0; c < n; ++c) {
        const auto uc = static_cast<std::size_t>(c);
        const double h = 1e-6 * std::max(1.0, std::abs(x[uc]));
        auto xp = x, xm = x;
        xp[uc] += h;
        xm[uc] -= h;
        std::array<double, plant::MotorOde::kMaxSize> fp{}, fm{};
        ASSERT_EQ(ode.Derivatives(0.0, xp.data(), fp.data()), 0);
        ASSERT_EQ(ode.Derivatives(0.0, xm.data(), fm.data()), 0);
        for (int r = 0; r < n; ++r) {
          const auto ur = static_cast<std::size_t>(r);
          const double analytic = plant::DenseMatrixRef(jac.data(), n)(r, c);
          const double fd = (fp[ur] - fm[ur]) / (2.0 * h);
          const double f_scale = std::max(std::abs(fp[ur]), std::abs(fm[ur]));
          ASSERT_NEAR(analytic, fd, Tolerance(analytic, f_scale, h))
              << "lock " << lock << ": d f[" << r << "] / d x[" << c << "]";
        }
      }
    });
  }
}

TEST(MotorOde, JacobianMatchesFiniteDifferencesWithFrictionIncludingNearStandstill) {
  const core::MotorParams p = core::PaperMotor();
  plant::FrictionModel f;
  f.coulomb_Nm = 0.01;
  f.stiction_Nm = 0.03;
  f.stribeck_rad_s = 5.0;
  f.viscous_Nm_s = 1e-4;
  f.smoothing_rad_s = 0.5;
  plant::MotorOde ode(p, /*lock_rotor=*/false, /*track_energy=*/true, f);
  ode.SetInputs({40.0, -25.0, 10.0}, 0.02);
  const int n = ode.Size();
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> speed(-20.0, 20.0);  // where the friction bends
  for (int k = 0; k < 200; ++k) {
    std::array<double, plant::MotorOde::kMaxSize> x{3.0, -1.0, -2.0, speed(rng), 0.2, 0, 0, 0};
    std::array<double, plant::MotorOde::kMaxSize * plant::MotorOde::kMaxSize> jac{};
    ASSERT_EQ(ode.Jacobian(0.0, x.data(), plant::DenseMatrixRef(jac.data(), n)), 0);
    constexpr int kOmega = 3;
    const double h = 1e-6;
    auto xp = x, xm = x;
    xp[kOmega] += h;
    xm[kOmega] -= h;
    std::array<double, plant::MotorOde::kMaxSize> fp{}, fm{};
    ASSERT_EQ(ode.Derivatives(0.0, xp.data(), fp.data()), 0);
    ASSERT_EQ(ode.Derivatives(0.0, xm.data(), fm.data()), 0);
    for (const int r : {kOmega, plant::MotorOde::kLoadEnergy}) {
      const auto ur = static_cast<std::size_t>(r);
      const double analytic = plant::DenseMatrixRef(jac.data(), n)(r, kOmega);
      const double fd = (fp[ur] - fm[ur]) / (2.0 * h);
      ASSERT_NEAR(analytic, fd, 1e-6 * std::abs(analytic) + 1e-5)
          << "d f[" << r << "] / d omega at omega = " << x[kOmega];
    }
  }
}

}  // namespace
}  // namespace bldc
