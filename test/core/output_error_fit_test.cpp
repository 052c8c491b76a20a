#include "bldc/core/output_error_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "../support/rk4_motor.hpp"
#include "bldc/core/excitation.hpp"

namespace bldc::core::fit_test {
namespace {

constexpr double kTauLoad_Nm = 0.01;

/// The paper's current-limited excitation on the finely integrated motor: 500 samples at
/// 10 kHz, the truth of each sample beside the window (noise added by the caller).
struct Recording {
  std::vector<WindowSample> window;
  std::vector<MotorState> truth;
};

Recording Record(const MotorParams& p, int samples = 500, double period_s = 1e-4) {
  IdentificationExcitation excitation{ExcitationConfig{}};
  MotorStateVector x{};
  PhaseArray u{0.0, 0.0, 0.0};
  Recording r;
  for (int k = 0; k < samples; ++k) {
    if (k > 0) test::Rk4Advance(p, x, u, kTauLoad_Nm, period_s, 50);
    const MotorState s = FromVector(x);
    WindowSample w;
    w.t_s = k * period_s;
    w.i_A = s.i_A;
    w.omega_rad_s = s.omega_rad_s;
    w.theta_rad = s.theta_rad;
    w.u_V = u;  // held over the period that ended at this sample
    r.window.push_back(w);
    r.truth.push_back(s);
    u = excitation.Step(w.t_s, s.i_A, s.theta_rad, period_s);
  }
  return r;
}

double RelErr(double estimate, double truth) { return std::abs(estimate - truth) / truth; }

TEST(OutputErrorFit, RecoversEveryParameterFromNoiseFreeDataAndAFarStart) {
  const MotorParams truth = PaperMotor();
  const Recording r = Record(truth);
  const MotorParams start{truth.Rs_Ohm * 1.15, truth.L_H * 0.85, truth.ep_Nm_A * 1.2,
                          truth.J_kgm2 * 0.8};
  const OutputErrorResult fit = FitOutputError(r.window, start, OutputErrorConfig{});
  ASSERT_NE(fit.status, FitStatus::kFailed);
  EXPECT_LT(RelErr(fit.params.Rs_Ohm, truth.Rs_Ohm), 1e-4);
  EXPECT_LT(RelErr(fit.params.L_H, truth.L_H), 1e-4);
  EXPECT_LT(RelErr(fit.params.ep_Nm_A, truth.ep_Nm_A), 1e-4);
  EXPECT_LT(RelErr(fit.params.J_kgm2, truth.J_kgm2), 1e-4);
  EXPECT_NEAR(fit.nuisance.tau_load_Nm, kTauLoad_Nm, 1e-5);
  EXPECT_GT(fit.simulations, fit.iterations);
}

TEST(OutputErrorFit, ItsSigmaMatchesTheSpreadOverNoiseSeedsAndTheBound) {
  const MotorParams truth = PaperMotor();
  const Recording r = Record(truth);
  constexpr double kSigmaI_A = 0.3, kSigmaW_rad_s = 2.0;
  OutputErrorConfig cfg;  // a 12-bit encoder
  cfg.sensor.encoder_count_rad = 2.0 * 3.141592653589793 / 4096.0;
  std::vector<double> ep_err;
  double reported_ep_sigma = 0.0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> z;
    // The encoder's zero where the seed puts it within a count: its quantization error varies
    // from seed to seed, as the noise does.
    const double q = cfg.sensor.encoder_count_rad;
    const double offset = std::uniform_real_distribution<double>(0.0, q)(rng);
    std::vector<WindowSample> noisy = r.window;
    for (WindowSample& s : noisy) {
      for (double& i : s.i_A) i += kSigmaI_A * z(rng);
      s.omega_rad_s += kSigmaW_rad_s * z(rng);
      s.theta_rad = std::floor((s.theta_rad + offset) / q) * q - offset;
    }
    const OutputErrorResult fit = FitOutputError(noisy, truth, cfg);
    ASSERT_NE(fit.status, FitStatus::kFailed) << "seed " << seed;
    EXPECT_NEAR(fit.residual_rms.i_A[0], kSigmaI_A, 0.05 * kSigmaI_A);
    EXPECT_NEAR(fit.residual_rms.omega_rad_s, kSigmaW_rad_s, 0.1 * kSigmaW_rad_s);
    ep_err.push_back(fit.params.ep_Nm_A - truth.ep_Nm_A);
    reported_ep_sigma += fit.sigma.ep_Nm_A / 12.0;
  }
  double var = 0.0;
  for (double e : ep_err) var += e * e / static_cast<double>(ep_err.size());
  const double spread = std::sqrt(var);

  std::vector<ChannelSigma> sigma(
      r.window.size(), ChannelSigma{{kSigmaI_A, kSigmaI_A, kSigmaI_A}, kSigmaW_rad_s, 0.0});
  WindowNuisance n;
  n.tau_load_Nm = kTauLoad_Nm;
  const MotorParams crb = CramerRaoSigma(r.window, truth, n, sigma, cfg);
  ASSERT_GT(crb.ep_Nm_A, 0.0);
  // The reported σ, the spread over 12 seeds and the bound agree within what 12 seeds resolve.
  EXPECT_GT(spread, 0.4 * reported_ep_sigma);
  EXPECT_LT(spread, 2.5 * reported_ep_sigma);
  EXPECT_GT(reported_ep_sigma, 0.0);
  // A coarser encoder carries less: a 10-bit one's bound on ep is wider.
  OutputErrorConfig coarse = cfg;
  coarse.sensor.encoder_count_rad *= 4.0;
  EXPECT_GT(CramerRaoSigma(r.window, truth, n, sigma, coarse).ep_Nm_A, crb.ep_Nm_A);
  // Doubling every σ doubles the bound: F scales with 1/σ² (an angle with white noise, as the
  // quantized one's σ follows the trajectory).
  OutputErrorConfig exact = cfg;
  exact.sensor.encoder_count_rad = 0.0;
  for (ChannelSigma& s : sigma) s.theta_rad = 1e-3;
  const MotorParams crb1 = CramerRaoSigma(r.window, truth, n, sigma, exact);
  for (ChannelSigma& s : sigma) {
    for (double& i : s.i_A) i *= 2.0;
    s.omega_rad_s *= 2.0;
    s.theta_rad *= 2.0;
  }
  const MotorParams crb2 = CramerRaoSigma(r.window, truth, n, sigma, exact);
  EXPECT_NEAR(crb2.Rs_Ohm / crb1.Rs_Ohm, 2.0, 1e-3);
  EXPECT_NEAR(crb2.J_kgm2 / crb1.J_kgm2, 2.0, 1e-3);
}

// A slow rotor moves a fraction of a count per sample: the reading is a staircase whose error
// is correlated from sample to sample. Compared at its edges the angle leaves ep and J
// unbiased; as white noise of count/√12 per sample it pulled both the same way, by more than
// half their spread, over seeds of the large motor.
TEST(OutputErrorFit, AQuantizedSlowAngleIsComparedAtItsCountEdges) {
  const MotorParams truth{0.1, 1.2e-3, 1.0, 2.0e-3};
  const Recording r = Record(truth);
  OutputErrorConfig cfg;
  cfg.sensor.encoder_count_rad = 2.0 * 3.141592653589793 / 4096.0;
  std::vector<WindowSample> quantized = r.window;
  int changes = 0;
  for (std::size_t k = 0; k < quantized.size(); ++k) {
    WindowSample& s = quantized[k];
    s.theta_rad =
        std::floor(s.theta_rad / cfg.sensor.encoder_count_rad) * cfg.sensor.encoder_count_rad;
    if (k > 0 && s.theta_rad != quantized[k - 1].theta_rad) ++changes;
  }
  // Slow: fewer changes of the reading than samples.
  ASSERT_GT(changes, 10);
  ASSERT_LT(changes, static_cast<int>(quantized.size()) / 2);
  // Noise-free currents and speed: the angle's staircase alone may not bias the fit.
  const OutputErrorResult fit = FitOutputError(quantized, truth, cfg);
  ASSERT_NE(fit.status, FitStatus::kFailed);
  EXPECT_LT(RelErr(fit.params.ep_Nm_A, truth.ep_Nm_A), 5e-4);
  EXPECT_LT(RelErr(fit.params.J_kgm2, truth.J_kgm2), 5e-4);
  // The angle's σ is within a count, not the residual of a staircase.
  EXPECT_GT(fit.residual_rms.theta_rad, 0.0);
  EXPECT_LT(fit.residual_rms.theta_rad, cfg.sensor.encoder_count_rad / std::sqrt(12.0) + 1e-12);
}

TEST(OutputErrorFit, AnUnusableAlgebraicStartFallsBackToTheIntegralFit) {
  const MotorParams truth = PaperMotor();
  const Recording r = Record(truth);
  const OutputErrorResult fit =
      FitOutputError(r.window, MotorParams{0.0, 0.0, 0.0, 0.0}, OutputErrorConfig{});
  ASSERT_NE(fit.status, FitStatus::kFailed);
  EXPECT_LT(RelErr(fit.params.L_H, truth.L_H), 1e-4);
  EXPECT_LT(RelErr(fit.params.J_kgm2, truth.J_kgm2), 1e-4);
}

TEST(OutputErrorFit, RefusesWhatItCannotFit) {
  const Recording r = Record(PaperMotor(), 10);
  EXPECT_EQ(FitOutputError(r.window, PaperMotor(), {}).status, FitStatus::kFailed);
  const Recording longer = Record(PaperMotor(), 100);
  std::vector<WindowSample> backwards = longer.window;
  backwards[50].t_s = backwards[49].t_s;
  EXPECT_EQ(FitOutputError(backwards, PaperMotor(), {}).status, FitStatus::kFailed);
}

TEST(OutputErrorFit, ValidatesItsConfiguration) {
  OutputErrorConfig c;
  EXPECT_TRUE(ValidateOutputErrorConfig(c).empty());
  c.max_iterations = 0;
  EXPECT_EQ(ValidateOutputErrorConfig(c).field(), "max_iterations");
  c = {};
  c.sensor.encoder_count_rad = -1.0;
  EXPECT_EQ(ValidateOutputErrorConfig(c).field(), "sensor.encoder_count_rad");
}

}  // namespace
}  // namespace bldc::core::fit_test
