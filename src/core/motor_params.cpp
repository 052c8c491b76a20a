#include "bldc/core/motor_params.hpp"

#include <cmath>
#include <sstream>

namespace bldc::core {
namespace {
Invalid CheckPositive(const char* name, double v) {
  if (std::isfinite(v) && v > 0.0) return {};
  return Refuse(name, "must be finite and > 0, got ", v);
}
}  // namespace

Invalid ValidateMotorParams(const MotorParams& p) {
  for (const auto& [name, v] : {std::pair{"Rs_Ohm", p.Rs_Ohm}, std::pair{"L_H", p.L_H},
                                std::pair{"ep_Nm_A", p.ep_Nm_A}, std::pair{"J_kgm2", p.J_kgm2}}) {
    if (auto msg = CheckPositive(name, v); !msg.empty()) return msg;
  }
  return {};
}

Invalid ValidateMotorLimits(const MotorLimits& l) {
  if (auto msg = CheckPositive("phase_voltage_limit_V", l.phase_voltage_limit_V); !msg.empty())
    return msg;
  return CheckPositive("current_limit_A", l.current_limit_A);
}

}  // namespace bldc::core
