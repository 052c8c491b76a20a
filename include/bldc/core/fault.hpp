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
  kIdentificationImplausible = 301,  ///< the estimate failed the plausibility check
  kIdentificationInterrupted = 302,  ///< the bridge opened during identification too often
  kOverrunBurst = 401,               ///< too many late cycles in a block of cycles
};

std::string_view ToString(FaultCode code) noexcept;

/// One row of the fault table (docs/faults.md is generated from it: bldc-drive --fault-table).
struct FaultInfo {
  FaultCode code;
  std::string_view name;       ///< as published (drive_status_t.fault_name)
  std::string_view detection;  ///< the rule, with the configuration that sets it
  std::string_view bound;      ///< how soon after the condition the drive is in FAULT
  bool latches;                ///< stays in FAULT until CLEAR_FAULT
};

/// Every fault, in code order. The reaction is the same for all: see the file comment.
std::span<const FaultInfo> FaultTable() noexcept;

/// A latched fault and the value that tripped it.
struct Fault {
  FaultCode code = FaultCode::kNone;
  double value = 0.0;         ///< the offending value (A, rad/s, periods, status code, ...)
  std::int64_t sequence = 0;  ///< drive cycle it tripped in
};

}  // namespace bldc::core
