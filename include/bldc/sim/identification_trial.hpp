#pragma once
/// One identification trial in process: the drive's identification stage against the plant,
/// the algebraic estimate (the paper's), the output-error fit started from it, and the
/// Cramér–Rao bound of the same window with the plant's true noise. What the identification
/// benchmark (bldc-identify-bench, scripts/bench identify) repeats over seeds, and what the
/// accuracy tests check on a few.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "bldc/core/output_error_fit.hpp"
#include "bldc/sim/scenario.hpp"

namespace bldc::sim {

/// A motor of the benchmark: its parameters, a load in proportion, an excitation that suits
/// it (the paper's (38), amplitude and field speed scaled to its ratings) and the paper's
/// velocity reference with its speeds scaled so that the back-EMF stays within the bus.
struct BenchMotor {
  std::string name;
  core::MotorParams params{};
  double tau_load_Nm = 0.01;
  double excitation_amplitude_V = 70.0;
  double excitation_omega_ref_rad_s = 600.0;
  double reference_scale = 1.0;
};

/// The paper's motor (τe = L/Rs = 4.1 ms) and two others: a small fast one (τe = 1 ms, J 10×
/// smaller) and a large slow one (τe = 12 ms, J 10× larger).
std::vector<BenchMotor> BenchMotors();

/// What a control stage after the identification gave: the RMS speed error on the true speed
/// in each of the paper's windows ([0.15, 0.25), [0.40, 0.50), [0.60, 1.0) s; NaN when not
/// reached) and the peak true current of the control stage.
struct ControlOutcome {
  std::array<double, 3> rms_rad_s{};
  double peak_true_current_A = 0.0;
  bool controlled = false;  ///< control started (the estimate passed the plausibility check)
  std::string fault;        ///< the drive's first fault during the run, with its time; empty: none
};

/// The control runs of a trial, from the same identification (same seed): on the paper's
/// algebraic estimate, on the drive's refined (output-error) one, and given the true parameters.
enum class ControlOn : std::uint8_t { kAlgebraic = 0, kRefined = 1, kTruth = 2 };
inline constexpr std::size_t kControlRuns = 3;

struct TrialConfig {
  BenchMotor motor{};
  double period_s = 1e-4;
  double window_s = 0.05;
  double snr_db = 20.0;  ///< noise on i and ω, NOTES.md's definition; +∞: noise-free
  std::uint64_t seed = 1;
  std::int64_t encoder_counts_per_rev = core::kDefaultEncoderCountsPerRev;  ///< 0: exact angle
  core::OutputErrorConfig fit{};  ///< its sensor is set from the encoder
  /// > 0: also the three control runs (ControlOn), each this long after the identification
  /// (the paper's: 1 s).
  double control_s = 0.0;
};

struct TrialResult {
  core::MotorParams truth{};
  core::MotorParams algebraic{0.0, 0.0, 0.0, 0.0};  ///< the paper's estimator at the window's end
  core::OutputErrorResult refined{};
  double fit_time_s = 0.0;                          ///< wall time of the fit
  core::MotorParams crb_sigma{0.0, 0.0, 0.0, 0.0};  ///< the Cramér–Rao bound's σ (0: noise-free)
  double peak_true_current_A = 0.0;                 ///< of the identification run
  int samples = 0;
  std::array<ControlOutcome, kControlRuns> control{};  ///< by ControlOn, when control_s > 0
};

/// Runs one trial. Throws std::invalid_argument on a bad configuration.
TrialResult RunIdentificationTrial(const TrialConfig& config);

}  // namespace bldc::sim
