#pragma once
/// The combined result of the two algebraic identifiers and its plausibility check.

#include <string_view>

#include "bldc/core/motor_params.hpp"

namespace bldc::core {

/// Rs, L, ep from the electrical identifier (18); ep/J from (24); J = êp / (ep/J)^.
struct IdentifiedParams {
  MotorParams params{0.0, 0.0, 0.0, 0.0};
  double ep_over_J = 0.0;   ///< [rad/(s²·A)]
  double gram_rcond = 0.0;  ///< electrical Gram matrix, scaled reciprocal condition
  bool electrical_conditioned = false;
  bool mechanical_conditioned = false;
  double elapsed_s = 0.0;  ///< identification time the estimate is based on
};

/// Range a plausible identified parameter must lie in (each bound inclusive).
struct PlausibilityBounds {
  MotorParams min{1e-3, 1e-6, 1e-4, 1e-8};
  MotorParams max{1e3, 1.0, 1e2, 10.0};
};

enum class PlausibilityStatus {
  kOk = 0,
  kNotConditioned,  ///< an identifier has not gathered a well-conditioned data set
  kNotFinite,
  kNonPositive,
  kOutOfBounds,
};

/// Checks, in this order: both identifiers conditioned; all four values finite; positive;
/// within bounds. noexcept; `first_bad_field` (if non-null) receives the offending field name.
PlausibilityStatus CheckPlausible(const IdentifiedParams& id, const PlausibilityBounds& bounds,
                                  std::string_view* first_bad_field = nullptr) noexcept;

std::string_view ToString(PlausibilityStatus s) noexcept;

}  // namespace bldc::core
