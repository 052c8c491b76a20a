#include "bldc/core/winding_temperature.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "bldc/core/check.hpp"

namespace bldc::core {

Invalid ValidateWindingTemperatureConfig(const WindingTemperatureConfig& c) {
  if (!(std::isfinite(c.alpha_per_K) && c.alpha_per_K > 0.0)) {
    return Refuse("alpha_per_K", "must be finite and > 0, got ", c.alpha_per_K);
  }
  if (!std::isfinite(c.reference_C)) {
    return Refuse("reference_C", "must be finite, got ", c.reference_C);
  }
  if (!(std::isfinite(c.reference_Rs_Ohm) && c.reference_Rs_Ohm >= 0.0)) {
    return Refuse("reference_Rs_Ohm",
                  "must be finite and >= 0 (0: the first identification's), got ",
                  c.reference_Rs_Ohm);
  }
  for (const auto& [name, v] :
       {std::pair{"foldback_C", c.foldback_C}, std::pair{"trip_C", c.trip_C}}) {
    if (!std::isfinite(v)) return Refuse(name, "must be finite, got ", v);
    if (v != 0.0 && !(v > c.reference_C)) {
      return Refuse(name, "must be 0 (off) or above reference_C = ", c.reference_C, " C, got ", v);
    }
  }
  if (c.foldback_C != 0.0 && c.trip_C == 0.0) {
    return Refuse("foldback_C",
                  "needs trip_C (the fold-back reaches min_current_fraction there), "
                  "got trip_C = 0 and foldback_C = ",
                  c.foldback_C);
  }
  if (c.foldback_C != 0.0 && !(c.foldback_C < c.trip_C)) {
    return Refuse("foldback_C", "must be below trip_C = ", c.trip_C,
                  " C (the limit folds back before the fault), got ", c.foldback_C);
  }
  if (!(std::isfinite(c.min_current_fraction) && c.min_current_fraction > 0.0 &&
        c.min_current_fraction <= 1.0)) {
    return Refuse("min_current_fraction", "must be in (0, 1], got ", c.min_current_fraction);
  }
  return {};
}

namespace {
WindingTemperatureConfig Checked(const WindingTemperatureConfig& c) {
  const std::string config_error = ValidateWindingTemperatureConfig(c).Message();
  BLDC_CHECK(config_error.empty(), config_error.c_str());
  return c;
}

bool Usable(double Rs_Ohm) noexcept { return std::isfinite(Rs_Ohm) && Rs_Ohm > 0.0; }
double Sigma(double sigma_Ohm) noexcept {
  return std::isfinite(sigma_Ohm) && sigma_Ohm > 0.0 ? sigma_Ohm : 0.0;
}
}  // namespace

WindingTemperature::WindingTemperature(const WindingTemperatureConfig& config)
    : config_(Checked(config)), reference_Rs_Ohm_(config_.reference_Rs_Ohm) {
  Recompute();
}

void WindingTemperature::SetReference(double Rs_Ohm, double sigma_Ohm) noexcept {
  if (config_.reference_Rs_Ohm > 0.0 || !Usable(Rs_Ohm)) return;
  reference_Rs_Ohm_ = Rs_Ohm;
  reference_sigma_Ohm_ = Sigma(sigma_Ohm);
  Recompute();
}

void WindingTemperature::Update(double Rs_Ohm, double sigma_Ohm) noexcept {
  if (!Usable(Rs_Ohm)) return;
  Rs_Ohm_ = Rs_Ohm;
  sigma_Ohm_ = Sigma(sigma_Ohm);
  have_Rs_ = true;
  Recompute();
}

void WindingTemperature::Reset() noexcept {
  have_Rs_ = false;
  Recompute();
}

void WindingTemperature::Recompute() noexcept {
  WindingTemperatureEstimate e;
  e.reference_Rs_Ohm = reference_Rs_Ohm_;
  e.Rs_Ohm = Rs_Ohm_;
  e.valid = have_Rs_ && has_reference();
  if (e.valid) {
    const double alpha = config_.alpha_per_K;
    const double ratio = Rs_Ohm_ / reference_Rs_Ohm_;
    e.rise_K = (ratio - 1.0) / alpha;
    e.temperature_C = config_.reference_C + e.rise_K;
    // ∂ΔT/∂Rs = 1/(α·Rs0), ∂ΔT/∂Rs0 = −Rs/(α·Rs0²); the two estimates independent.
    const double d_rs = sigma_Ohm_ / reference_Rs_Ohm_;
    const double d_rs0 = ratio * reference_sigma_Ohm_ / reference_Rs_Ohm_;
    e.sigma_K = std::hypot(d_rs, d_rs0) / alpha;
    if (config_.foldback_C != 0.0 && e.temperature_C > config_.foldback_C) {
      const double s = std::clamp(
          (e.temperature_C - config_.foldback_C) / (config_.trip_C - config_.foldback_C), 0.0, 1.0);
      e.current_limit_factor = 1.0 - s * (1.0 - config_.min_current_fraction);
    }
    e.over_temperature = config_.trip_C != 0.0 && e.temperature_C >= config_.trip_C;
  } else {
    e.temperature_C = config_.reference_C;
  }
  estimate_ = e;
}

}  // namespace bldc::core
