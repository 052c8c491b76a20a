#include "bldc/plant/load_profile.hpp"

#include <cmath>
#include <sstream>
#include <utility>

namespace bldc::plant {

double LoadProfile::TorqueAt(double t_s) const noexcept {
  double tau_Nm = constant_Nm;
  for (const LoadStep& s : steps) {
    if (s.t_s > t_s) break;  // sorted
    tau_Nm += s.tau_Nm;
  }
  return tau_Nm;
}

double FrictionModel::Torque_Nm(double omega_rad_s) const noexcept {
  const double r = omega_rad_s / stribeck_rad_s;
  const double dry_Nm = coulomb_Nm + (stiction_Nm - coulomb_Nm) * std::exp(-r * r);
  return dry_Nm * std::tanh(omega_rad_s / smoothing_rad_s) + viscous_Nm_s * omega_rad_s;
}

double FrictionModel::Slope_Nm_s(double omega_rad_s) const noexcept {
  const double r = omega_rad_s / stribeck_rad_s;
  const double g = std::exp(-r * r);
  const double dry_Nm = coulomb_Nm + (stiction_Nm - coulomb_Nm) * g;
  const double ddry = (stiction_Nm - coulomb_Nm) * g * (-2.0 * r / stribeck_rad_s);
  const double th = std::tanh(omega_rad_s / smoothing_rad_s);
  return ddry * th + dry_Nm * (1.0 - th * th) / smoothing_rad_s + viscous_Nm_s;
}

std::optional<LoadActive> ParseLoadActive(std::string_view name) noexcept {
  if (name == "driven") return LoadActive::kWhileDriven;
  if (name == "always") return LoadActive::kAlways;
  return std::nullopt;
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
  const FrictionModel& f = load.friction;
  const std::pair<const char*, double> non_negative[] = {{"coulomb_Nm", f.coulomb_Nm},
                                                         {"stiction_Nm", f.stiction_Nm},
                                                         {"viscous_Nm_s", f.viscous_Nm_s}};
  for (const auto& [name, v] : non_negative) {
    if (!(std::isfinite(v) && v >= 0.0)) {
      os << "load.friction." << name << " must be finite and >= 0, got " << v;
      return os.str();
    }
  }
  const std::pair<const char*, double> positive[] = {{"stribeck_rad_s", f.stribeck_rad_s},
                                                     {"smoothing_rad_s", f.smoothing_rad_s}};
  for (const auto& [name, v] : positive) {
    if (!(std::isfinite(v) && v > 0.0)) {
      os << "load.friction." << name << " must be finite and > 0, got " << v;
      return os.str();
    }
  }
  if (f.stiction_Nm < f.coulomb_Nm) {
    os << "load.friction.stiction_Nm = " << f.stiction_Nm
       << " is below coulomb_Nm = " << f.coulomb_Nm << " (the breakaway torque is the larger)";
    return os.str();
  }
  if (load.active != LoadActive::kWhileDriven && load.active != LoadActive::kAlways) {
    os << "load.active must be driven or always, got " << static_cast<int>(load.active);
    return os.str();
  }
  return {};
}

}  // namespace bldc::plant
