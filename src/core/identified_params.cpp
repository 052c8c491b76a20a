#include "bldc/core/identified_params.hpp"

#include <array>
#include <cmath>
#include <utility>

namespace bldc::core {

PlausibilityStatus CheckPlausible(const IdentifiedParams& id, const PlausibilityBounds& bounds,
                                  std::string_view* first_bad_field) noexcept {
  const std::array<std::pair<std::string_view, std::array<double, 3>>, 4> fields{{
      {kPlausibilityFields[2], {id.params.Rs_Ohm, bounds.min.Rs_Ohm, bounds.max.Rs_Ohm}},
      {kPlausibilityFields[3], {id.params.L_H, bounds.min.L_H, bounds.max.L_H}},
      {kPlausibilityFields[4], {id.params.ep_Nm_A, bounds.min.ep_Nm_A, bounds.max.ep_Nm_A}},
      {kPlausibilityFields[5], {id.params.J_kgm2, bounds.min.J_kgm2, bounds.max.J_kgm2}},
  }};
  const auto fail = [&](PlausibilityStatus s, std::string_view field) {
    if (first_bad_field != nullptr) *first_bad_field = field;
    return s;
  };
  if (!id.electrical_conditioned)
    return fail(PlausibilityStatus::kNotConditioned, kPlausibilityFields[0]);
  if (!id.mechanical_conditioned)
    return fail(PlausibilityStatus::kNotConditioned, kPlausibilityFields[1]);
  for (const auto& [name, v] : fields) {
    if (!std::isfinite(v[0])) return fail(PlausibilityStatus::kNotFinite, name);
  }
  for (const auto& [name, v] : fields) {
    if (!(v[0] > 0.0)) return fail(PlausibilityStatus::kNonPositive, name);
  }
  for (const auto& [name, v] : fields) {
    if (v[0] < v[1] || v[0] > v[2]) return fail(PlausibilityStatus::kOutOfBounds, name);
  }
  const std::array<std::pair<std::string_view, std::array<double, 2>>, 4> sigmas{{
      {kPlausibilityFields[2], {id.sigma.Rs_Ohm, id.params.Rs_Ohm}},
      {kPlausibilityFields[3], {id.sigma.L_H, id.params.L_H}},
      {kPlausibilityFields[4], {id.sigma.ep_Nm_A, id.params.ep_Nm_A}},
      {kPlausibilityFields[5], {id.sigma.J_kgm2, id.params.J_kgm2}},
  }};
  for (const auto& [name, v] : sigmas) {
    if (!std::isfinite(v[0]) || v[0] > bounds.max_relative_sigma * v[1]) {
      return fail(PlausibilityStatus::kTooUncertain, name);
    }
  }
  return PlausibilityStatus::kOk;
}

std::string_view ToString(Estimator e) noexcept {
  switch (e) {
    case Estimator::kAlgebraic:
      return "algebraic";
    case Estimator::kOutputError:
      return "output-error";
  }
  return "unknown";
}

std::string_view ToString(PlausibilityStatus s) noexcept {
  switch (s) {
    case PlausibilityStatus::kOk:
      return "ok";
    case PlausibilityStatus::kNotConditioned:
      return "identification not conditioned";
    case PlausibilityStatus::kNotFinite:
      return "identified value not finite";
    case PlausibilityStatus::kNonPositive:
      return "identified value not positive";
    case PlausibilityStatus::kOutOfBounds:
      return "identified value out of bounds";
    case PlausibilityStatus::kTooUncertain:
      return "identified value too uncertain";
  }
  return "unknown";
}

double PlausibilityFaultValue(PlausibilityStatus status, std::string_view field) noexcept {
  double fraction = 0.0;
  for (std::size_t k = 0; k < kPlausibilityFields.size(); ++k) {
    if (kPlausibilityFields[k] == field) fraction = static_cast<double>(k + 1) / 8.0;
  }
  return static_cast<double>(static_cast<int>(status)) + fraction;
}

std::string DescribePlausibilityFault(double value) {
  if (!std::isfinite(value) || value < 0.0) return "unknown";
  const double whole = std::floor(value);
  std::string text(ToString(static_cast<PlausibilityStatus>(static_cast<int>(whole))));
  const auto index = static_cast<long>(std::lround((value - whole) * 8.0)) - 1;
  if (index >= 0 && index < static_cast<long>(kPlausibilityFields.size())) {
    text += " (" + std::string(kPlausibilityFields[static_cast<std::size_t>(index)]) + ")";
  }
  return text;
}

}  // namespace bldc::core
