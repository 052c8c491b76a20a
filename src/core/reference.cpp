#include "bldc/core/reference.hpp"

#include <cmath>
#include <sstream>

namespace bldc::core {

ReferenceSample EvaluateReference(const ReferenceConfig& config, double t_s) noexcept {
  if (config.kind == ReferenceKind::kConstant) return {config.constant_rad_s, 0.0, 0.0};
  const PaperTrajectory& p = config.paper;
  if (config.repeat_s > 0.0 && t_s >= config.repeat_s) t_s = std::fmod(t_s, config.repeat_s);
  if (t_s < p.t1_s) return {p.step1_rad_s, 0.0, 0.0};
  if (t_s < p.t2_s) return {p.step2_rad_s, 0.0, 0.0};
  const double w = p.frequency_rad_s;
  const double arg = w * (t_s - p.t2_s);
  return {p.step2_rad_s + p.amplitude_rad_s * std::sin(arg), p.amplitude_rad_s * w * std::cos(arg),
          -p.amplitude_rad_s * w * w * std::sin(arg)};
}

Invalid ValidateReference(const ReferenceConfig& config) {
  const PaperTrajectory& p = config.paper;
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(config.constant_rad_s)) {
    return Refuse("reference.constant_rad_s", "must be finite, got ", config.constant_rad_s);
  }
  for (const auto& [name, v] :
       {std::pair{"step1_rad_s", p.step1_rad_s}, std::pair{"step2_rad_s", p.step2_rad_s},
        std::pair{"amplitude_rad_s", p.amplitude_rad_s},
        std::pair{"frequency_rad_s", p.frequency_rad_s}}) {
    if (!finite(v))
      return Refuse(std::string("reference.paper.") + name, "must be finite, got ", v);
  }
  if (!(p.t1_s > 0.0) || !(p.t2_s > p.t1_s)) {
    return Refuse("reference.paper.t2_s", "need 0 < t1_s < t2_s, got t1_s=", p.t1_s,
                  " t2_s=", p.t2_s);
  }
  if (!(std::isfinite(config.repeat_s) && (config.repeat_s == 0.0 || config.repeat_s > p.t2_s))) {
    return Refuse("reference.repeat_s", "must be 0 (once) or after t2_s = ", p.t2_s, ", got ",
                  config.repeat_s);
  }
  return {};
}

}  // namespace bldc::core
