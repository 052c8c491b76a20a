#include "bldc/core/parameter_schedule.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace bldc::core {
namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

constexpr std::array<const char*, kScheduledParamCount> kParamNames = {"Rs_Ohm", "L_H", "ep_Nm_A",
                                                                       "J_kgm2", "tau_load_Nm"};

double Initial(ScheduledParam p) noexcept { return p == ScheduledParam::kLoad ? 0.0 : 1.0; }

/// The factor range of one motor parameter over the schedule (the values are piecewise linear
/// between the changes' `to`, so the extremes are among them and the nominal 1).
template <class Pick>
double Extreme(const ParameterSchedule& s, ScheduledParam p, Pick pick) noexcept {
  double v = 1.0;
  for (const ParameterChange& c : s.changes) {
    if (c.param == p) v = pick(v, c.to);
  }
  return v;
}

MotorParams Factors(const ParameterSchedule& s, double (*pick)(double, double)) noexcept {
  return {Extreme(s, ScheduledParam::kRs, pick), Extreme(s, ScheduledParam::kL, pick),
          Extreme(s, ScheduledParam::kEp, pick), Extreme(s, ScheduledParam::kJ, pick)};
}

}  // namespace

double ParameterSchedule::ValueAt(ScheduledParam param, double ramps_at_s,
                                  double steps_at_s) const noexcept {
  double v = Initial(param);
  for (const ParameterChange& c : changes) {
    if (c.param != param) continue;
    if (c.kind == ChangeKind::kStep) {
      if (c.start_s > steps_at_s) break;  // in time order
      v = c.to;
      continue;
    }
    if (c.start_s > ramps_at_s) break;
    if (ramps_at_s >= c.end_s) {
      v = c.to;
      continue;
    }
    v += (c.to - v) * (ramps_at_s - c.start_s) / (c.end_s - c.start_s);
    break;  // inside this ramp: no later change has begun
  }
  return v;
}

MotorParams ParameterSchedule::ParamsAt(const MotorParams& nominal, double t_s) const noexcept {
  if (changes.empty()) return nominal;
  return {nominal.Rs_Ohm * ValueAt(ScheduledParam::kRs, t_s),
          nominal.L_H * ValueAt(ScheduledParam::kL, t_s),
          nominal.ep_Nm_A * ValueAt(ScheduledParam::kEp, t_s),
          nominal.J_kgm2 * ValueAt(ScheduledParam::kJ, t_s)};
}

double ParameterSchedule::NextBreakAfter(double t_s) const noexcept {
  double next = kNever;
  for (const ParameterChange& c : changes) {
    if (c.start_s > t_s) next = std::min(next, c.start_s);
    if (c.kind == ChangeKind::kRamp && c.end_s > t_s) next = std::min(next, c.end_s);
  }
  return next;
}

MotorParams ParameterSchedule::MinFactors() const noexcept {
  return Factors(*this, [](double a, double b) { return std::min(a, b); });
}

MotorParams ParameterSchedule::MaxFactors() const noexcept {
  return Factors(*this, [](double a, double b) { return std::max(a, b); });
}

std::optional<ScheduledParam> ParseScheduledParam(std::string_view name) noexcept {
  for (std::size_t k = 0; k < kParamNames.size(); ++k) {
    if (name == kParamNames[k]) return static_cast<ScheduledParam>(k);
  }
  return std::nullopt;
}

const char* ToString(ScheduledParam param) noexcept {
  const auto k = static_cast<std::size_t>(param);
  return k < kParamNames.size() ? kParamNames[k] : "unknown";
}

std::optional<ChangeKind> ParseChangeKind(std::string_view name) noexcept {
  if (name == "step") return ChangeKind::kStep;
  if (name == "ramp") return ChangeKind::kRamp;
  return std::nullopt;
}

const char* ToString(ChangeKind kind) noexcept {
  switch (kind) {
    case ChangeKind::kStep:
      return "step";
    case ChangeKind::kRamp:
      return "ramp";
  }
  return "unknown";
}

Invalid ValidateParameterSchedule(const ParameterSchedule& schedule) {
  std::array<double, kScheduledParamCount> last_end_s{};
  std::array<int, kScheduledParamCount> last_index{};
  last_index.fill(-1);
  for (std::size_t k = 0; k < schedule.changes.size(); ++k) {
    const ParameterChange& c = schedule.changes[k];
    const std::string at = "changes[" + std::to_string(k) + "].";
    const auto p = static_cast<std::size_t>(c.param);
    if (p >= kParamNames.size()) return Refuse(at + "param", "is not a parameter: ", p);
    if (c.kind != ChangeKind::kStep && c.kind != ChangeKind::kRamp) {
      return Refuse(at + "kind", "must be step or ramp, got ", static_cast<int>(c.kind));
    }
    if (!(std::isfinite(c.start_s) && c.start_s >= 0.0)) {
      return Refuse(at + "start_s", "must be finite and >= 0, got ", c.start_s);
    }
    if (c.kind == ChangeKind::kRamp && !(std::isfinite(c.end_s) && c.end_s > c.start_s)) {
      return Refuse(at + "end_s", "must be finite and after start_s = ", c.start_s,
                    " (a ramp), got ", c.end_s);
    }
    if (c.kind == ChangeKind::kStep && c.end_s != c.start_s) {
      return Refuse(at + "end_s", "is for ramps: a step acts at start_s = ", c.start_s, ", got ",
                    c.end_s);
    }
    if (c.param == ScheduledParam::kLoad) {
      if (!std::isfinite(c.to)) {
        return Refuse(at + "to", "must be finite (the added load torque [N*m]), got ", c.to);
      }
    } else if (!(std::isfinite(c.to) && c.to > 0.0)) {
      return Refuse(at + "to", "must be finite and > 0 (a factor of the nominal ", kParamNames[p],
                    "), got ", c.to);
    }
    if (last_index[p] >= 0 && c.start_s < last_end_s[p]) {
      return Refuse(at + "start_s", "= ", c.start_s, " is before the end of changes[",
                    last_index[p], "] of ", kParamNames[p], " at ", last_end_s[p],
                    " s (the changes of one parameter are in time order and do not overlap)");
    }
    last_end_s[p] = c.end_s;
    last_index[p] = static_cast<int>(k);
  }
  return {};
}

}  // namespace bldc::core
