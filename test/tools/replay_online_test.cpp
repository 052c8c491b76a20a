// ReplayOnline on synthetic samples: where the estimator starts and is moved, and which voltage
// it is fed. (That it repeats the live run is replay_online_test.py's, on a recorded run.)

#include "bldc/replay/replay_online.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace bldc::replay::online_test {
namespace {

// 0.1 s at 100 us of smooth signals (not a motor: only the bookkeeping is tested).
std::vector<LoggedSample> Stage(bool report_applied) {
  std::vector<LoggedSample> s(1000);
  for (std::size_t n = 0; n < s.size(); ++n) {
    const double t = static_cast<double>(n) * 1e-4;
    LoggedSample& x = s[n];
    x.t_s = 2.0 + t;
    x.stage_time_s = t;
    x.theta_rad = 150.0 * t;
    x.omega_rad_s = 150.0;
    for (std::size_t k = 0; k < 3; ++k) {
      const double phase = static_cast<double>(k) * 2.0943951023931953;
      x.i_A[k] = 2.0 * std::sin(150.0 * t - phase) + 0.3 * std::cos(900.0 * t + phase);
      x.u_V[k] = 60.0 * std::sin(150.0 * t - phase + 0.2);
    }
    if (report_applied && n > 0) {
      x.u_applied_V = s[n - 1].u_V;
      x.u_applied_valid = true;
    }
  }
  return s;
}

core::IdentifiedParams Estimate(double scale, bool plausible) {
  core::IdentifiedParams e;
  e.params = {0.7 * scale, 2.8e-3 * scale, 0.5 * scale, 2e-4 * scale};
  e.ep_over_J = e.params.ep_Nm_A / e.params.J_kgm2;
  e.electrical_conditioned = plausible;
  e.mechanical_conditioned = true;
  return e;
}

TEST(ReplayOnline, StartsOnTheFirstPlausibleEstimateAndMovesToTheLaterOnesAtTheirSamples) {
  const std::vector<LoggedSample> s = Stage(true);
  OnlineReplayConfig c;
  c.keep_trace = true;
  // Control started on an estimate the drive could not use, then on the refined one at 40 ms.
  std::vector<OnlineRebase> rebases{{s[0].t_s, Estimate(1.0, false)},
                                    {s[400].t_s, Estimate(1.0, true)},
                                    {s[600].t_s + 0.5e-4, Estimate(1.1, true)}};  // no sample
  const OnlineReplayResult without = ReplayOnline(s, rebases, c);
  rebases.push_back({s[700].t_s, Estimate(1.2, true)});
  const OnlineReplayResult r = ReplayOnline(s, rebases, c);
  ASSERT_TRUE(r.started_s.has_value());
  EXPECT_NEAR(*r.started_s, 0.04, 1e-12);
  EXPECT_EQ(without.rebases_applied, 1);
  EXPECT_EQ(r.rebases_applied, 2);
  EXPECT_EQ(r.samples_used, 600);
  ASSERT_EQ(r.trace.size(), 600u);
  ASSERT_EQ(without.trace.size(), 600u);
  EXPECT_EQ(r.trace.front().t_s, s[400].t_s);
  // The last rebase acts from its sample (trace index 300) on, not before.
  EXPECT_EQ(r.trace[299].estimate.params.ep_Nm_A, without.trace[299].estimate.params.ep_Nm_A);
  EXPECT_EQ(r.trace[299].estimate.sigma.Rs_Ohm, without.trace[299].estimate.sigma.Rs_Ohm);
  EXPECT_NE(r.trace[300].estimate.params.ep_Nm_A, without.trace[300].estimate.params.ep_Nm_A);
}

TEST(ReplayOnline, NeverStartsWithoutAPlausibleEstimate) {
  const std::vector<LoggedSample> s = Stage(true);
  const OnlineReplayResult r = ReplayOnline(s, {{s[0].t_s, Estimate(1.0, false)}}, {});
  EXPECT_FALSE(r.started_s.has_value());
  EXPECT_EQ(r.samples_used, 0);
  EXPECT_EQ(r.estimate.state[core::kOnlineRs], core::OnlineState::kOff);
}

TEST(ReplayOnline, FallsBackToThePreviousCommandWhereNoAppliedVoltageIsReported) {
  const std::vector<OnlineRebase> start{{2.0, Estimate(1.0, true)}};
  const OnlineReplayResult with_report = ReplayOnline(Stage(true), start, {});
  const OnlineReplayResult without = ReplayOnline(Stage(false), start, {});
  EXPECT_EQ(with_report.commanded_fallbacks, 0);
  EXPECT_EQ(without.commanded_fallbacks, 999);  // every sample but the origin
  EXPECT_GT(with_report.estimate.electrical_rows, 0);
  EXPECT_EQ(with_report.estimate.params.Rs_Ohm, without.estimate.params.Rs_Ohm);
  EXPECT_EQ(with_report.estimate.sigma.L_H, without.estimate.sigma.L_H);
  EXPECT_EQ(with_report.estimate.tau_load_Nm, without.estimate.tau_load_Nm);
}

TEST(ReplayOnline, RebasesOfTakesControlsStartAndTheAppliedRefinedEstimatesOnly) {
  const std::vector<LoggedSample> s = Stage(true);
  const std::vector<ControlEstimate> published{
      {s[0].t_s, Estimate(1.0, true), false, false},   // control's start
      {s[400].t_s, Estimate(1.1, true), true, false},  // a refused fit
      {s[500].t_s, Estimate(1.2, true), true, true}};  // an applied one
  const std::vector<OnlineRebase> r = RebasesOf(s, published);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].sample_t_s, s[0].t_s);
  EXPECT_EQ(r[1].sample_t_s, s[500].t_s);
  // Control that waited for the fit starts on it at its first sample, or not at all.
  EXPECT_EQ(RebasesOf(s, {{s[0].t_s, Estimate(1.0, true), true, true}}).size(), 1u);
  EXPECT_TRUE(RebasesOf(s, {{s[0].t_s, Estimate(1.0, true), true, false}}).empty());
}

TEST(ReplayOnline, RefusesNoSamplesAndABadSetting) {
  EXPECT_THROW(ReplayOnline({}, {}, {}), std::invalid_argument);
  OnlineReplayConfig bad;
  bad.estimator.electrical_window_s = 0.0;
  EXPECT_FALSE(ValidateOnlineReplayConfig(bad).empty());
  EXPECT_THROW(ReplayOnline(Stage(true), {}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace bldc::replay::online_test
