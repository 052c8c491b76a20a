#pragma once
/// One identification trial in process: the drive's identification stage against the plant,
/// the algebraic estimate (the paper's), the output-error fit started from it, and the
/// Cramér–Rao bound of the same window with the plant's true noise. What the identification
/// benchmark (bldc-identify-bench, scripts/bench identify) repeats over seeds, and what the
/// accuracy tests check on a few.

#include <cstdint>
#include <string>
#include <vector>

#include "bldc/core/output_error_fit.hpp"
#include "bldc/sim/scenario.hpp"

namespace bldc::sim {

/// A motor of the benchmark: its parameters, a load in proportion, and an excitation that
/// suits it (the paper's (38), amplitude and field speed scaled to its ratings).
struct BenchMotor {
  std::string name;
  core::MotorParams params{};
  double tau_load_Nm = 0.01;
  double excitation_amplitude_V = 70.0;
  double excitation_omega_ref_rad_s = 600.0;
};

/// The paper's motor (τe = L/Rs = 4.1 ms) and two others: a small fast one (τe = 1 ms, J 10×
/// smaller) and a large slow one (τe = 12 ms, J 10× larger).
std::vector<BenchMotor> BenchMotors();

struct TrialConfig {
  BenchMotor motor{};
  double period_s = 1e-4;
  double window_s = 0.05;
  double snr_db = 20.0;  ///< noise on i and ω, NOTES.md's definition; +∞: noise-free
  std::uint64_t seed = 1;
  std::int64_t encoder_counts_per_rev = 4096;  ///< 0: the exact angle
  core::OutputErrorConfig fit{};               ///< its sensor is set from the encoder
};

struct TrialResult {
  core::MotorParams truth{};
  core::MotorParams algebraic{0.0, 0.0, 0.0, 0.0};  ///< the paper's estimator at the window's end
  core::OutputErrorResult refined{};
  double fit_time_s = 0.0;                          ///< wall time of the fit
  core::MotorParams crb_sigma{0.0, 0.0, 0.0, 0.0};  ///< the Cramér–Rao bound's σ (0: noise-free)
  double peak_true_current_A = 0.0;
  int samples = 0;
};

/// Runs one trial. Throws std::invalid_argument on a bad configuration.
TrialResult RunIdentificationTrial(const TrialConfig& config);

}  // namespace bldc::sim
