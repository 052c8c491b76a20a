#pragma once
/// The rotor speed the cascade feeds back: estimated from the encoder's angle by a type-2
/// phase-locked loop, as a drive's encoder estimator does, instead of the 20 dB ω measurement.
///
///   ε = wrap(θ − θ̂),  θ̂' = ω̂ + 2ζ·ωb·ε,  ω̂' = ωb²·ε,  output ω̂ + 2ζ·ωb·ε (θ̂'s rate),
///
/// discretised per sample (θ̂ predicted over dt, then corrected). The output is the rate θ̂ is
/// predicted with: on a speed ramp it settles on the mean speed over the coming period (ω half
/// a period ahead), when the voltage computed from it acts; the integrator state ω̂ alone
/// would lag by 2ζ/ωb. Stable
/// while ωb·dt ≤ 0.9 (ζ = 0.8); configurations keep ωb·Ts ≤ kMaxBandwidthTimesPeriod.
/// Single-threaded, noexcept, no allocation.

namespace bldc::core {

class SpeedPll {
 public:
  static constexpr double kZeta = 0.8;
  /// The largest ωb·Ts a configuration may ask for (the discrete loop's poles stay ≤ 0.64).
  static constexpr double kMaxBandwidthTimesPeriod = 0.5;

  explicit SpeedPll(double bandwidth_rad_s = 1000.0) noexcept : bandwidth_rad_s_(bandwidth_rad_s) {}
  /// Locks on at θ with speed ω: the next Step continues from there.
  void Reset(double theta_rad, double omega_rad_s) noexcept;
  /// One sample of the encoder's angle θ (any branch: only differences mod 2π count), dt_s
  /// after the previous one. Returns the speed estimate [rad/s].
  double Step(double theta_rad, double dt_s) noexcept;
  double omega_rad_s() const noexcept { return omega_out_rad_s_; }

 private:
  double bandwidth_rad_s_;
  double theta_hat_rad_ = 0.0;
  double omega_hat_rad_s_ = 0.0;
  double omega_out_rad_s_ = 0.0;
};

}  // namespace bldc::core
