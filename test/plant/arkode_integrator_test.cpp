#include "bldc/plant/arkode_integrator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace bldc::plant {
namespace {

// dx_k/dt = −rate_k·x_k: a closed-form reference. Counts Jacobian calls (ERK makes none).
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

// dx/dt = −1e7·x: stable, but stiff for an explicit method over 1 s.
class Stiff final : public OdeSystem {
 public:
  int Size() const noexcept override { return 1; }
  int Derivatives(double /*t_s*/, const double* x, double* dxdt) noexcept override {
    dxdt[0] = -1e7 * x[0];
    return 0;
  }
  int Jacobian(double /*t_s*/, const double* /*x*/, DenseMatrixRef jac) noexcept override {
    jac(0, 0) = -1e7;
    return 0;
  }
};

Tolerances Tight(int n) {
  return Tolerances{1e-10, std::vector<double>(static_cast<std::size_t>(n), 1e-14)};
}

class EachMethod : public ::testing::TestWithParam<ErkMethod> {};

TEST_P(EachMethod, IntegratesLinearDecayToItsTolerance) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 2.0};
  ErkOptions options;
  options.method = GetParam();
  ArkodeErkIntegrator integ(sys, x0, Tight(2), 0.0, options);
  for (int k = 1; k <= 20; ++k) {
    const double t = 0.01 * k;
    ASSERT_EQ(integ.AdvanceTo(t), Status::kOk);
    EXPECT_EQ(integ.Time_s(), t);
    EXPECT_NEAR(integ.State()[0], std::exp(-Decay::kRate0 * t), 1e-9);
    EXPECT_NEAR(integ.State()[1], 2.0 * std::exp(-Decay::kRate1 * t), 1e-9);
  }
  EXPECT_EQ(sys.jacobian_calls, 0);
  EXPECT_EQ(integ.Counters().jac_evals, 0);
  EXPECT_GT(integ.Counters().steps, 0);
  EXPECT_GT(integ.Counters().rhs_evals, 3 * integ.Counters().steps);  // ≥ 4 stages per step
}

INSTANTIATE_TEST_SUITE_P(Methods, EachMethod,
                         ::testing::Values(ErkMethod::kCashKarp45, ErkMethod::kDormandPrince45,
                                           ErkMethod::kZonneveld34),
                         [](const auto& p) {
                           switch (p.param) {
                             case ErkMethod::kCashKarp45:
                               return "CashKarp45";
                             case ErkMethod::kDormandPrince45:
                               return "DormandPrince45";
                             case ErkMethod::kZonneveld34:
                               return "Zonneveld34";
                           }
                           return "Unknown";
                         });

TEST(ArkodeErkIntegrator, ReinitRestartsFromTheGivenStateAndKeepsCountingWork) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  ArkodeErkIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  const long steps_before = integ.Counters().steps;
  const long rhs_before = integ.Counters().rhs_evals;
  const std::array<double, 2> x1{5.0, -1.0};
  ASSERT_EQ(integ.Reinit(1.0, x1), Status::kOk);
  EXPECT_EQ(integ.Time_s(), 1.0);
  EXPECT_EQ(integ.State()[0], 5.0);
  EXPECT_EQ(integ.Counters().steps, steps_before);
  EXPECT_EQ(integ.Counters().rhs_evals, rhs_before);
  EXPECT_EQ(integ.Counters().reinits, 1);
  ASSERT_EQ(integ.AdvanceTo(1.2), Status::kOk);
  EXPECT_NEAR(integ.State()[0], 5.0 * std::exp(-Decay::kRate0 * 0.2), 1e-9);
  EXPECT_NEAR(integ.State()[1], -std::exp(-Decay::kRate1 * 0.2), 1e-9);
  EXPECT_GT(integ.Counters().steps, steps_before);
}

TEST(ArkodeErkIntegrator, ReinitFromItsOwnStateViewIsAllowed) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  ArkodeErkIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  const double x_at_0_1 = integ.State()[0];
  ASSERT_EQ(integ.Reinit(integ.Time_s(), integ.State()), Status::kOk);
  EXPECT_EQ(integ.State()[0], x_at_0_1);
  ASSERT_EQ(integ.AdvanceTo(0.2), Status::kOk);
  EXPECT_NEAR(integ.State()[0], std::exp(-Decay::kRate0 * 0.2), 1e-9);
}

TEST(ArkodeErkIntegrator, StaysAccurateWhenRestartedEveryPeriodWithOrWithoutReusingTheStep) {
  for (const bool reuse : {true, false}) {
    Decay sys;
    const std::array<double, 2> x0{1.0, 1.0};
    ErkOptions options;
    options.reuse_step_across_reinit = reuse;
    ArkodeErkIntegrator integ(sys, x0, Tight(2), 0.0, options);
    for (int k = 1; k <= 200; ++k) {
      ASSERT_EQ(integ.Reinit(integ.Time_s(), integ.State()), Status::kOk);
      ASSERT_EQ(integ.AdvanceTo(1e-4 * k), Status::kOk);
    }
    EXPECT_NEAR(integ.State()[0], std::exp(-Decay::kRate0 * 0.02), 1e-9) << "reuse " << reuse;
    EXPECT_NEAR(integ.State()[1], std::exp(-Decay::kRate1 * 0.02), 1e-9) << "reuse " << reuse;
    EXPECT_EQ(integ.Counters().reinits, 200);
  }
}

TEST(ArkodeErkIntegrator, ReportsNonFiniteDerivativesAsAStatusWithoutThrowing) {
  GoesNonFinite sys;
  const std::array<double, 1> x0{0.0};
  ArkodeErkIntegrator integ(sys, x0, Tight(1));
  ASSERT_EQ(integ.AdvanceTo(0.25), Status::kOk);
  Status s = Status::kOk;
  EXPECT_NO_THROW(s = integ.AdvanceTo(1.0));
  EXPECT_NE(s, Status::kOk);
  EXPECT_LT(integ.LastFlag(), 0);
  EXPECT_FALSE(integ.LastErrorMessage().empty());
  EXPECT_LT(integ.Time_s(), 1.0);
}

TEST(ArkodeErkIntegrator, ReportsTooMuchWorkOnAStiffSystem) {
  Stiff sys;
  const std::array<double, 1> x0{1.0};
  ErkOptions options;
  options.max_steps_per_call = 1000;
  ArkodeErkIntegrator integ(sys, x0, Tolerances{1e-6, {1e-10}}, 0.0, options);
  EXPECT_EQ(integ.AdvanceTo(1.0), Status::kTooMuchWork);
  EXPECT_LT(integ.LastFlag(), 0);
  EXPECT_NE(ArkodeErkIntegrator::FlagName(integ.LastFlag()).find("TOO_MUCH_WORK"),
            std::string::npos);
  EXPECT_LT(integ.Time_s(), 1.0);
  EXPECT_LT(std::abs(integ.State()[0]), 1e-3);  // stable all the same: it did decay
}

TEST(ArkodeErkIntegrator, RejectsTimeGoingBackwardsAndNonFiniteReinit) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  ArkodeErkIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_EQ(integ.AdvanceTo(0.05), Status::kInvalidTime);
  EXPECT_EQ(integ.AdvanceTo(std::numeric_limits<double>::quiet_NaN()), Status::kInvalidTime);
  const std::array<double, 2> bad{1.0, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(integ.Reinit(0.1, bad), Status::kInvalidInput);
  const std::array<double, 1> short_x{1.0};
  EXPECT_EQ(integ.Reinit(0.1, short_x), Status::kInvalidInput);
  const std::array<double, 2> good{1.0, 1.0};
  EXPECT_EQ(integ.Reinit(std::numeric_limits<double>::infinity(), good), Status::kInvalidTime);
  EXPECT_EQ(integ.Time_s(), 0.1);
  EXPECT_EQ(integ.Counters().reinits, 0);
}

TEST(ArkodeErkIntegrator, TreatsAnAdvanceWithinRoundOffAsDone) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  ArkodeErkIntegrator integ(sys, x0, Tight(2));
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_EQ(integ.AdvanceTo(std::nextafter(0.1, 1.0)), Status::kOk);
}

TEST(ArkodeErkIntegrator, RejectsBadTolerancesAndOptionsWithAMessageNamingTheField) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  auto message = [&](const Tolerances& tol, const ErkOptions& options = {}) -> std::string {
    try {
      ArkodeErkIntegrator integ(sys, x0, tol, 0.0, options);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  auto with = [](auto edit) {
    ErkOptions o;
    edit(o);
    return o;
  };
  EXPECT_NE(message({0.0, {1e-8, 1e-8}}).find("rtol"), std::string::npos);
  EXPECT_NE(message({1e-6, {1e-8}}).find("atol has 1 entries"), std::string::npos);
  EXPECT_NE(message({1e-6, {1e-8, -1.0}}).find("atol[1]"), std::string::npos);
  EXPECT_NE(message(Tight(2), with([](ErkOptions& o) { o.max_steps_per_call = 0; }))
                .find("max_steps_per_call"),
            std::string::npos);
  EXPECT_NE(message(Tight(2), with([](ErkOptions& o) { o.initial_step_s = -1.0; }))
                .find("initial_step_s"),
            std::string::npos);
  EXPECT_NE(message(Tight(2), with([](ErkOptions& o) {
                      o.max_step_s = std::numeric_limits<double>::quiet_NaN();
                    }))
                .find("max_step_s"),
            std::string::npos);
  EXPECT_NE(message(Tight(2), with([](ErkOptions& o) { o.method = static_cast<ErkMethod>(9); }))
                .find("method"),
            std::string::npos);
  EXPECT_EQ(message(Tight(2)), "no exception");
  const std::array<double, 1> wrong_size{1.0};
  EXPECT_THROW({ ArkodeErkIntegrator integ(sys, wrong_size, Tight(2)); }, std::invalid_argument);
}

TEST(ArkodeErkIntegrator, HonoursTheMaximumStep) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  ErkOptions options;
  options.max_step_s = 1e-3;
  ArkodeErkIntegrator integ(sys, x0, Tolerances{1e-3, {1e-3, 1e-3}}, 0.0, options);
  ASSERT_EQ(integ.AdvanceTo(0.1), Status::kOk);
  EXPECT_GE(integ.Counters().steps, 100);
}

TEST(ArkodeErkIntegrator, NamesSundialsFlags) {
  EXPECT_EQ(ArkodeErkIntegrator::FlagName(-1), "ARK_TOO_MUCH_WORK");
  EXPECT_FALSE(ArkodeErkIntegrator::FlagName(-12345).empty());
}

TEST(ArkodeErkIntegrator, CanBeMovedAndKeepsIntegrating) {
  Decay sys;
  const std::array<double, 2> x0{1.0, 1.0};
  ArkodeErkIntegrator a(sys, x0, Tight(2));
  ASSERT_EQ(a.AdvanceTo(0.1), Status::kOk);
  ArkodeErkIntegrator b(std::move(a));
  ASSERT_EQ(b.AdvanceTo(0.2), Status::kOk);
  EXPECT_NEAR(b.State()[0], std::exp(-Decay::kRate0 * 0.2), 1e-9);
  ArkodeErkIntegrator c(sys, x0, Tight(2));
  c = std::move(b);
  EXPECT_EQ(c.Time_s(), 0.2);
  EXPECT_EQ(c.Size(), 2);
}

}  // namespace
}  // namespace bldc::plant
