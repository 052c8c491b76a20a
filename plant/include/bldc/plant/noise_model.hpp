#pragma once
/// Seeded white Gaussian measurement noise on the sampled motor state (paper section V,
/// "20 dB SNR"; NOTES.md fixes what that means).

#include <cstdint>
#include <random>
#include <string>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"

namespace bldc::plant {

enum class NoiseMode : std::uint8_t {
  kNone = 0,      ///< measurements are the true state
  kAbsolute = 1,  ///< fixed σ per signal: sigma_i_A (each current), sigma_omega_rad_s
  kSnr = 2,       ///< σ from a signal-to-noise ratio, see NoiseModel
};

struct NoiseConfig {
  NoiseMode mode = NoiseMode::kNone;
  std::uint64_t seed = 1;          ///< seed of the std::mt19937_64 engine
  double sigma_i_A = 0.0;          ///< kAbsolute: σ of each phase current's noise [A], ≥ 0
  double sigma_omega_rad_s = 0.0;  ///< kAbsolute: σ of the speed noise [rad/s], ≥ 0
  double snr_db = 20.0;            ///< kSnr: signal-to-noise ratio [dB], finite
  /// σ of the angle noise [rad], ≥ 0, in kAbsolute and kSnr alike (an RMS of an unwrapped
  /// angle is meaningless, so the angle never gets an SNR-derived σ). 0: noise-free encoder.
  double sigma_theta_rad = 0.0;
  /// The encoder's resolution: the measured angle is the count the true angle (plus its
  /// noise) falls in, floor(θ / Δ) · Δ with Δ = 2π / encoder_counts_per_rev, in every mode.
  /// 0: the exact angle; otherwise in [1, 2^24].
  std::int64_t encoder_counts_per_rev = 0;
};

/// Empty string if the config is valid, else a message naming the first bad field and value
/// (e.g. "noise.sigma_i_A must be finite and >= 0, got -1").
std::string ValidateNoiseConfig(const NoiseConfig& c);

/// Adds noise to true samples: measured = true + σ·z, z ~ N(0, 1) drawn from one seeded
/// std::mt19937_64 through std::normal_distribution, independently per sample and per signal
/// (i1, i2, i3, ω, θ; five draws per sample in either noisy mode, so the draw sequence does not
/// depend on the mode or the σ values). The same seed and the same sample sequence give the
/// same noise (within one standard library: the normal_distribution algorithm is
/// implementation-defined).
///
/// kSnr definition (NOTES.md): for each signal s separately (i1, i2, i3 and ω),
///   σ_s(n) = RMS_s(n) / 10^(snr_db/20),   RMS_s(n) = sqrt( (1/N) Σ_{samples m since restart,
///                                                          m ≤ n} s_true(m)² ),
/// a causal running RMS of the noise-free signal over the N samples taken since the last
/// RestartStatistics() (or construction), including the current one. At 20 dB, σ = RMS/10.
/// The scenario restarts the statistics at the start of each stage (identification, control).
///
/// Threading: one thread. Apply and RestartStatistics are noexcept and do not allocate.
class NoiseModel {
 public:
  /// Throws std::invalid_argument (message from ValidateNoiseConfig) on a bad config.
  explicit NoiseModel(const NoiseConfig& config);

  /// The measurement of `truth` taken at t_s: t_s and truth plus noise; updates the running
  /// RMS statistics first (kSnr).
  core::Measurement Apply(double t_s, const core::MotorState& truth) noexcept;

  /// Starts a new RMS window (kSnr); the engine is not reseeded.
  void RestartStatistics() noexcept;

  /// Restarts the engine at `seed` and the RMS statistics: the noise sequence repeats.
  void Reseed(std::uint64_t seed) noexcept;

  /// σ used for the last Apply [A] for each current, [rad/s] for ω, [rad] for θ.
  core::PhaseArray LastSigma_i_A() const noexcept { return last_sigma_i_A_; }
  double LastSigmaOmega_rad_s() const noexcept { return last_sigma_omega_rad_s_; }

  const NoiseConfig& Config() const noexcept { return config_; }

 private:
  double Encoder(double theta_rad) const noexcept;  // the count θ falls in

  NoiseConfig config_;
  double inv_amplitude_ratio_ = 0.1;  // 10^(−snr_db/20)
  double count_rad_ = 0.0;            // one encoder count; 0: the exact angle
  std::mt19937_64 engine_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  core::PhaseArray sum_sq_i_A2_{0.0, 0.0, 0.0};
  double sum_sq_omega_ = 0.0;
  long samples_ = 0;
  core::PhaseArray last_sigma_i_A_{0.0, 0.0, 0.0};
  double last_sigma_omega_rad_s_ = 0.0;
};

}  // namespace bldc::plant
