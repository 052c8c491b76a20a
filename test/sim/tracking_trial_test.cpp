// The tracking benchmark's trial (scripts/bench track) on two seeds. The bounds are looser than
// issue 14's targets, which the benchmark reports: they catch a regression (an estimator that
// stops following, a cascade that stops using it, a scenario that stops changing), not a miss
// of a target.

#include "bldc/sim/tracking_trial.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace bldc::sim::tracking_test {
namespace {

constexpr auto kOnline = static_cast<std::size_t>(TrackingRun::kOnline);
constexpr auto kFrozen = static_cast<std::size_t>(TrackingRun::kFrozen);
constexpr auto kTruth = static_cast<std::size_t>(TrackingRun::kTruth);

TrackingTrialResult Trial(std::uint64_t seed) {
  TrackingTrialConfig c;
  c.seed = seed;
  c.excitation_run = false;
  return RunTrackingTrial(c);
}

TEST(TrackingTrial, TheWindowsArePassesOfThePapersAndTheScheduleIsInPlantTime) {
  const TrackingTimeline t;
  const auto w = TrackingWindows(t);
  ASSERT_EQ(w.size(), 15u);
  EXPECT_DOUBLE_EQ(w[3].from_s, 1.15);
  EXPECT_DOUBLE_EQ(w[14].to_s, 5.0);
  const core::ParameterSchedule s = TrackingSchedule(t, 0.05);
  EXPECT_DOUBLE_EQ(s.ValueAt(core::ScheduledParam::kRs, 0.05 + 1.5), 1.15);
  EXPECT_DOUBLE_EQ(s.ValueAt(core::ScheduledParam::kJ, 0.05 + 2.5), 1.5);
  EXPECT_DOUBLE_EQ(s.ValueAt(core::ScheduledParam::kJ, 0.05 + 3.0), 1.0);
  EXPECT_DOUBLE_EQ(s.LoadAt(0.05 + 4.5), 0.02);
}

TEST(TrackingTrial, OnLineTheEstimatesFollowTheMotorWhereFrozenOnesDoNot) {
  for (const std::uint64_t seed : {1u, 2u}) {
    const TrackingTrialResult r = Trial(seed);
    const TrackingOutcome& on = r.runs[kOnline];
    const TrackingOutcome& frozen = r.runs[kFrozen];
    ASSERT_TRUE(on.controlled) << "seed " << seed;
    EXPECT_EQ(on.fault, "") << "seed " << seed;
    EXPECT_EQ(frozen.fault, "") << "seed " << seed;
    // The targets: Rs and J 2 %, L and ep 1 % (over seeds 1-20: Rs 3.0 %, L 0.7 %, ep 0.3 %,
    // J 3.0 % after its step back in the sine and 11.5 % after the step up: frozen, 33 %).
    EXPECT_LT(on.max_rel_error[0], 0.05) << "Rs, seed " << seed;
    EXPECT_LT(on.max_rel_error[1], 0.02) << "L, seed " << seed;
    EXPECT_LT(on.max_rel_error[2], 0.01) << "ep, seed " << seed;
    EXPECT_LT(on.j_step_max_rel_error[1], 0.1) << "J back in the sine, seed " << seed;
    EXPECT_LT(on.j_step_max_rel_error[2], 0.2) << "J up in the sine, seed " << seed;
    EXPECT_LT(on.winding_max_error_K, 20.0) << "seed " << seed;
    // Frozen, the estimate is as far off as the motor moved: Rs 1/1.3, J 1/1.5.
    EXPECT_GT(frozen.max_rel_error[0], 0.2) << "seed " << seed;
    EXPECT_GT(frozen.j_step_max_rel_error[2], 0.3) << "seed " << seed;
    EXPECT_GT(frozen.winding_max_error_K, 60.0) << "seed " << seed;
    EXPECT_LT(on.peak_true_current_A, 11.0) << "seed " << seed;
  }
}

TEST(TrackingTrial, GivenTheTruthAtEverySampleTheCascadeTracksAsOnTheConstantMotor) {
  const TrackingTrialResult r = Trial(1);
  const TrackingOutcome& truth = r.runs[kTruth];
  ASSERT_TRUE(truth.controlled);
  EXPECT_EQ(truth.fault, "");
  for (const double e : truth.max_rel_error) EXPECT_EQ(e, 0.0);
  // 0.1-0.25 rad/s in every window, J steps included (the paper's experiment: 0.16-0.23).
  for (std::size_t w = 0; w < truth.rms_rad_s.size(); ++w) {
    EXPECT_LT(truth.rms_rad_s[w], 0.5) << "window " << w;
  }
  // After the last change (the last sine window), on line within 1.2x the truth's (the target;
  // measured 1.3x) and the frozen run 13x worse.
  const double on = r.runs[kOnline].rms_rad_s.back();
  const double frozen = r.runs[kFrozen].rms_rad_s.back();
  EXPECT_LT(on, 2.0 * truth.rms_rad_s.back());
  EXPECT_GT(frozen, 5.0 * on);
}

}  // namespace
}  // namespace bldc::sim::tracking_test
