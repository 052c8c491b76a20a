// ReplayIdentification on synthetic samples: which voltage it integrates, and the window.

#include "bldc/replay/replay_identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace bldc::replay {
namespace {

// 50 ms at 100 us of smooth, exciting signals (not a motor: only the bookkeeping is tested).
std::vector<LoggedSample> Stage(bool report_applied) {
  std::vector<LoggedSample> s(500);
  for (std::size_t n = 0; n < s.size(); ++n) {
    const double t = static_cast<double>(n) * 1e-4;
    LoggedSample& x = s[n];
    x.t_s = 3.0 + t;  // the drive's time base need not start at 0
    x.stage_time_s = t;
    x.omega_rad_s = 400.0 * t + 5.0 * std::sin(900.0 * t);
    x.theta_rad = 200.0 * t * t;
    for (std::size_t k = 0; k < 3; ++k) {
      const double phase = static_cast<double>(k) * 2.1;
      x.i_A[k] = 3.0 * std::sin(600.0 * t - phase) + 0.5 * std::cos(1700.0 * t + phase);
      x.u_V[k] = 70.0 * std::sin(600.0 * t - phase + 0.3);
    }
    if (report_applied && n > 0) {
      x.u_applied_V = s[n - 1].u_V;
      x.u_applied_valid = true;
    }
  }
  return s;
}

TEST(ReplayIdentification, FallsBackToThePreviousCommandWhereNoAppliedVoltageIsReported) {
  const ReplayResult with_report = ReplayIdentification(Stage(true), {});
  const ReplayResult without = ReplayIdentification(Stage(false), {});
  EXPECT_EQ(with_report.commanded_fallbacks, 0);
  EXPECT_EQ(without.commanded_fallbacks, 499);  // every sample but the origin
  EXPECT_EQ(with_report.estimate.params.Rs_Ohm, without.estimate.params.Rs_Ohm);
  EXPECT_EQ(with_report.estimate.params.L_H, without.estimate.params.L_H);
  EXPECT_EQ(with_report.estimate.ep_over_J, without.estimate.ep_over_J);
}

TEST(ReplayIdentification, CommandedModeIgnoresTheAppliedReport) {
  std::vector<LoggedSample> s = Stage(true);
  for (LoggedSample& x : s) x.u_applied_V = {0.0, 0.0, 0.0};  // a stage that applied nothing
  ReplayConfig commanded;
  commanded.voltage = VoltageSource::kCommanded;
  const ReplayResult a = ReplayIdentification(s, commanded);
  const ReplayResult b = ReplayIdentification(Stage(true), {});
  const ReplayResult zero = ReplayIdentification(s, {});
  EXPECT_EQ(a.estimate.params.Rs_Ohm, b.estimate.params.Rs_Ohm);
  EXPECT_NE(zero.estimate.params.Rs_Ohm, b.estimate.params.Rs_Ohm);
}

TEST(ReplayIdentification, AWindowUsesOnlyTheSamplesUpToItAndTheTraceHasOnePointEach) {
  ReplayConfig c;
  c.window_s = 0.02;
  c.keep_trace = true;
  const ReplayResult r = ReplayIdentification(Stage(true), c);
  EXPECT_EQ(r.samples_used, 201);
  EXPECT_NEAR(r.last_stage_time_s, 0.02, 1e-12);
  ASSERT_EQ(r.trace.size(), 201u);
  EXPECT_EQ(r.trace.back().estimate.params.L_H, r.estimate.params.L_H);
}

TEST(ReplayIdentification, RefusesAWindowBeyondTheStageAndAnEmptyStage) {
  ReplayConfig c;
  c.window_s = 0.1;
  EXPECT_THROW(ReplayIdentification(Stage(true), c), std::invalid_argument);
  EXPECT_THROW(ReplayIdentification({}, {}), std::invalid_argument);
  ReplayConfig none;
  none.electrical.use_phase = {false, false, false};
  EXPECT_FALSE(ValidateReplayConfig(none).empty());
}

}  // namespace
}  // namespace bldc::replay
