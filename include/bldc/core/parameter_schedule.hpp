#pragma once
/// A plant whose parameters change while it runs: steps and ramps of Rs, L, ep, J and of an
/// added active load torque at given plant times (the copper heating, a payload picked up, a
/// load that steps). The truth of a simulated run: the plant integrates under it (MotorPlant),
/// a benchmark scores estimates against it. Pure: no allocation after construction.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bldc/core/invalid.hpp"
#include "bldc/core/motor_params.hpp"

namespace bldc::core {

/// What a change acts on. The motor's parameters are scheduled as factors of their nominal
/// value (PlantConfig::params): 1.3 is +30 %. The load is scheduled as a torque added to the
/// active load (LoadProfile's constant and steps) [N·m], starting from 0.
enum class ScheduledParam : std::uint8_t {
  kRs = 0,    ///< "Rs_Ohm"
  kL = 1,     ///< "L_H"
  kEp = 2,    ///< "ep_Nm_A"
  kJ = 3,     ///< "J_kgm2"
  kLoad = 4,  ///< "tau_load_Nm"
};
inline constexpr int kScheduledParamCount = 5;

enum class ChangeKind : std::uint8_t {
  kStep = 0,  ///< "step": the value jumps to `to` at start_s
  kRamp = 1,  ///< "ramp": linear from the value at start_s to `to` at end_s
};

/// One change of one parameter.
struct ParameterChange {
  ScheduledParam param = ScheduledParam::kRs;
  ChangeKind kind = ChangeKind::kStep;
  double start_s = 0.0;  ///< plant time of the step, or of the ramp's start [s]
  double end_s = 0.0;    ///< ramps: plant time the ramp ends [s] (> start_s); steps: = start_s
  double to = 1.0;       ///< the value reached: a factor (motor parameters) or N·m (load)
};

/// v(t) of each parameter, piecewise linear in t: the nominal (factor 1, load 0) until its
/// first change, then each change in time order: a step sets v = to at start_s (v(start_s) is
/// the new value), a ramp goes linearly from v(start_s) to `to` over [start_s, end_s] and holds
/// it after. The changes of one parameter must not overlap (ValidateParameterSchedule).
///
/// How the plant (bldc::plant::MotorPlant) applies it: a step is a discontinuity of the right-hand
/// side, so a period that contains one is split there and the integrator restarted (Reinit),
/// exactly like a load step; a ramp is continuous and is evaluated inside the right-hand side at
/// the integrator's time, with segment boundaries only at its two corners.
struct ParameterSchedule {
  std::vector<ParameterChange> changes;  ///< any order across parameters; see the validator

  bool empty() const noexcept { return changes.empty(); }
  /// v(t) of `param` with its steps taken as they are at steps_at_s and its ramps evaluated at
  /// ramps_at_s (the two are equal, except inside a segment of the plant, where a step just
  /// after the segment start counts as at it). O(number of changes), no allocation.
  double ValueAt(ScheduledParam param, double ramps_at_s, double steps_at_s) const noexcept;
  double ValueAt(ScheduledParam param, double t_s) const noexcept {
    return ValueAt(param, t_s, t_s);
  }
  /// The motor's parameters at t_s: nominal times each factor. Exactly `nominal` when the
  /// schedule is empty or before any change.
  MotorParams ParamsAt(const MotorParams& nominal, double t_s) const noexcept;
  /// The added active load torque at t_s [N·m].
  double LoadAt(double t_s) const noexcept { return ValueAt(ScheduledParam::kLoad, t_s); }
  /// The first time strictly after t_s at which a step acts or a ramp starts or ends (the
  /// plant's segment boundaries); +∞ if none.
  double NextBreakAfter(double t_s) const noexcept;
  /// The smallest and largest factor each motor parameter takes (for the explicit
  /// integrator's step bound): {Rs, L, ep, J}.
  MotorParams MinFactors() const noexcept;
  MotorParams MaxFactors() const noexcept;
};

/// "Rs_Ohm" → kRs, ..., "tau_load_Nm" → kLoad; else nullopt.
std::optional<ScheduledParam> ParseScheduledParam(std::string_view name) noexcept;
/// The name ParseScheduledParam accepts.
const char* ToString(ScheduledParam param) noexcept;
/// "step" → kStep, "ramp" → kRamp; else nullopt.
std::optional<ChangeKind> ParseChangeKind(std::string_view name) noexcept;
const char* ToString(ChangeKind kind) noexcept;

/// Valid (empty), or the first problem with its field as changes[k].<field>:
/// times finite and >= 0; a ramp's end_s > start_s, a step's end_s = start_s; `to` finite and,
/// for a motor parameter, > 0; the changes of one parameter in time order and not overlapping
/// (a change starts at or after the previous one's end). Positive factors of a valid nominal
/// motor keep it valid at every instant.
Invalid ValidateParameterSchedule(const ParameterSchedule& schedule);

}  // namespace bldc::core
