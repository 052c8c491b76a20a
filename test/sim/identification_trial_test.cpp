#include "bldc/sim/identification_trial.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace bldc::sim {
namespace {

double RelErr(double estimate, double truth) { return std::abs(estimate - truth) / truth; }

void ExpectWithin(const core::MotorParams& e, const core::MotorParams& t, double bound,
                  const char* what) {
  EXPECT_LT(RelErr(e.Rs_Ohm, t.Rs_Ohm), bound) << what << " Rs";
  EXPECT_LT(RelErr(e.L_H, t.L_H), bound) << what << " L";
  EXPECT_LT(RelErr(e.ep_Nm_A, t.ep_Nm_A), bound) << what << " ep";
  EXPECT_LT(RelErr(e.J_kgm2, t.J_kgm2), bound) << what << " J";
}

// Looser than the benchmark's targets (1 %, scripts/bench identify), so that only a regression
// fails: on seeds 1–3 of the paper's experiment at 20 dB with a 12-bit encoder the fit is
// within 2 % of every parameter, its reported σ within 3× the bound, and noise-free within
// 0.05 %.
TEST(IdentificationTrial, TheFitIsWithinTwoPercentAt20dBAndItsSigmaNearTheBound) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    TrialConfig t;
    t.motor = BenchMotors()[0];
    t.seed = seed;
    const TrialResult r = RunIdentificationTrial(t);
    ASSERT_EQ(r.refined.status, core::FitStatus::kConverged) << "seed " << seed;
    ExpectWithin(r.refined.params, r.truth, 0.02, "20 dB");
    EXPECT_GT(r.crb_sigma.ep_Nm_A, 0.0);
    EXPECT_LT(r.refined.sigma.ep_Nm_A, 3.0 * r.crb_sigma.ep_Nm_A);
    EXPECT_GT(r.refined.sigma.ep_Nm_A, r.crb_sigma.ep_Nm_A / 3.0);
    EXPECT_LT(r.refined.sigma.J_kgm2, 3.0 * r.crb_sigma.J_kgm2);
    EXPECT_LT(r.peak_true_current_A, 10.5);
  }
}

// The benchmark's target is 1.5× (scripts/bench identify: ≤ 1.02× on seeds 1–20 of the paper's
// motor); the regression bound here is that target on two seeds.
TEST(IdentificationTrial, ControlOnTheFitTracksTheSineWithinOneAndAHalfTimesTheTruthsError) {
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    TrialConfig t;
    t.motor = BenchMotors()[0];
    t.seed = seed;
    t.control_s = 1.0;
    const TrialResult r = RunIdentificationTrial(t);
    for (const ControlOutcome& c : r.control) {
      ASSERT_TRUE(c.controlled) << "seed " << seed;
      EXPECT_EQ(c.fault, "") << "seed " << seed;
      for (double rms : c.rms_rad_s) EXPECT_TRUE(std::isfinite(rms)) << "seed " << seed;
    }
    const double fit = r.control[static_cast<std::size_t>(ControlOn::kRefined)].rms_rad_s[2];
    const double truth = r.control[static_cast<std::size_t>(ControlOn::kTruth)].rms_rad_s[2];
    const double paper = r.control[static_cast<std::size_t>(ControlOn::kAlgebraic)].rms_rad_s[2];
    EXPECT_GT(truth, 0.0);
    EXPECT_LT(fit, 1.5 * truth) << "seed " << seed;
    EXPECT_GE(paper, 0.9 * truth) << "seed " << seed;  // the truth is the better reference
  }
}

// Seeds 3 and 7 of the large motor left its algebraic ep 35–38 % high: control on it tripped
// the 15 A over-current within 20 ms of the control start. Held at rest until the fit arrives,
// the worst true current over seeds 1–20 is 9.6 A (scripts/bench identify --motors large).
TEST(IdentificationTrial, OnTheLargeMotorControlOnTheFitStaysWithinTheCurrentLimit) {
  for (const std::uint64_t seed : {3u, 7u}) {
    TrialConfig t;
    t.motor = BenchMotors()[2];
    t.seed = seed;
    t.control_s = 1.0;
    const TrialResult r = RunIdentificationTrial(t);
    const ControlOutcome& fit = r.control[static_cast<std::size_t>(ControlOn::kRefined)];
    ASSERT_TRUE(fit.controlled) << "seed " << seed;
    EXPECT_EQ(fit.fault, "") << "seed " << seed;
    EXPECT_LT(fit.peak_true_current_A, 10.5) << "seed " << seed;
  }
}

// In a 10 ms window the paper's estimate is implausible (control refused on seeds 1–20); the
// drive then waits for the fit with the bridge open and controls on it.
TEST(IdentificationTrial, ATenMillisecondWindowControlsOnTheFitWhenTheAlgebraicOneIsRefused) {
  TrialConfig t;
  t.motor = BenchMotors()[0];
  t.window_s = 0.01;
  t.control_s = 1.0;
  const TrialResult r = RunIdentificationTrial(t);
  const ControlOutcome& fit = r.control[static_cast<std::size_t>(ControlOn::kRefined)];
  ASSERT_TRUE(fit.controlled);
  EXPECT_EQ(fit.fault, "");
  for (double rms : fit.rms_rad_s) EXPECT_LT(rms, 5.0);
  EXPECT_LT(fit.peak_true_current_A, 10.5);
}

TEST(IdentificationTrial, NoiseFreeEveryMotorIsWithinFiveHundredthsOfAPercent) {
  for (const BenchMotor& m : BenchMotors()) {
    TrialConfig t;
    t.motor = m;
    t.snr_db = std::numeric_limits<double>::infinity();
    const TrialResult r = RunIdentificationTrial(t);
    ASSERT_NE(r.refined.status, core::FitStatus::kFailed) << m.name;
    ExpectWithin(r.refined.params, r.truth, 5e-4, m.name.c_str());
  }
}

}  // namespace
}  // namespace bldc::sim
