#pragma once
/// The state at the moment a voltage acts: a power stage applies the voltage computed from
/// sample k delay·Ts later (one period on hardware and in the delayed lockstep, the bus delay
/// over CAN), while the voltages commanded before it still act. The current loop is designed
/// for a voltage that acts at once, so it is given the state predicted at that moment.

#include <array>
#include <cstddef>

#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

/// The motor's state `horizon_s` after a sample, as the model predicts it.
struct ActuationPrediction {
  PhaseArray i_A{0.0, 0.0, 0.0};  ///< phase currents when the next voltage starts to act [A]
  double theta_rad = 0.0;         ///< θ then [rad]
  double omega_rad_s = 0.0;       ///< ω then (ωk + α·horizon) [rad/s]
  double horizon_s = 0.0;         ///< delay·Ts [s]
};

/// Remembers the voltages commanded (the ones not yet acting) and predicts the phase currents
/// at the moment the next one acts by integrating (1), L·dik/dt = ep·ω·e(θk) − Rs·ik + uk,
/// over each held voltage (of h seconds) with the speed ω of its start, advancing by the
/// acceleration α from piece to piece, and e(θk) at the piece's weighted centre:
///   ik ← ik·a + (1 − a)·(uk + ep·ω·e(θk))/Rs,   a = exp(−Rs·h/L),   θ ← θ + ω·h.
/// With delay d = n + f (n whole periods), the voltage commanded n + 1 samples ago acts over
/// the first f·Ts, then the n latest, one period each. Single-threaded, noexcept, no
/// allocation.
class ActuationPredictor {
 public:
  /// The longest delay predicted over [periods].
  static constexpr double kMaxDelayPeriods = 8.0;

  /// delay_periods in [0, kMaxDelayPeriods] (ValidateControlCoreConfig checks it).
  explicit ActuationPredictor(double delay_periods = 0.0) noexcept;

  double delay_periods() const noexcept { return delay_periods_; }
  /// The voltage just commanded (clamped, as the power stage will apply it), once per sample.
  void Record(const PhaseArray& u_V) noexcept;
  /// The state delay·dt_s after the sample (i_A, theta_rad, omega_rad_s; alpha_rad_s2 the
  /// acceleration) with the estimate p; delay 0 returns the sample itself.
  ActuationPrediction Predict(const MotorParams& p, const PhaseArray& i_A, double theta_rad,
                              double omega_rad_s, double alpha_rad_s2, double dt_s) const noexcept;

 private:
  static constexpr std::size_t kHistory = static_cast<std::size_t>(kMaxDelayPeriods) + 1;
  /// The voltage commanded `age` samples before the newest (age 0: the newest).
  const PhaseArray& Commanded(std::size_t age) const noexcept;

  double delay_periods_;
  std::size_t whole_;  // n
  double fraction_;    // f
  std::array<PhaseArray, kHistory> history_{};
  std::size_t newest_ = 0;
};

}  // namespace bldc::core
