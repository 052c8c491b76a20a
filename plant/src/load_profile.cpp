#include "bldc/plant/load_profile.hpp"

#include <cmath>
#include <sstream>

namespace bldc::plant {

double LoadProfile::TorqueAt(double t_s) const noexcept {
  double tau_Nm = constant_Nm;
  for (const LoadStep& s : steps) {
    if (s.t_s > t_s) break;  // sorted
    tau_Nm += s.tau_Nm;
  }
  return tau_Nm;
}

double LoadProfile::NextStepAfter(double t_s) const noexcept {
  for (const LoadStep& s : steps) {
    if (s.t_s > t_s) return s.t_s;
  }
  return std::numeric_limits<double>::infinity();
}

std::string ValidateLoadProfile(const LoadProfile& load) {
  std::ostringstream os;
  if (!std::isfinite(load.constant_Nm)) {
    os << "load.constant_Nm must be finite, got " << load.constant_Nm;
    return os.str();
  }
  for (std::size_t k = 0; k < load.steps.size(); ++k) {
    const LoadStep& s = load.steps[k];
    if (!std::isfinite(s.t_s)) {
      os << "load.steps[" << k << "].t_s must be finite, got " << s.t_s;
      return os.str();
    }
    if (!std::isfinite(s.tau_Nm)) {
      os << "load.steps[" << k << "].tau_Nm must be finite, got " << s.tau_Nm;
      return os.str();
    }
    if (k > 0 && s.t_s < load.steps[k - 1].t_s) {
      os << "load.steps[" << k << "].t_s = " << s.t_s << " is before load.steps[" << k - 1
         << "].t_s = " << load.steps[k - 1].t_s << " (steps must be sorted by time)";
      return os.str();
    }
  }
  return {};
}

}  // namespace bldc::plant
