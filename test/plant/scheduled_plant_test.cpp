// The plant under a parameter schedule: a step restarts the integrator at its exact time (a
// discontinuity of the right-hand side), a ramp is integrated as a function of time; both
// integrators.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "bldc/plant/motor_plant.hpp"

namespace bldc::plant::schedule_test {
namespace {

constexpr double kPeriod_s = 1e-4;

using core::ChangeKind;
using core::ScheduledParam;

class ScheduledPlant : public ::testing::TestWithParam<IntegratorKind> {
 protected:
  PlantConfig LockedRotor() const {
    PlantConfig c;
    c.lock_rotor = true;
    c.initial.theta_rad = 0.7;
    c.integrator = GetParam();
    return c;
  }
};

TEST_P(ScheduledPlant, AnRsStepInsideAPeriodRestartsTheRlResponseAtItsExactTime) {
  PlantConfig c = LockedRotor();
  constexpr double kStep_s = 0.01237;  // 37 % into a period
  constexpr double kFactor = 1.3;
  c.schedule.changes = {{ScheduledParam::kRs, ChangeKind::kStep, kStep_s, kStep_s, kFactor}};
  MotorPlant plant(c);
  constexpr double kU_V = 10.0;
  const double r0 = c.params.Rs_Ohm;
  const double r1 = kFactor * r0;
  const double L = c.params.L_H;
  const double i_step_A = kU_V / r0 * (1.0 - std::exp(-kStep_s * r0 / L));
  double max_error_A = 0.0;
  for (int n = 1; n <= 300; ++n) {
    ASSERT_EQ(plant.Step({kU_V, 0.0, 0.0}, kPeriod_s), Status::kOk);
    const double t_s = plant.Time_s();
    const double expected_A =
        t_s < kStep_s ? kU_V / r0 * (1.0 - std::exp(-t_s * r0 / L))
                      : kU_V / r1 + (i_step_A - kU_V / r1) * std::exp(-(t_s - kStep_s) * r1 / L);
    max_error_A = std::max(max_error_A, std::abs(plant.TrueState().i_A[0] - expected_A));
    EXPECT_EQ(plant.TrueParams().Rs_Ohm, t_s >= kStep_s ? r1 : r0) << t_s;
  }
  // Taking the step at the next period boundary instead is off by ~ΔR·i·0.63·Ts/L ≈ 0.01 A.
  EXPECT_LT(max_error_A, 2e-5 * kU_V / r0) << "max error " << max_error_A << " A";
}

TEST_P(ScheduledPlant, AnRsRampFollowsTheTimeVaryingRlEquation) {
  // L·di/dt = U − R(t)·i with R(t) = R0·(1 + a·t): i(t) = U/L·∫0^t exp(−(Φ(t) − Φ(s))) ds,
  // Φ(t) = R0/L·(t + a·t²/2); the integral by Simpson's rule on a fine grid.
  PlantConfig c = LockedRotor();
  constexpr double kEnd_s = 0.02;
  c.schedule.changes = {{ScheduledParam::kRs, ChangeKind::kRamp, 0.0, kEnd_s, 1.5}};
  MotorPlant plant(c);
  constexpr double kU_V = 10.0;
  const double r0 = c.params.Rs_Ohm;
  const double L = c.params.L_H;
  const double a = 0.5 / kEnd_s;
  const auto phi = [&](double t) { return r0 / L * (t + 0.5 * a * t * t); };
  const auto exact = [&](double t) {
    constexpr int kN = 4000;
    const double h = t / kN;
    double sum = 0.0;
    for (int k = 0; k <= kN; ++k) {
      const double w = (k == 0 || k == kN) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
      sum += w * std::exp(-(phi(t) - phi(k * h)));
    }
    return kU_V / L * sum * h / 3.0;
  };
  double max_error_A = 0.0;
  for (int n = 1; n <= 200; ++n) {
    ASSERT_EQ(plant.Step({kU_V, 0.0, 0.0}, kPeriod_s), Status::kOk);
    if (n % 20 == 0) {
      max_error_A =
          std::max(max_error_A, std::abs(plant.TrueState().i_A[0] - exact(plant.Time_s())));
    }
  }
  EXPECT_NEAR(plant.TrueParams().Rs_Ohm, 1.5 * r0, 1e-12);
  EXPECT_LT(max_error_A, 2e-5 * kU_V / r0) << "max error " << max_error_A << " A";
}

TEST_P(ScheduledPlant, AJStepAndAScheduledLoadRampActOnTheRotor) {
  // Coasting rotor, no current: J·dω/dt = −τ(t); τ ramps 0 → 0.01 N·m over [2, 4] ms, J doubles
  // at 3 ms. ω(6 ms) = −[∫0^3ms τ/J0 + ∫3ms^6ms τ/(2·J0)].
  PlantConfig c;
  c.integrator = GetParam();
  c.rtol = c.atol = 1e-11;  // the BDF restarts each period: at 1e-7 its error adds up to 1e-5
  c.load.active = LoadActive::kAlways;
  c.schedule.changes = {{ScheduledParam::kLoad, ChangeKind::kRamp, 0.002, 0.004, 0.01},
                        {ScheduledParam::kJ, ChangeKind::kStep, 0.003, 0.003, 2.0}};
  MotorPlant plant(c);
  plant.SetBridgeEnabled(false);
  for (int n = 0; n < 60; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, kPeriod_s), Status::kOk);
  const double j0 = c.params.J_kgm2;
  // τ = 5·(t − 2 ms) N·m/s on the ramp: ∫2..3 ms = 2.5e-6; ∫3..4 ms = 7.5e-6; ∫4..6 ms = 2e-5.
  const double expected = -(2.5e-6 / j0 + (7.5e-6 + 2e-5) / (2.0 * j0));
  EXPECT_NEAR(plant.TrueState().omega_rad_s, expected, 1e-7 * std::abs(expected));
  EXPECT_NEAR(plant.LoadTorque_Nm(), 0.01, 1e-15);
  EXPECT_EQ(plant.TrueParams().J_kgm2, 2.0 * j0);
}

TEST_P(ScheduledPlant, AnEmptyScheduleIsBitForBitThePlantWithout) {
  PlantConfig with = LockedRotor();
  with.lock_rotor = false;
  with.initial.omega_rad_s = 20.0;
  with.load.constant_Nm = 0.01;
  with.schedule.changes = {{ScheduledParam::kRs, ChangeKind::kStep, 1.0, 1.0, 1.2}};  // later
  PlantConfig without = with;
  without.schedule.changes.clear();
  MotorPlant a(with), b(without);
  for (int n = 0; n < 200; ++n) {
    const core::PhaseArray u{30.0 * std::sin(n * 0.05), 0.0, -20.0};
    ASSERT_EQ(a.Step(u, kPeriod_s), Status::kOk);
    ASSERT_EQ(b.Step(u, kPeriod_s), Status::kOk);
  }
  EXPECT_EQ(a.TrueState().i_A, b.TrueState().i_A);
  EXPECT_EQ(a.TrueState().omega_rad_s, b.TrueState().omega_rad_s);
}

INSTANTIATE_TEST_SUITE_P(BothIntegrators, ScheduledPlant,
                         ::testing::Values(IntegratorKind::kCvodeBdf, IntegratorKind::kArkodeErk),
                         [](const auto& p) {
                           return std::string(p.param == IntegratorKind::kCvodeBdf ? "Cvode"
                                                                                   : "ArkodeErk");
                         });

TEST(ScheduledPlantConfig, ABadScheduleIsRefusedNamingTheChange) {
  PlantConfig c;
  c.schedule.changes = {{ScheduledParam::kL, ChangeKind::kRamp, 0.5, 0.4, 1.1}};
  EXPECT_EQ(ValidatePlantConfig(c),
            "schedule.changes[0].end_s must be finite and after start_s = 0.5 (a ramp), got 0.4");
}

}  // namespace
}  // namespace bldc::plant::schedule_test
