#pragma once
/// Velocity reference generators ω*(t) with the derivatives the GPI cascade feeds forward.

#include <cstdint>
#include <string>

#include "bldc/core/invalid.hpp"

namespace bldc::core {

/// ω*, dω*/dt, d²ω*/dt² at one instant. Steps contribute no impulse to the derivatives.
struct ReferenceSample {
  double omega_rad_s = 0.0;
  double domega_rad_s2 = 0.0;
  double ddomega_rad_s3 = 0.0;
};

enum class ReferenceKind : std::uint8_t { kConstant, kPaper };

/// The paper's trajectory (section V), in control time t (0 when control starts):
/// ω* = step1 for t < t1, step2 for t1 ≤ t < t2, then step2 + amplitude·sin(frequency·(t − t2)).
struct PaperTrajectory {
  double step1_rad_s = 300.0;
  double t1_s = 0.25;
  double step2_rad_s = 100.0;
  double t2_s = 0.5;
  double amplitude_rad_s = 260.0;
  double frequency_rad_s = 20.0;  ///< argument of the sine in radians per second
};

struct ReferenceConfig {
  ReferenceKind kind = ReferenceKind::kPaper;
  double constant_rad_s = 0.0;  ///< used by kConstant
  PaperTrajectory paper{};
  /// kPaper: > 0, the trajectory starts over every repeat_s of control time (t mod repeat_s;
  /// its restart is a step, as the paper's first one), so a run can last longer than one pass;
  /// 0: once, the sine from t2 on for ever. 0 or > paper.t2_s.
  double repeat_s = 0.0;
};

/// Evaluates the reference at control time t_s (negative t gives the value at 0). noexcept.
ReferenceSample EvaluateReference(const ReferenceConfig& config, double t_s) noexcept;

/// Valid (empty), or the bad field and why (start-up check; may allocate).
Invalid ValidateReference(const ReferenceConfig& config);

}  // namespace bldc::core
