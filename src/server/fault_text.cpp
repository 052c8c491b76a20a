#include "bldc/server/fault_text.hpp"

#include <fmt/args.h>
#include <fmt/core.h>

#include <optional>
#include <string>
#include <string_view>

#include "bldc/core/identified_params.hpp"
#include "bldc/server/config_keys.hpp"

namespace bldc::server {
namespace {

using Args = fmt::dynamic_format_arg_store<fmt::format_context>;

/// Calls visit(placeholder, key, value, unit) for every setting a fault template may name
/// (core/fault.hpp lists them): the one list of how each is set and what it is now. An empty
/// key: not configurable, the value stands alone; an empty value: not known here.
template <typename Visit>
void ForEachSetting(const FaultSettings& s, Visit&& visit) {
  namespace keys = config_keys;
  const core::DriveStateMachineConfig& c = s.controller;
  const core::MotorLimits& limits = c.core.limits;
  visit("max_missed_samples", keys::kMaxMissed, std::optional(c.max_missed_samples), "");
  visit("lockstep_timeout_ms", keys::kLockstepTimeout, std::optional(s.lockstep_timeout_s * 1e3),
        "ms");
  visit("over_current_trip_A", keys::kOverCurrentTrip, std::optional(c.over_current_trip_A), "A");
  visit("over_speed_trip_rad_s", keys::kOverSpeedTrip, std::optional(c.over_speed_trip_rad_s),
        "rad/s");
  visit("current_limit_A", keys::kCurrentLimit, std::optional(limits.current_limit_A), "A");
  visit("phase_voltage_limit_V", keys::kPhaseVoltageLimit,
        std::optional(limits.phase_voltage_limit_V), "V");
  visit("stuck_samples", "", std::optional(c.stuck_samples), "");
  visit("stuck_min_voltage_V", "", std::optional(c.stuck_min_voltage_V), "V");
  visit("max_late_cycles_per_block", keys::kMaxLatePerBlock,
        std::optional(c.max_late_cycles_per_block), "");
  visit("overrun_block_cycles", "", std::optional(c.overrun_block_cycles), "");
  visit("max_identification_restarts", "", std::optional(c.max_identification_restarts), "");
  visit("max_relative_sigma", keys::kMaxRelativeSigma,
        std::optional(c.core.bounds.max_relative_sigma), "");
  visit("winding_foldback_C", keys::kThermalFoldback, std::optional(c.temperature.foldback_C), "C");
  visit("winding_trip_C", keys::kThermalTrip, std::optional(c.temperature.trip_C), "C");
  visit("winding_min_current_fraction", keys::kThermalMinCurrent,
        std::optional(c.temperature.min_current_fraction), "");
  visit("winding_reference_Rs_Ohm", keys::kThermalReferenceRs,
        std::optional(c.temperature.reference_Rs_Ohm), "Ohm");
  visit("can_watchdog_ms", keys::kCanWatchdog, s.can_watchdog_ms, "ms");
  visit("can_max_e2e_failures", keys::kCanMaxE2eFailures, s.can_max_e2e_failures, "");
  visit("plant_hold_periods", keys::kPlantHoldPeriods, std::optional<int>(), "");
}

/// A setting as the documentation names it: "`key` (value unit)", "`key`" when the value is
/// not known here, "value unit" when no key sets it.
template <typename T>
std::string Named(std::string_view key, const std::optional<T>& value, std::string_view unit) {
  if (!value) return fmt::format("`{}`", key);
  const std::string v =
      unit.empty() ? fmt::format("{}", *value) : fmt::format("{} {}", *value, unit);
  return key.empty() ? v : fmt::format("`{}` ({})", key, v);
}

/// For the detection and the bound: every setting by key and value. (The store is filled in
/// place: its named arguments point into it.)
void AddDocumentationArgs(const FaultSettings& s, Args& args) {
  ForEachSetting(
      s, [&args](const char* name, std::string_view key, const auto& value, std::string_view unit) {
        args.push_back(fmt::arg(name, Named(key, value, unit)));
      });
}

/// For the reason: every setting by value (by key when not known here), and the fault's value.
void AddReasonArgs(const core::Fault& f, core::FaultValueKind kind, const FaultSettings& s,
                   Args& args) {
  ForEachSetting(
      s, [&args](const char* name, std::string_view key, const auto& value, std::string_view unit) {
        if (value) {
          args.push_back(fmt::arg(name, *value));
        } else {
          args.push_back(fmt::arg(name, Named(key, value, unit)));
        }
      });
  switch (kind) {
    case core::FaultValueKind::kNumber:
      args.push_back(fmt::arg("value", f.value));
      break;
    case core::FaultValueKind::kStatusBits:
      args.push_back(fmt::arg("value", static_cast<unsigned>(f.value)));
      break;
    case core::FaultValueKind::kPlausibility:
      args.push_back(fmt::arg("value", core::DescribePlausibilityFault(f.value)));
      break;
  }
}

std::string Render(std::string_view template_text, const Args& args) {
  return fmt::vformat(fmt::string_view(template_text.data(), template_text.size()), args);
}

}  // namespace

FaultSettings FaultSettingsOf(const DriveServerConfig& config) {
  FaultSettings s;
  s.controller = config.controller;
  s.lockstep_timeout_s = config.lockstep_timeout_s;
  return s;
}

std::string DescribeFault(const core::Fault& f, const FaultSettings& settings) {
  if (f.code == core::FaultCode::kNone) return "no fault";
  const core::FaultInfo* info = core::FindFault(f.code);
  if (info == nullptr) return "unknown fault";
  Args args;
  AddReasonArgs(f, info->value_kind, settings, args);
  return Render(info->reason, args);
}

std::string FaultTableMarkdown(const FaultSettings& settings) {
  std::string out =
      "# Faults\n\n"
      "Generated by `bldc-drive --fault-table` from `src/core/fault.cpp` for the default "
      "configuration (ctest `FaultTableDocIsCurrent` checks this file against it); "
      "`bldc-drive --fault-table` with `--config FILE` or flags prints the table of that "
      "configuration.\n\n"
      "Every fault has the same reaction: the voltage command is zero from the cycle it trips "
      "in, the power stage is disabled (the emulator / inverter opens its bridge), the drive "
      "latches FAULT until a CLEAR_FAULT command (STOP leaves it in FAULT), and "
      "`BLDC_DRIVE_STATUS` carries the code, the name, a reason and the value that tripped it. "
      "Codes: 1xx the link to the power stage, 2xx measurements and commands, 3xx "
      "identification, 4xx the control loop. The power stage protects itself too: its command "
      "watchdog and over-current trip (reported as `peer_fault`) act without the drive.\n\n"
      "| code | name | detection | in FAULT within | latches |\n"
      "|---|---|---|---|---|\n";
  Args args;
  AddDocumentationArgs(settings, args);
  for (const core::FaultInfo& f : core::FaultTable()) {
    out += fmt::format("| {} | `{}` | {} | {} | {} |\n", static_cast<int>(f.code), f.name,
                       Render(f.detection, args), Render(f.bound, args), f.latches ? "yes" : "no");
  }
  return out;
}

}  // namespace bldc::server
