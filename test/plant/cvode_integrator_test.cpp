#include "bldc/plant/cvode_integrator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace bldc::plant {
namespace {

// dx_k/dt = −rate_k·x_k: a closed-form reference.
class Decay final : public OdeSystem {
 public:
  int Size() const noexcept override { return 2; }
  int Derivatives(double /*t_s*/, const double* x, double* dxdt) noexcept override {
    dxdt[0] = -kRate0 * x[0];
    dxdt[1] = -kRate1 * x[1];
    return 0;
  }
  int Jacobian(double /*t_s*/, const double* /*x*/, DenseMatrixRef jac) noexcept override {
    ++jacobian_calls;
    jac(0, 0) = -kRate0;
    jac(1, 1) = -kRate1;
    return 0;
  }
  static constexpr double kRate0 = 3.0;
  static constexpr double kRate1 = 250.0;
  int jacobian_calls = 0;
};

// Returns NaN derivatives from t = 0.5 s on.
class GoesNonFinite final : public OdeSystem {
 public:
  int Size() const noexcept override { return 1; }
  int Derivatives(double t_s, const double* /*x*/, double* dxdt) noexcept override {
    dxdt[0] = t_s < 0.5 ? 1.0 : std::numeric_limits<double>::quiet_NaN();
    return 0;
  }
  int Jacobian(double /*t_s*/, const double* /*x*/, DenseMatrixRef /*jac*/) noexcept override {
    return 0;
  }
};

Tolerances Tight(int n) {
  return Tolerances{1e-10, std::vector<double>(static_cast<std::size_t>(n), 1e-14)};
}

TEST(CvodeIntegrator, IntegratesLinearDecayToItsTolerance) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 2.0};
  CvodeIntegrator integ(sys, x0, Tight(2));
  for (int k = 1; k <= 20; ++k) {
    const double t = 0.01 * k;
    ASSERT_EQ(integ.AdvanceTo(t), Status::kOk);
    EXPECT_EQ(integ.Time_s(), t);
    EXPECT_NEAR(integ.State()[0], std::exp(-Decay::kRate0 * t), 1e-9);
    EXPECT_NEAR(integ.State()[1], 2.0 * std::exp(-Decay::kRate1 * t), 1e-9);
  }
  EXPECT_GT(sys.jacobian_calls, 0);
  EXPECT_GT(integ.Counters().jac_evals, 0);
  EXPECT_GT(integ.Counters().steps, 0);
  EXPECT_GT(integ.Counters().rhs_evals, integ.Counters().steps / 2);
}

TEST(CvodeIntegrator, ReinitRestartsFromTheGivenStateAndKeepsCountingWork) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  CvodeIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  const long steps_before = integ.Counters().steps;
  const std::array<double, 2> x1{5.0, -1.0};
  ASSERT_EQ(integ.Reinit(1.0, x1), Status::kOk);
  EXPECT_EQ(integ.Time_s(), 1.0);
  EXPECT_EQ(integ.State()[0], 5.0);
  EXPECT_EQ(integ.Counters().steps, steps_before);
  EXPECT_EQ(integ.Counters().reinits, 1);
  ASSERT_EQ(integ.AdvanceTo(1.2), Status::kOk);
  EXPECT_NEAR(integ.State()[0], 5.0 * std::exp(-Decay::kRate0 * 0.2), 1e-9);
  EXPECT_NEAR(integ.State()[1], -std::exp(-Decay::kRate1 * 0.2), 1e-9);
  EXPECT_GT(integ.Counters().steps, steps_before);
}

TEST(CvodeIntegrator, ReinitFromItsOwnStateViewIsAllowed) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  CvodeIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  const double x_at_0_1 = integ.State()[0];
  ASSERT_EQ(integ.Reinit(integ.Time_s(), integ.State()), Status::kOk);
  EXPECT_EQ(integ.State()[0], x_at_0_1);
  ASSERT_EQ(integ.AdvanceTo(0.2), Status::kOk);
  EXPECT_NEAR(integ.State()[0], std::exp(-Decay::kRate0 * 0.2), 1e-9);
}

TEST(CvodeIntegrator, ReportsNonFiniteDerivativesAsAStatusWithoutThrowing) {
  GoesNonFinite sys;
  const std::array<double, 1> x0{0.0};
  CvodeIntegrator integ(sys, x0, Tight(1));
  ASSERT_EQ(integ.AdvanceTo(0.25), Status::kOk);
  Status s = Status::kOk;
  EXPECT_NO_THROW(s = integ.AdvanceTo(1.0));
  EXPECT_NE(s, Status::kOk);
  EXPECT_LT(integ.LastFlag(), 0);
  EXPECT_FALSE(integ.LastErrorMessage().empty());
  EXPECT_LT(integ.Time_s(), 1.0);
}

TEST(CvodeIntegrator, RejectsTimeGoingBackwardsAndNonFiniteReinit) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  CvodeIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_EQ(integ.AdvanceTo(0.05), Status::kInvalidTime);
  EXPECT_EQ(integ.AdvanceTo(std::numeric_limits<double>::quiet_NaN()), Status::kInvalidTime);
  const std::array<double, 2> bad{1.0, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(integ.Reinit(0.1, bad), Status::kInvalidInput);
  const std::array<double, 1> short_x{1.0};
  EXPECT_EQ(integ.Reinit(0.1, short_x), Status::kInvalidInput);
  EXPECT_EQ(integ.Time_s(), 0.1);
}

TEST(CvodeIntegrator, TreatsAnAdvanceWithinRoundOffAsDone) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  CvodeIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_EQ(integ.AdvanceTo(std::nextafter(0.1, 1.0)), Status::kOk);
}

TEST(CvodeIntegrator, RejectsBadTolerancesWithAMessageNamingTheField) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  auto message = [&](const Tolerances& tol) -> std::string {
    try {
      CvodeIntegrator integ(sys, x0, tol);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  EXPECT_NE(message({0.0, {1e-8, 1e-8}}).find("rtol"), std::string::npos);
  EXPECT_NE(message({1e-6, {1e-8}}).find("atol has 1 entries"), std::string::npos);
  EXPECT_NE(message({1e-6, {1e-8, -1.0}}).find("atol[1]"), std::string::npos);
  const std::array<double, 1> wrong_size{1.0};
  EXPECT_THROW({ CvodeIntegrator integ(sys, wrong_size, Tight(2)); }, std::invalid_argument);
}

TEST(CvodeIntegrator, KeepsWorkingAfterAMove) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  CvodeIntegrator a(sys, x0, Tight(2));
  ASSERT_EQ(a.AdvanceTo(0.1), Status::kOk);
  CvodeIntegrator b(std::move(a));
  ASSERT_EQ(b.AdvanceTo(0.2), Status::kOk);
  EXPECT_NEAR(b.State()[0], std::exp(-Decay::kRate0 * 0.2), 1e-9);
  CvodeIntegrator c(sys, x0, Tight(2));
  c = std::move(b);
  ASSERT_EQ(c.AdvanceTo(0.3), Status::kOk);
  EXPECT_NEAR(c.State()[0], std::exp(-Decay::kRate0 * 0.3), 1e-9);
}

TEST(CvodeIntegrator, NamesSundialsFlags) {
  EXPECT_EQ(CvodeIntegrator::FlagName(-1), "CV_TOO_MUCH_WORK");
  EXPECT_EQ(CvodeIntegrator::FlagName(-8), "CV_RHSFUNC_FAIL");
  EXPECT_STREQ(ToString(Status::kRhsFailure), "kRhsFailure");
}

}  // namespace
}  // namespace bldc::plant
