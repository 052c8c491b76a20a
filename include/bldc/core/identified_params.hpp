#pragma once
/// The combined result of the two algebraic identifiers and its plausibility check.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "bldc/core/motor_params.hpp"

namespace bldc::core {

/// Which estimator produced an estimate (identification.estimator): the paper's algebraic
/// identifiers, or the output-error fit (bldc/core/output_error_fit.hpp) refining them.
enum class Estimator : std::uint8_t {
  kAlgebraic = 0,
  kOutputError = 1,
};

std::string_view ToString(Estimator e) noexcept;

/// Rs, L, ep from the electrical identifier (18); ep/J from (24); J = êp / (ep/J)^. Or the
/// output-error fit's (source kOutputError), with each parameter's standard deviation.
struct IdentifiedParams {
  MotorParams params{0.0, 0.0, 0.0, 0.0};
  double ep_over_J = 0.0;   ///< [rad/(s²·A)]
  double gram_rcond = 0.0;  ///< electrical Gram matrix, scaled reciprocal condition
  bool electrical_conditioned = false;
  bool mechanical_conditioned = false;
  double elapsed_s = 0.0;  ///< identification time the estimate is based on
  Estimator source = Estimator::kAlgebraic;
  /// Standard deviation of each parameter (the fit's, from its Fisher information); 0: not
  /// known (the algebraic identifiers give none).
  MotorParams sigma{0.0, 0.0, 0.0, 0.0};
  double compute_s = 0.0;  ///< wall time the fit took (kOutputError) [s]
  int fit_iterations = 0;  ///< its Levenberg–Marquardt iterations
};

/// Range a plausible identified parameter must lie in (each bound inclusive).
struct PlausibilityBounds {
  MotorParams min{1e-3, 1e-6, 1e-4, 1e-8};
  MotorParams max{1e3, 1.0, 1e2, 10.0};
  /// An estimate whose σ / value exceeds this for a parameter is too uncertain to control on
  /// (checked where σ is known).
  double max_relative_sigma = 0.05;
};

enum class PlausibilityStatus : std::uint8_t {
  kOk = 0,
  kNotConditioned,  ///< an identifier has not gathered a well-conditioned data set
  kNotFinite,
  kNonPositive,
  kOutOfBounds,
  kTooUncertain,  ///< a parameter's σ / value above PlausibilityBounds::max_relative_sigma
};

/// Checks, in this order: both identifiers conditioned; all four values finite; positive;
/// within bounds; each known σ within max_relative_sigma of its value. noexcept; `first_bad_field`
/// (if non-null) receives the offending field name.
PlausibilityStatus CheckPlausible(const IdentifiedParams& id, const PlausibilityBounds& bounds,
                                  std::string_view* first_bad_field = nullptr) noexcept;

std::string_view ToString(PlausibilityStatus s) noexcept;

/// The fields CheckPlausible names (its only spelling of them), in its order.
inline constexpr std::array<std::string_view, 6> kPlausibilityFields{
    "electrical", "mechanical", "Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"};

/// A refusal as one Fault value: the status code plus (index + 1) / 8 for the field's index in
/// kPlausibilityFields (+0 for a field not among them), so the integer part stays the code.
double PlausibilityFaultValue(PlausibilityStatus status, std::string_view field) noexcept;

/// What a PlausibilityFaultValue holds, e.g. "identified value too uncertain (J_kgm2)".
std::string DescribePlausibilityFault(double value);

}  // namespace bldc::core
