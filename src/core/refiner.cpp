#include "bldc/core/refiner.hpp"

#include <chrono>

namespace bldc::core {

IdentifiedParams RefinedEstimate(const IdentifiedParams& algebraic, const RefineOutcome& outcome) {
  IdentifiedParams refined = algebraic;
  refined.source = Estimator::kOutputError;
  // The fit's σ says how well the window determines each parameter, whatever the algebraic
  // identifiers' conditioning was.
  refined.electrical_conditioned = refined.mechanical_conditioned = true;
  refined.params = outcome.fit.params;
  refined.sigma = outcome.fit.sigma;
  refined.ep_over_J = outcome.fit.params.ep_Nm_A / outcome.fit.params.J_kgm2;
  refined.compute_s = outcome.compute_s;
  refined.fit_iterations = outcome.fit.iterations;
  return refined;
}

void InlineRefiner::Submit(std::span<const WindowSample> window,
                           const MotorParams& start) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    outcome_.fit = FitOutputError(window, start, config_);
  } catch (...) {  // std::bad_alloc: no fit, the algebraic estimate stays in use
    outcome_.fit = OutputErrorResult{};
  }
  outcome_.compute_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ready_ = true;
}

bool InlineRefiner::TryTake(RefineOutcome& outcome) noexcept {
  if (!ready_) return false;
  outcome = outcome_;
  ready_ = false;
  return true;
}

}  // namespace bldc::core
