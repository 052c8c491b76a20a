#pragma once
/// The drive's fault model: one table of numbered faults (FaultTable()), each with its detection
/// rule, its reaction and whether it latches. Codes are banded: 1xx the link to the power
/// stage, 2xx measurements and commands, 3xx identification, 4xx the control loop itself.
/// Every fault has the same reaction — zero voltage, power stage disabled, FAULT latched until
/// CLEAR_FAULT — and is published on LCM (drive_status_t) with the value that tripped it.

#include <cstdint>
#include <span>
#include <string_view>

namespace bldc::core {

enum class FaultCode : std::uint16_t {
  kNone = 0,
  kLinkLost = 101,              ///< the driver reports the link down (peer closed, interface gone)
  kFeedbackTimeout = 102,       ///< no fresh sample for more than max_missed_samples periods
  kProtocolError = 103,         ///< malformed or out-of-sequence frames
  kPeerFault = 104,             ///< the power stage reports a fault (watchdog, over-current, ...)
  kBusOff = 105,                ///< the CAN controller is bus-off
  kE2eFailure = 106,            ///< a run of frames rejected by the end-to-end check
  kNonFiniteMeasurement = 201,  ///< NaN or ±inf in a current, the speed or the angle
  kOverCurrent = 202,           ///< |ik| above the trip level
  kOverSpeed = 203,             ///< |ω| above the trip level
  kStuckMeasurement = 204,      ///< the measurement frozen while voltage is applied
  kVoltageCommandOutOfRange = 205,   ///< the computed voltage beyond the bus limit or not finite
  kOverTemperature = 206,            ///< the winding's temperature from Rs at the trip level
  kIdentificationImplausible = 301,  ///< the estimate failed the plausibility check
  kIdentificationInterrupted = 302,  ///< the bridge opened during identification too often
  kOnlineEstimateImplausible = 303,  ///< the on-line estimate left its plausible range
  kOverrunBurst = 401,               ///< too many late cycles in a block of cycles
};

std::string_view ToString(FaultCode code) noexcept;

/// What a fault's value is, and so how its reason reads it.
enum class FaultValueKind : std::uint8_t {
  kNumber,        ///< a quantity or a count (A, rad/s, periods, samples, ...)
  kStatusBits,    ///< the power stage's status bits (an unsigned integer)
  kPlausibility,  ///< a PlausibilityStatus code, read as its name
};

/// One row of the fault table: docs/faults.md and every published reason are rendered from it
/// (server/fault_text.hpp; bldc-drive --fault-table). The three texts are templates in
/// std::format syntax. `{name}` is a setting: a DriveStateMachineConfig field (max_missed_samples,
/// over_current_trip_A, over_speed_trip_rad_s, stuck_samples, stuck_min_voltage_V,
/// max_late_cycles_per_block, overrun_block_cycles, max_identification_restarts), a limit or
/// bound of its core (phase_voltage_limit_V, current_limit_A, max_relative_sigma), its winding
/// temperature's (winding_foldback_C, winding_trip_C, winding_min_current_fraction,
/// winding_reference_Rs_Ohm), or a setting of
/// the drive around it (lockstep_timeout_ms, can_watchdog_ms, can_max_e2e_failures,
/// plant_hold_periods). In the detection and the bound a setting reads as its configuration key
/// with the effective value; in the reason as the value alone, where `{value}` is the value that
/// tripped the fault.
struct FaultInfo {
  FaultCode code;
  std::string_view name;       ///< as published (drive_status_t.fault_name)
  std::string_view detection;  ///< the rule, naming the settings that set it
  std::string_view bound;      ///< how soon after the condition the drive is in FAULT
  std::string_view reason;     ///< why it tripped (drive_status_t.fault_reason)
  FaultValueKind value_kind;   ///< what `{value}` is in the reason
  bool latches;                ///< stays in FAULT until CLEAR_FAULT
};

/// Every fault, in code order. The reaction is the same for all: see the file comment.
std::span<const FaultInfo> FaultTable() noexcept;

/// The row of `code`; nullptr for kNone and for a code not in the table.
const FaultInfo* FindFault(FaultCode code) noexcept;

/// A latched fault and the value that tripped it.
struct Fault {
  FaultCode code = FaultCode::kNone;
  double value = 0.0;         ///< the offending value (A, rad/s, periods, status code, ...)
  std::int64_t sequence = 0;  ///< drive cycle it tripped in
};

}  // namespace bldc::core
