#include "bldc/plant/noise_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace bldc::plant {
namespace {

const core::MotorState kSteady{{3.4, -1.4, 3.3}, 150.0, 1.0};

NoiseConfig Snr20(std::uint64_t seed) {
  NoiseConfig c;
  c.mode = NoiseMode::kSnr;
  c.snr_db = 20.0;
  c.seed = seed;
  return c;
}

std::vector<double> Draw(NoiseModel& noise, int samples) {
  std::vector<double> out;
  for (int n = 0; n < samples; ++n) {
    const core::Measurement m = noise.Apply(1e-4 * n, kSteady);
    out.insert(out.end(), {m.i_A[0], m.i_A[1], m.i_A[2], m.omega_rad_s, m.theta_rad});
  }
  return out;
}

// Sample standard deviation and mean of the noise on each of the five signals.
struct NoiseStats {
  std::array<double, 5> mean{};
  std::array<double, 5> sigma{};
};

NoiseStats Stats(const std::vector<double>& draws) {
  const std::array<double, 5> truth{kSteady.i_A[0], kSteady.i_A[1], kSteady.i_A[2],
                                    kSteady.omega_rad_s, kSteady.theta_rad};
  NoiseStats s;
  const std::size_t n = draws.size() / 5;
  for (std::size_t j = 0; j < 5; ++j) {
    double sum = 0.0, sum_sq = 0.0;
    for (std::size_t m = 0; m < n; ++m) {
      const double e = draws[5 * m + j] - truth[j];
      sum += e;
      sum_sq += e * e;
    }
    s.mean[j] = sum / static_cast<double>(n);
    s.sigma[j] = std::sqrt(sum_sq / static_cast<double>(n) - s.mean[j] * s.mean[j]);
  }
  return s;
}

TEST(NoiseModel, SameSeedGivesAnIdenticalSequence) {
  NoiseModel a(Snr20(42));
  NoiseModel b(Snr20(42));
  EXPECT_EQ(Draw(a, 1000), Draw(b, 1000));
}

TEST(NoiseModel, DifferentSeedsGiveDifferentSequences) {
  NoiseModel a(Snr20(42));
  NoiseModel b(Snr20(43));
  const std::vector<double> da = Draw(a, 1000);
  const std::vector<double> db = Draw(b, 1000);
  int equal = 0;
  for (std::size_t k = 0; k < da.size(); ++k) equal += da[k] == db[k] ? 1 : 0;
  EXPECT_EQ(equal, 1000);  // only the noise-free angles agree
}

TEST(NoiseModel, ReseedRepeatsTheSequence) {
  NoiseModel a(Snr20(5));
  const std::vector<double> first = Draw(a, 100);
  a.Reseed(5);
  EXPECT_EQ(Draw(a, 100), first);
}

TEST(NoiseModel, SnrOfTwentyDbOnASteadySignalGivesSigmaWithinAFewPercentOfRmsOverTen) {
  NoiseModel noise(Snr20(2024));
  const NoiseStats s = Stats(Draw(noise, 20000));
  const std::array<double, 4> rms{3.4, 1.4, 3.3, 150.0};  // RMS of a constant is |value|
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(s.sigma[j] / (rms[j] / 10.0), 1.0, 0.03) << "signal " << j;
    EXPECT_NEAR(s.mean[j], 0.0, 4.0 * rms[j] / 10.0 / std::sqrt(20000.0)) << "signal " << j;
  }
  EXPECT_EQ(s.sigma[4], 0.0);  // the encoder is noise-free by default
  EXPECT_NEAR(noise.LastSigma_i_A()[0], 0.34, 1e-12);
  EXPECT_NEAR(noise.LastSigmaOmega_rad_s(), 15.0, 1e-12);
}

TEST(NoiseModel, SnrSigmaFollowsACausalRunningRmsSinceTheLastRestart) {
  NoiseConfig c = Snr20(1);
  c.snr_db = 40.0;  // σ = RMS/100
  NoiseModel noise(c);
  const double omegas[] = {100.0, 0.0, 200.0};
  double sum_sq = 0.0;
  for (int n = 0; n < 3; ++n) {
    noise.Apply(0.0, core::MotorState{{2.0, 0.0, -1.0}, omegas[n], 0.0});
    sum_sq += omegas[n] * omegas[n];
    EXPECT_NEAR(noise.LastSigmaOmega_rad_s(), std::sqrt(sum_sq / (n + 1)) / 100.0, 1e-12);
    EXPECT_NEAR(noise.LastSigma_i_A()[0], 0.02, 1e-15);
    EXPECT_EQ(noise.LastSigma_i_A()[1], 0.0);
    EXPECT_NEAR(noise.LastSigma_i_A()[2], 0.01, 1e-15);
  }
  noise.RestartStatistics();
  noise.Apply(0.0, core::MotorState{{4.0, 0.0, 0.0}, 10.0, 0.0});
  EXPECT_NEAR(noise.LastSigmaOmega_rad_s(), 0.1, 1e-15);
  EXPECT_NEAR(noise.LastSigma_i_A()[0], 0.04, 1e-15);
}

TEST(NoiseModel, AbsoluteModeUsesTheConfiguredSigmasIndependentlyPerSignal) {
  NoiseConfig c;
  c.mode = NoiseMode::kAbsolute;
  c.sigma_i_A = 0.5;
  c.sigma_omega_rad_s = 2.0;
  c.sigma_theta_rad = 0.01;
  c.seed = 99;
  NoiseModel noise(c);
  const std::vector<double> draws = Draw(noise, 20000);
  const NoiseStats s = Stats(draws);
  const std::array<double, 5> expected{0.5, 0.5, 0.5, 2.0, 0.01};
  for (std::size_t j = 0; j < 5; ++j) {
    EXPECT_NEAR(s.sigma[j] / expected[j], 1.0, 0.03) << "signal " << j;
  }
  // Correlation of the noise on i1 and ω, and on i1 and i2: zero within sampling error
  // (its standard deviation is 1/√N ≈ 0.007).
  auto correlation = [&](std::size_t a, std::size_t b) {
    const std::array<double, 5> truth{kSteady.i_A[0], kSteady.i_A[1], kSteady.i_A[2],
                                      kSteady.omega_rad_s, kSteady.theta_rad};
    double sum = 0.0;
    const std::size_t n = draws.size() / 5;
    for (std::size_t m = 0; m < n; ++m) {
      sum += (draws[5 * m + a] - truth[a]) * (draws[5 * m + b] - truth[b]);
    }
    return sum / static_cast<double>(n) / (s.sigma[a] * s.sigma[b]);
  };
  EXPECT_LT(std::abs(correlation(0, 3)), 0.03);
  EXPECT_LT(std::abs(correlation(0, 1)), 0.03);
}

TEST(NoiseModel, NoneModeReturnsTheTrueState) {
  NoiseModel noise(NoiseConfig{});
  const core::Measurement m = noise.Apply(0.5, kSteady);
  EXPECT_EQ(m.t_s, 0.5);
  EXPECT_EQ(m.i_A, kSteady.i_A);
  EXPECT_EQ(m.omega_rad_s, kSteady.omega_rad_s);
  EXPECT_EQ(m.theta_rad, kSteady.theta_rad);
}

TEST(NoiseModel, AnEncoderReportsTheCountTheAngleFallsInWithOrWithoutNoise) {
  NoiseConfig c;
  c.encoder_counts_per_rev = 4096;
  const double count_rad = 2.0 * std::numbers::pi / 4096.0;
  core::MotorState s = kSteady;
  s.theta_rad = 100.5 * count_rad;  // mid-count
  EXPECT_DOUBLE_EQ(NoiseModel(c).Apply(0.0, s).theta_rad, 100.0 * count_rad);
  s.theta_rad = -0.25 * count_rad;  // below zero: the count below
  EXPECT_DOUBLE_EQ(NoiseModel(c).Apply(0.0, s).theta_rad, -count_rad);
  c.mode = NoiseMode::kSnr;
  NoiseModel noisy(c);
  for (int n = 0; n < 100; ++n) {
    const double q = noisy.Apply(1e-4 * n, kSteady).theta_rad / count_rad;
    EXPECT_EQ(q, std::round(q)) << "a whole number of counts";
  }
}

TEST(NoiseModel, RejectsABadConfigWithAMessageNamingTheField) {
  NoiseConfig c;
  c.sigma_omega_rad_s = -1.0;
  try {
    NoiseModel noise(c);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("noise.sigma_omega_rad_s"), std::string::npos) << e.what();
  }
  c = NoiseConfig{};
  c.encoder_counts_per_rev = -1;
  EXPECT_NE(ValidateNoiseConfig(c).find("noise.encoder_counts_per_rev"), std::string::npos);
}

}  // namespace
}  // namespace bldc::plant
