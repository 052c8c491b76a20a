#pragma once
/// The open-loop identification excitation (38), its current-limited variant, the reversal of
/// its field part-way through a planned identification, and a commutated, current-regulated
/// last part that turns the rotor.

#include <cstdint>
#include <string>

#include "bldc/core/invalid.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

enum class ExcitationMode : std::uint8_t {
  /// uk = A·e(ωref·t − (k−1)·2π/3), exactly (38). With the paper's 70 V this drives the
  /// paper's motor to ~66 A: for reproducing the paper on the emulator only.
  kPaperOpenLoop,
  /// (38) scaled by a fold-back gain g ∈ (0, 1] that falls as soon as any measured phase
  /// current exceeds foldback_fraction·current_limit_A and recovers slowly otherwise. The
  /// identifier sees the voltages actually applied, so the scaling costs no accuracy; it only
  /// needs no knowledge of the motor's parameters.
  kCurrentLimited,
};

struct ExcitationConfig {
  ExcitationMode mode = ExcitationMode::kCurrentLimited;
  double amplitude_V = 70.0;       ///< A of (38)
  double omega_ref_rad_s = 600.0;  ///< ωref of (38), the artificial field speed
  double current_limit_A = 10.0;   ///< the motor's rating (kCurrentLimited)
  double foldback_fraction = 0.6;  ///< fold back above this fraction of the limit
  double recovery_per_s = 20.0;    ///< g regains at most this much per second
  double min_gain = 0.02;          ///< g never falls below this (keeps the input rich)
  double initial_gain = 0.1;       ///< g at the start: a soft start, since the first samples
                                   ///< see no current yet and cannot fold back in time
  /// The field turns back (ωref → −ωref, the voltages continuous) at this fraction of a
  /// planned identification's duration; 0: never, (38) as printed. The rotor then decelerates
  /// through standstill, where the back-EMF vanishes: Rs is seen apart from ep·ω, and the
  /// torque's change of sign shows J.
  double reversal_fraction = 0.4;
  /// kCurrentLimited: from this fraction of a planned identification's duration on, the field
  /// follows the encoder's angle and a current loop sets the voltages: the reference current
  /// iₖ* = −c·e(θₖ) with c = foldback_fraction·current_limit_A drives the rotor forward for
  /// the first half of that part and +c brakes it in the second, until the encoder shows it
  /// turning back; then i* = 0. The rotor turns through many encoder counts (what pins ep and
  /// J) and stops near rest, with no current spike at the turn: the loop takes up the back-EMF.
  /// 0: never (and never for an open-ended identification).
  double commutation_fraction = 0.7;
  /// The current loop's proportional gain, in units of amplitude_V / current_limit_A (a scale
  /// of the excitation's own settings, no motor parameter); its integral time is 1 ms.
  double current_loop_gain = 0.5;
};

/// Generates the identification voltages, one call per sample. Single-threaded, noexcept.
class IdentificationExcitation {
 public:
  explicit IdentificationExcitation(const ExcitationConfig& config = {}) noexcept;
  /// Starts afresh (time 0 is the next Step's) for an identification planned to last
  /// planned_s [s]; 0 (open-ended): the field never reverses.
  void Reset(double planned_s = 0.0) noexcept;
  /// Voltages to hold over the next period, for time t_s since identification start, given the
  /// currents and the encoder's angle measured at t_s; dt_s is the period (for the gain's
  /// recovery rate and the current loop's integral).
  PhaseArray Step(double t_s, const PhaseArray& i_meas_A, double theta_rad, double dt_s) noexcept;
  double gain() const noexcept { return gain_; }
  /// When the field turns back [s since the start]; +∞: never.
  double reversal_s() const noexcept { return reversal_s_; }
  /// When the commutated part starts [s since the start]; +∞: never.
  double commutation_s() const noexcept { return commutation_s_; }

 private:
  PhaseArray StepCommutated(double t_s, const PhaseArray& i_meas_A, double theta_rad,
                            double dt_s) noexcept;

  ExcitationConfig config_;
  double gain_ = 0.1;
  double reversal_s_ = 0.0;
  double commutation_s_ = 0.0;
  double brake_s_ = 0.0;          // the commutated part's second half starts
  double loop_integral_V_ = 0.0;  // the current loop's integral, along e(θ)
  double theta_start_rad_ = 0.0;  // the encoder at the commutated part's start
  double theta_max_rad_ = 0.0;    // the furthest forward the encoder has been since
  bool stopped_ = false;          // the rotor has turned back while braking: i* = 0
  bool commutating_ = false;
};

/// Valid (empty), or the bad field and why.
Invalid ValidateExcitation(const ExcitationConfig& config);

}  // namespace bldc::core
