#pragma once
/// The configuration keys the drive's texts name (the fault table: fault_text.hpp), in one
/// place until the configuration schema (src/config) owns every key and these refer to it.

#include <string_view>

namespace bldc::drive::config_keys {

inline constexpr std::string_view kMaxMissed = "loop.drive.max_missed";
inline constexpr std::string_view kLockstepTimeout = "loop.drive.lockstep_timeout_ms";
inline constexpr std::string_view kOverCurrentTrip = "limits.over_current_trip_A";
inline constexpr std::string_view kOverSpeedTrip = "limits.over_speed_trip_rad_s";
inline constexpr std::string_view kCurrentLimit = "limits.current_limit_A";
inline constexpr std::string_view kPhaseVoltageLimit = "limits.phase_voltage_limit_V";
inline constexpr std::string_view kCanWatchdog = "driver.can.watchdog_ms";
inline constexpr std::string_view kCanMaxE2eFailures = "driver.can.max_e2e_failures";
inline constexpr std::string_view kPlantHoldPeriods = "plant.hold_periods";
/// Set by a flag of bldc-drive only: it has no key yet.
inline constexpr std::string_view kMaxLatePerBlock = "--max-late-per-block";

}  // namespace bldc::drive::config_keys
