#include "bldc/core/online_estimator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>

#include "../support/alloc_counter.hpp"
#include "../support/rk4_motor.hpp"
#include "bldc/core/control_core.hpp"

namespace bldc::core::online_test {
namespace {

constexpr double kTs = 1e-4;
constexpr double kEncoderCount_rad = 2.0 * std::numbers::pi / 4096.0;

/// The motor's parameters and load at motor time t.
struct Truth {
  MotorParams params = PaperMotor();
  double tau_load_Nm = 0.02;
};
using Schedule = std::function<Truth(double t_s)>;

/// The cascade (with the on-line estimator when the config says so) against the RK4 motor whose
/// parameters follow `schedule`, measured at 20 dB: each current with white noise of a tenth of
/// its running RMS, the angle quantised (floor) to a 12-bit encoder, ω with a tenth of its RMS.
struct ClosedLoop {
  ControlCoreConfig config;
  Schedule schedule;
  std::mt19937_64 rng{1};
  std::normal_distribution<double> normal{0.0, 1.0};
  bool noise = true;
  MotorStateVector x{};
  double t_s = 0.0;
  std::array<double, 4> sum_sq{};  // running Σ x² of i1..i3, ω
  std::int64_t samples = 0;
  double max_speed_error_rad_s = 0.0;  // after 0.2 s
  double sum_sq_speed_error = 0.0;     // after 0.3 s
  std::int64_t speed_error_samples = 0;
  double max_current_A = 0.0;
  double RmsSpeedError() const {
    return std::sqrt(sum_sq_speed_error /
                     static_cast<double>(std::max<std::int64_t>(1, speed_error_samples)));
  }

  ClosedLoop(ControlCoreConfig c, Schedule s) : config(c), schedule(std::move(s)) {}

  Measurement Measure() {
    const MotorState s = FromVector(x);
    ++samples;
    Measurement m{t_s, s.i_A, s.omega_rad_s, s.theta_rad};
    const std::array<double, 4> v{s.i_A[0], s.i_A[1], s.i_A[2], s.omega_rad_s};
    std::array<double, 4> noisy{};
    for (std::size_t k = 0; k < 4; ++k) {
      sum_sq[k] += v[k] * v[k];
      const double sigma = noise ? 0.1 * std::sqrt(sum_sq[k] / static_cast<double>(samples)) : 0.0;
      noisy[k] = v[k] + sigma * normal(rng);
    }
    m.i_A = {noisy[0], noisy[1], noisy[2]};
    m.omega_rad_s = noisy[3];
    m.theta_rad = std::floor(s.theta_rad / kEncoderCount_rad) * kEncoderCount_rad;
    return m;
  }

  /// Runs until motor time end_s; `each` sees the core after every sample.
  void Run(ControlCore& core, double end_s, const std::function<void(const ControlCore&)>& each) {
    StepTelemetry tel;
    while (t_s < end_s - 0.5 * kTs) {
      const PhaseArray u = core.Step(Measure(), &tel);
      const Truth truth = schedule(t_s);
      test::Rk4Advance(truth.params, x, u, truth.tau_load_Nm, kTs, 4);
      t_s += kTs;
      if (core.stage() == DriveState::kControl && t_s > 0.2) {
        max_speed_error_rad_s =
            std::max(max_speed_error_rad_s, std::abs(x[3] - tel.reference.omega_rad_s));
        if (t_s > 0.3) {
          sum_sq_speed_error += std::pow(x[3] - tel.reference.omega_rad_s, 2);
          ++speed_error_samples;
        }
        for (std::size_t k = 0; k < 3; ++k) max_current_A = std::max(max_current_A, std::abs(x[k]));
      }
      if (each) each(core);
    }
  }
};

ControlCoreConfig OnlineConfig(bool excite) {
  ControlCoreConfig c;
  c.fit.sensor.encoder_count_rad = kEncoderCount_rad;
  c.online = true;
  c.online_estimator.excitation_enabled = excite;
  c.reference.kind = ReferenceKind::kConstant;
  c.reference.constant_rad_s = 150.0;
  return c;
}

IdentifiedParams Known(const MotorParams& p) {
  IdentifiedParams id;
  id.params = p;
  id.ep_over_J = p.ep_Nm_A / p.J_kgm2;
  id.electrical_conditioned = id.mechanical_conditioned = true;
  return id;
}

/// Largest |estimate / truth − 1| of one parameter over [from_s, to_s].
struct Tracking {
  double from_s;
  double to_s;
  double max_error = 0.0;
  void See(double t_s, double estimate, double truth) {
    if (t_s >= from_s && t_s <= to_s) {
      max_error = std::max(max_error, std::abs(estimate / truth - 1.0));
    }
  }
};

TEST(OnlineEstimator, BackEmfShapeIntegralIsTheAntiderivativeOfTheTrapezoid) {
  for (int n = 0; n < 1000; ++n) {
    const double th = -7.0 + 0.014 * n;
    const double h = 1e-6;
    const double slope = (BackEmfShapeIntegral(th + h) - BackEmfShapeIntegral(th - h)) / (2 * h);
    EXPECT_NEAR(slope, BackEmfShape(th), 1e-5) << th;
  }
  EXPECT_NEAR(BackEmfShapeIntegral(0.3), BackEmfShapeIntegral(0.3 + 2 * std::numbers::pi), 1e-12);
}

TEST(OnlineEstimator, ZeroTorqueShapesMakeNoTorqueAndKeepTheirSign) {
  for (int n = 0; n < 629; ++n) {
    const double th = 0.01 * n;
    const PhaseArray z = ZeroTorqueShapes(th);
    EXPECT_NEAR(TorqueCurrent(BackEmfShapes(th), z), 0.0, 1e-12) << th;
    for (double v : z) EXPECT_GT(v, 0.0) << th;
  }
}

TEST(OnlineEstimator, HoldsTheTruthOnANoiseFreeMotorThatDoesNotChange) {
  ClosedLoop loop(OnlineConfig(true), [](double) { return Truth{}; });
  loop.noise = false;
  ControlCore core(loop.config);
  ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
  loop.Run(core, 0.6, {});
  const OnlineEstimate& e = core.online().estimate();
  EXPECT_NEAR(e.params.Rs_Ohm / 0.7, 1.0, 0.01);
  EXPECT_NEAR(e.params.L_H / 2.87e-3, 1.0, 0.01);
  EXPECT_NEAR(e.params.ep_Nm_A / 0.5128, 1.0, 0.002);
  EXPECT_NEAR(e.tau_load_Nm, 0.02, 0.005);
  EXPECT_GT(e.electrical_rows, 0);
  EXPECT_GT(e.mechanical_rows, 0);
}

TEST(OnlineEstimator, FollowsAThirtyPercentRsRampAtConstantSpeedWithTheZeroTorqueCurrent) {
  const auto rs = [](double t) { return 0.7 * (1.0 + 0.3 * std::clamp(t - 0.3, 0.0, 1.0)); };
  for (unsigned seed = 1; seed <= 3; ++seed) {
    ClosedLoop loop(OnlineConfig(true), [&](double t) {
      Truth truth;
      truth.params.Rs_Ohm = rs(t);
      return truth;
    });
    loop.rng.seed(seed);
    ControlCore core(loop.config);
    ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
    Tracking rs_err{0.5, 1.6}, ep_err{0.2, 1.6}, l_err{0.2, 1.6};
    bool excited = false;
    loop.Run(core, 1.6, [&](const ControlCore& c) {
      const OnlineEstimate& e = c.online().estimate();
      rs_err.See(loop.t_s, e.params.Rs_Ohm, rs(loop.t_s));
      ep_err.See(loop.t_s, e.params.ep_Nm_A, 0.5128);
      l_err.See(loop.t_s, e.params.L_H, 2.87e-3);
      excited = excited || e.state[kOnlineRs] == OnlineState::kExciting;
    });
    std::printf(
        "Rs ramp, seed %u: max |error| from 200 ms after its start: Rs %.2f %%, L %.2f %%, "
        "ep %.2f %%; speed error max %.3f rad/s, peak |i| %.2f A\n",
        seed, 100 * rs_err.max_error, 100 * l_err.max_error, 100 * ep_err.max_error,
        loop.max_speed_error_rad_s, loop.max_current_A);
    EXPECT_TRUE(excited);
    EXPECT_LT(rs_err.max_error, 0.04);
    EXPECT_LT(ep_err.max_error, 0.01);
    EXPECT_LT(l_err.max_error, 0.1);
    EXPECT_TRUE(core.online().estimate().plausible);
    // The cascade followed: it uses the new Rs, rate-limited but there by now.
    EXPECT_NEAR(core.params_in_use().Rs_Ohm / rs(1.6), 1.0, 0.04);
    EXPECT_LT(loop.max_current_A, 10.0);
  }
}

TEST(OnlineEstimator, FreezesJAtConstantSpeedWithoutExcitation) {
  ClosedLoop loop(OnlineConfig(false), [](double t) {
    Truth truth;
    if (t >= 0.5) truth.params.J_kgm2 = 3.0e-4;
    return truth;
  });
  ControlCore core(loop.config);
  ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
  int frozen = 0, seen = 0;
  double j_min = 1.0, j_max = 0.0;
  loop.Run(core, 1.0, [&](const ControlCore& c) {
    if (loop.t_s < 0.45) return;  // the start's information has decayed (information_time_s)
    const OnlineEstimate& e = c.online().estimate();
    ++seen;
    if (e.state[kOnlineJ] == OnlineState::kFrozen) ++frozen;
    j_min = std::min(j_min, e.params.J_kgm2);
    j_max = std::max(j_max, e.params.J_kgm2);
  });
  std::printf("constant speed, no excitation: J frozen %.1f %% of the samples, J in [%.4g, %.4g]\n",
              100.0 * frozen / seen, j_min, j_max);
  EXPECT_GT(frozen, seen * 9 / 10);
  // Held where it was: not following the invisible step, and not wandering either.
  EXPECT_LT(j_max - j_min, 0.01 * j_max);
  EXPECT_NEAR(j_max / 2.0e-4, 1.0, 0.1);
}

TEST(OnlineEstimator, FollowsAJStepAtConstantSpeedWithTheIpDither) {
  // The dither alone (no zero-torque current, whose amps would raise the 20 dB noise).
  ControlCoreConfig config = OnlineConfig(true);
  config.online_estimator.zero_torque_current_A = 0.0;
  // Dither by configuration: as soon as J's σ / value passes 0.5 %.
  config.online_estimator.excite_j_above_relative_sigma = 0.01;
  config.online_estimator.drift_per_sqrt_s.J_kgm2 = 0.1;
  ClosedLoop loop(config, [](double t) {
    Truth truth;
    if (t >= 0.5) truth.params.J_kgm2 = 3.0e-4;
    return truth;
  });
  ControlCore core(loop.config);
  ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
  Tracking j_err{0.8, 1.5};
  double dithered_s = 0.0;
  loop.Run(core, 1.5, [&](const ControlCore& c) {
    j_err.See(loop.t_s, c.online().estimate().params.J_kgm2, loop.t_s >= 0.5 ? 3.0e-4 : 2.0e-4);
    if (c.online().request().ip_dither_A > 0.0) dithered_s += kTs;
  });
  std::printf(
      "J step at constant speed, dither on %.0f %% of the time: max |J error| from 300 ms "
      "after %.2f %%; speed error max %.3f rad/s\n",
      100 * dithered_s / 1.5, 100 * j_err.max_error, loop.max_speed_error_rad_s);
  EXPECT_GT(dithered_s, 0.1);
  EXPECT_LT(j_err.max_error, 0.15);
}

TEST(OnlineEstimator, FollowsAJStepDuringTheSine) {
  ControlCoreConfig config = OnlineConfig(false);
  config.reference.kind = ReferenceKind::kPaper;
  config.reference.paper = PaperTrajectory{100.0, 0.1, 100.0, 0.2, 100.0, 20.0};
  ClosedLoop loop(config, [](double t) {
    Truth truth;
    if (t >= 0.6) truth.params.J_kgm2 = 3.0e-4;
    return truth;
  });
  ControlCore core(loop.config);
  ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
  Tracking j_before{0.4, 0.6}, j_after{0.7, 1.2};
  loop.Run(core, 1.2, [&](const ControlCore& c) {
    const double j = c.online().estimate().params.J_kgm2;
    j_before.See(loop.t_s, j, 2.0e-4);
    j_after.See(loop.t_s, j, 3.0e-4);
  });
  std::printf("J step in the sine: max |J error| before %.2f %%, from 100 ms after %.2f %%\n",
              100 * j_before.max_error, 100 * j_after.max_error);
  EXPECT_LT(j_before.max_error, 0.05);
  EXPECT_LT(j_after.max_error, 0.08);
}

TEST(OnlineEstimator, TheExcitationCostsLittleSpeedError) {
  const auto rms = [](double zero_torque_A, double dither_A) {
    ControlCoreConfig config = OnlineConfig(true);
    config.online_estimator.zero_torque_current_A = zero_torque_A;
    config.online_estimator.ip_dither_A = dither_A;
    config.online_estimator.excitation_enabled = zero_torque_A > 0.0 || dither_A > 0.0;
    config.online_estimator.excite_j_above_relative_sigma = 0.01;  // dither throughout
    ClosedLoop loop(config, [](double) { return Truth{}; });
    ControlCore core(loop.config);
    EXPECT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
    loop.Run(core, 1.0, {});
    return loop.RmsSpeedError();
  };
  const double none = rms(0.0, 0.0);
  const double zero_torque = rms(1.5, 0.0);
  const double dither = rms(0.0, 0.1);
  std::printf(
      "RMS speed error at 150 rad/s, 0.3-1 s: no excitation %.3f, zero-torque 1.5 A %.3f, "
      "Ip dither 0.1 A at 40 Hz %.3f rad/s\n",
      none, zero_torque, dither);
  EXPECT_LT(zero_torque, none + 0.5);
  EXPECT_LT(dither, none + 2.0);
}

TEST(OnlineEstimator, AnRsDoubledEndsImplausibleWithTheLoopStillStable) {
  ClosedLoop loop(OnlineConfig(true), [](double t) {
    Truth truth;
    if (t >= 0.3) truth.params.Rs_Ohm = 1.4;
    return truth;
  });
  ControlCore core(loop.config);
  ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
  double implausible_at = -1.0;
  loop.Run(core, 1.0, [&](const ControlCore& c) {
    if (implausible_at < 0.0 && !c.online().estimate().plausible) implausible_at = loop.t_s;
  });
  const OnlineEstimate& e = core.online().estimate();
  std::printf(
      "Rs doubled: implausible at %.3f s (param %d); in use Rs %.3f Ohm; speed error max "
      "%.3f rad/s, peak |i| %.2f A\n",
      implausible_at, e.implausible_param, core.params_in_use().Rs_Ohm, loop.max_speed_error_rad_s,
      loop.max_current_A);
  EXPECT_GT(implausible_at, 0.3);
  EXPECT_FALSE(e.plausible);
  EXPECT_EQ(e.implausible_param, kOnlineRs);
  EXPECT_EQ(e.state[kOnlineRs], OnlineState::kImplausible);
  // The cascade stopped at the range's edge, and the loop never lost the reference.
  EXPECT_LE(core.params_in_use().Rs_Ohm, 0.7 * 1.8 + 1e-9);
  EXPECT_LT(loop.max_speed_error_rad_s, 5.0);
  EXPECT_LT(loop.max_current_A, 10.0);
}

TEST(OnlineEstimator, UpdateNeitherAllocatesNorCostsMuch) {
  ClosedLoop loop(OnlineConfig(true), [](double) { return Truth{}; });
  ControlCore core(loop.config);
  ASSERT_EQ(core.StartControlWith(Known(PaperMotor())), PlausibilityStatus::kOk);
  loop.Run(core, 0.1, {});
  OnlineEstimator est(OnlineEstimatorConfig{}, kTs);
  est.Start(PaperMotor(), MotorParams{0.0, 0.0, 0.0, 0.0});
  std::vector<Measurement> samples;
  samples.reserve(20000);
  for (int n = 0; n < 20000; ++n) {
    samples.push_back(loop.Measure());
    loop.t_s += kTs;
  }
  const PhaseArray u{10.0, -10.0, 0.0};
  test::AllocationScope scope;
  const auto t0 = std::chrono::steady_clock::now();
  for (const Measurement& m : samples) est.Update(m, u, 0.1);
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(scope.allocations(), 0u);
  const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / 20000.0;
  std::printf("OnlineEstimator::Update: %.0f ns per sample (mean, blocks included)\n", ns);
  EXPECT_LT(ns, 20000.0);  // a loose guard; the figure is the benchmark's
}

}  // namespace
}  // namespace bldc::core::online_test
