#pragma once
/// The joint output-error (maximum-likelihood) fit of the motor model (1)–(5) over an
/// identification window, each parameter's standard deviation from the Fisher information,
/// and the Cramér–Rao bound of a window.
///
/// The model is simulated from the recorded voltages (known exactly: the drive commands them)
/// and compared with every measured signal: the three currents, ω and the encoder's angle.
/// Unknown besides Rs, L, ep and J: the initial state (i1, i2, i3, ω, θ) and a constant load
/// torque τL. Each sample is weighted by its noise σ, which the fit re-estimates from the
/// residuals after each round with a two-term model per kind of sensor, σ² = a² + b²·R(k)²:
/// an absolute floor and a part relative to the signal's running RMS R(k) up to sample k (the
/// paper's 20 dB noise is of that kind; a plain sensor's is the floor). With Gaussian noise of
/// that form the weighted least-squares fit is the maximum-likelihood estimate. A quantized
/// angle is compared at its count edges only: over each interval in which the reading changed,
/// the mean of the two readings against the model's angle halfway along the interval, with
/// σ = min(the model's span over the interval, one count)/√12 (an edge crossed at an unseen
/// time); intervals without a change are not used. So a rotor that moves a fraction of a count
/// per sample, whose quantization error is a staircase correlated from sample to sample, is
/// neither over-trusted nor biased.
///
/// Not for the control thread: a fit allocates and takes milliseconds (Levenberg–Marquardt
/// with finite-difference sensitivities of an RK4 simulation). Deterministic: the same window
/// and start give the same result bit for bit.

#include <cstdint>
#include <numbers>
#include <span>
#include <string_view>

#include "bldc/core/motor_model.hpp"
#include "bldc/core/motor_params.hpp"

namespace bldc::core {

/// One sample of the window: the sensors at t_s, and the voltages held over the period that
/// ended at t_s (ignored for the window's first sample).
struct WindowSample {
  double t_s = 0.0;
  PhaseArray i_A{0.0, 0.0, 0.0};
  double omega_rad_s = 0.0;
  /// The encoder's reading: a count's lower edge when quantized; wrapped or not (the fit
  /// unwraps it).
  double theta_rad = 0.0;
  PhaseArray u_V{0.0, 0.0, 0.0};
};

/// What the estimators know about the sensors: the encoder's count (from its datasheet).
struct SensorKnowledge {
  double encoder_count_rad = 0.0;  ///< one count [rad]; 0: a continuous angle
};

/// The drive's encoder unless configured otherwise (sensor.encoder_counts_per_rev): 12 bits.
inline constexpr std::int64_t kDefaultEncoderCountsPerRev = 4096;

/// One count of an encoder with `counts_per_rev` counts [rad]; 0 (an exact angle) for 0.
constexpr double EncoderCount_rad(std::int64_t counts_per_rev) noexcept {
  return counts_per_rev > 0 ? 2.0 * std::numbers::pi / static_cast<double>(counts_per_rev) : 0.0;
}

/// Standard deviation of one sample's noise, per channel.
struct ChannelSigma {
  PhaseArray i_A{0.0, 0.0, 0.0};
  double omega_rad_s = 0.0;
  double theta_rad = 0.0;
};

/// The nuisance terms of a window: the state at its first sample and the load torque.
struct WindowNuisance {
  MotorState x0{};
  double tau_load_Nm = 0.0;
};

struct OutputErrorConfig {
  int max_iterations = 60;  ///< Levenberg–Marquardt iterations over all rounds, ≥ 1
  int weight_rounds = 3;    ///< fits, each with the channel σ from the last residuals, ≥ 1
  int min_substeps = 2;     ///< RK4 steps per sample interval, at least, ≥ 1
  SensorKnowledge sensor{};
};

/// Valid (empty), or the first bad field and why.
Invalid ValidateOutputErrorConfig(const OutputErrorConfig& config);

enum class FitStatus : std::uint8_t {
  kConverged = 0,       ///< the cost stopped decreasing
  kIterationLimit = 1,  ///< max_iterations reached first: the result is the best point found
  kFailed = 2,          ///< no usable fit (window too short, non-finite data or model)
};

std::string_view ToString(FitStatus s) noexcept;

struct OutputErrorResult {
  FitStatus status = FitStatus::kFailed;
  MotorParams params{0.0, 0.0, 0.0, 0.0};  ///< the fit; the start when kFailed
  MotorParams sigma{0.0, 0.0, 0.0, 0.0};   ///< standard deviation of each parameter
  WindowNuisance nuisance{};
  ChannelSigma residual_rms{};  ///< the noise model's RMS σ per channel (the phases pooled)
  int iterations = 0;
  int simulations = 0;  ///< model simulations of the window it took
};

/// Fits the window from `start` (the algebraic estimate; a negative value is taken by its
/// magnitude). The window's samples must be in increasing time; fewer than 20 samples, or a
/// start with a zero or non-finite value, is kFailed.
OutputErrorResult FitOutputError(std::span<const WindowSample> window, const MotorParams& start,
                                 const OutputErrorConfig& config);

/// Standard deviations of Rs, L, ep, J that no unbiased estimator can beat for this window's
/// inputs (its times and voltages; its measured values are not used): sqrt(diag(F⁻¹)) of the
/// Fisher information F of the measurement model at the true parameters and nuisance terms,
/// with the given σ per sample (one entry per sample). The encoder is modelled as in the fit: at
/// the count edges the true trajectory crosses, each with σ² = min(span, count)²/12 plus
/// `sigma[k].theta_rad`² (an exact angle as good to 10 µrad, as in the fit). Zeros when F is
/// singular.
MotorParams CramerRaoSigma(std::span<const WindowSample> window, const MotorParams& truth,
                           const WindowNuisance& nuisance, std::span<const ChannelSigma> sigma,
                           const OutputErrorConfig& config);

}  // namespace bldc::core
