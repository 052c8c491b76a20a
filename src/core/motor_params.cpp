#include "bldc/core/motor_params.hpp"

#include <cmath>
#include <sstream>

namespace bldc::core {
namespace {
std::string CheckPositive(const char* name, double v) {
  if (std::isfinite(v) && v > 0.0) return {};
  std::ostringstream os;
  os << name << " must be finite and > 0, got " << v;
  return os.str();
}
}  // namespace

std::string ValidateMotorParams(const MotorParams& p) {
  for (const auto& [name, v] : {std::pair{"Rs_Ohm", p.Rs_Ohm}, std::pair{"L_H", p.L_H},
                                std::pair{"ep_Nm_A", p.ep_Nm_A}, std::pair{"J_kgm2", p.J_kgm2}}) {
    if (auto msg = CheckPositive(name, v); !msg.empty()) return msg;
  }
  return {};
}

std::string ValidateMotorLimits(const MotorLimits& l) {
  if (auto msg = CheckPositive("phase_voltage_limit_V", l.phase_voltage_limit_V); !msg.empty())
    return msg;
  return CheckPositive("current_limit_A", l.current_limit_A);
}

}  // namespace bldc::core
