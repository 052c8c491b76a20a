#pragma once
/// The configuration keys the drive's texts name (the fault table: fault_text.hpp). Each is a
/// key of the configuration schema (src/config): a test checks it with config::IsKey.

#include <string_view>

namespace bldc::server::config_keys {

inline constexpr std::string_view kMaxMissed = "loop.drive.max_missed";
inline constexpr std::string_view kLockstepTimeout = "loop.drive.lockstep_timeout_ms";
inline constexpr std::string_view kOverCurrentTrip = "limits.over_current_trip_A";
inline constexpr std::string_view kOverSpeedTrip = "limits.over_speed_trip_rad_s";
inline constexpr std::string_view kCurrentLimit = "limits.current_limit_A";
inline constexpr std::string_view kPhaseVoltageLimit = "limits.phase_voltage_limit_V";
inline constexpr std::string_view kCanWatchdog = "driver.can.watchdog_ms";
inline constexpr std::string_view kCanMaxE2eFailures = "driver.can.max_e2e_failures";
inline constexpr std::string_view kPlantHoldPeriods = "plant.hold_periods";
inline constexpr std::string_view kMaxLatePerBlock = "loop.drive.max_late_per_block";
inline constexpr std::string_view kMaxRelativeSigma = "identification.max_relative_sigma";
inline constexpr std::string_view kThermalFoldback = "thermal.foldback_C";
inline constexpr std::string_view kThermalTrip = "thermal.trip_C";
inline constexpr std::string_view kThermalMinCurrent = "thermal.min_current_fraction";
inline constexpr std::string_view kThermalReferenceRs = "thermal.reference_Rs_Ohm";

}  // namespace bldc::server::config_keys
