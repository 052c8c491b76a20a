#pragma once
/// The seam between the drive's state machine and the output-error fit, which is too heavy for
/// the control thread: the state machine hands over the identification window when control
/// starts and takes the refined estimate when it is ready. The server's implementation runs the
/// fit on a worker thread (bldc/server/refiner_thread.hpp); InlineRefiner runs it in Submit,
/// for the in-process simulation, replay and tests, where no deadline is at stake.

#include <span>

#include "bldc/core/identified_params.hpp"
#include "bldc/core/output_error_fit.hpp"

namespace bldc::core {

struct RefineOutcome {
  OutputErrorResult fit{};
  double compute_s = 0.0;  ///< wall time of the fit [s]
};

/// The estimate a fit gives: `algebraic` (what it was started from) with the fit's parameters,
/// σ, iterations and compute time, marked kOutputError. Meaningful unless the fit is kFailed.
IdentifiedParams RefinedEstimate(const IdentifiedParams& algebraic, const RefineOutcome& outcome);

class Refiner {
 public:
  virtual ~Refiner() = default;
  /// Starts refining `window` from `start` (the algebraic estimate), replacing any refinement
  /// under way. The window need stay valid only during the call.
  virtual void Submit(std::span<const WindowSample> window, const MotorParams& start) noexcept = 0;
  /// The outcome of the last Submit once it is ready (then true, once per Submit).
  virtual bool TryTake(RefineOutcome& outcome) noexcept = 0;
  /// Drops the refinement under way, if any: TryTake returns false until the next Submit.
  virtual void Cancel() noexcept = 0;
};

/// Fits in Submit, on the caller's thread (it allocates and takes milliseconds).
class InlineRefiner final : public Refiner {
 public:
  explicit InlineRefiner(const OutputErrorConfig& config) : config_(config) {}
  void Submit(std::span<const WindowSample> window, const MotorParams& start) noexcept override;
  bool TryTake(RefineOutcome& outcome) noexcept override;
  void Cancel() noexcept override { ready_ = false; }

 private:
  OutputErrorConfig config_;
  RefineOutcome outcome_{};
  bool ready_ = false;
};

}  // namespace bldc::core
