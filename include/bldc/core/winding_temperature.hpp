#pragma once
/// The winding's temperature from its resistance, and the over-temperature protection it feeds:
/// copper's resistance rises linearly with temperature,
///   Rs(T) = Rs0·(1 + α·(T − T0))   ⇒   ΔT = T − T0 = (Rs/Rs0 − 1)/α,
/// with α = 0.00393 /K for copper and Rs0 the resistance at the reference temperature T0 (the
/// first identification's, taken with the motor at T0, or a configured one). Fed by whatever
/// estimate of Rs the drive has, with its σ; σ(ΔT) follows from both σ(Rs) and σ(Rs0), taken
/// as independent (so the first identification read against itself shows 0 K ± √2·σ/(α·Rs0),
/// where the truth is ± 0; any later estimate is independent of Rs0).
///
/// Protection: at or above foldback_C the current limit is folded back linearly, from the full
/// limit at foldback_C to min_current_fraction of it at trip_C; at or above trip_C the drive
/// faults (over_temperature). Pure: no allocation, no exceptions, single-threaded.

#include "bldc/core/invalid.hpp"

namespace bldc::core {

struct WindingTemperatureConfig {
  double alpha_per_K = 0.00393;   ///< temperature coefficient of the resistance α [1/K]
  double reference_C = 25.0;      ///< T0: the winding's temperature when Rs0 holds [°C]
  double reference_Rs_Ohm = 0.0;  ///< Rs0 [Ω]; 0: the first identification's estimate
  double foldback_C = 0.0;  ///< the current limit folds back from here to trip_C [°C]; 0: off
  double trip_C = 0.0;      ///< over_temperature fault here [°C]; 0: off
  double min_current_fraction = 0.2;  ///< the folded-back limit's share at trip_C, in (0, 1]
};

/// Valid (empty), or the first bad field and why: α > 0; T0, Rs0 >= 0 finite; with both
/// thresholds each 0 or above T0; a fold-back needs the trip, below it; min_current_fraction
/// in (0, 1].
Invalid ValidateWindingTemperatureConfig(const WindingTemperatureConfig& config);

/// What the winding's resistance says of its temperature.
struct WindingTemperatureEstimate {
  bool valid = false;                 ///< an Rs has been fed and Rs0 is known
  double Rs_Ohm = 0.0;                ///< the estimate fed last [Ω]
  double reference_Rs_Ohm = 0.0;      ///< Rs0 [Ω]
  double rise_K = 0.0;                ///< ΔT = (Rs/Rs0 − 1)/α [K]
  double temperature_C = 0.0;         ///< T0 + ΔT [°C]
  double sigma_K = 0.0;               ///< σ(ΔT) from σ(Rs) and σ(Rs0) [K]; 0: not known
  double current_limit_factor = 1.0;  ///< the share of the current limit left (fold-back)
  bool over_temperature = false;      ///< temperature_C >= trip_C (trip on)
};

class WindingTemperature {
 public:
  /// config must be valid (ValidateWindingTemperatureConfig); an invalid one aborts.
  explicit WindingTemperature(const WindingTemperatureConfig& config);

  /// Rs0 from an estimate taken at T0 (the first identification's), with its σ [Ω]. Ignored
  /// when the configuration gives reference_Rs_Ohm or the value is not finite and > 0.
  void SetReference(double Rs_Ohm, double sigma_Ohm) noexcept;
  /// Whether Rs0 is known (configured or set).
  bool has_reference() const noexcept { return reference_Rs_Ohm_ > 0.0; }
  /// A new estimate of Rs with its σ [Ω] (σ 0: not known). A value that is not finite and > 0
  /// is ignored. Without Rs0 the estimate stays invalid.
  void Update(double Rs_Ohm, double sigma_Ohm) noexcept;
  /// Forgets the estimate (not Rs0).
  void Reset() noexcept;

  const WindingTemperatureEstimate& estimate() const noexcept { return estimate_; }
  const WindingTemperatureConfig& config() const noexcept { return config_; }

 private:
  void Recompute() noexcept;

  WindingTemperatureConfig config_;
  double reference_Rs_Ohm_ = 0.0;
  double reference_sigma_Ohm_ = 0.0;
  double Rs_Ohm_ = 0.0;
  double sigma_Ohm_ = 0.0;
  bool have_Rs_ = false;
  WindingTemperatureEstimate estimate_{};
};

}  // namespace bldc::core
