#pragma once
/// Numbered, banded fault codes of the drive (moteus style): 1xx link, 2xx measurement,
/// 3xx identification, 4xx timing. Every fault puts the drive in FAULT: zero voltage, power
/// stage disabled, latched until cleared by command.

#include <cstdint>
#include <string_view>

namespace bldc::core {

enum class FaultCode : std::uint16_t {
  kNone = 0,
  kLinkLost = 101,              ///< the driver reports the link down (peer closed, bus off)
  kFeedbackTimeout = 102,       ///< no fresh sample for more than max_missed_samples periods
  kProtocolError = 103,         ///< malformed or out-of-sequence frames
  kPeerFault = 104,             ///< the power stage reports a fault (watchdog, integrator)
  kNonFiniteMeasurement = 201,  ///< NaN or ±inf in a current, the speed or the angle
  kOverCurrent = 202,           ///< |ik| above the trip level
  kOverSpeed = 203,             ///< |ω| above the trip level
  kIdentificationImplausible = 301,  ///< the estimate failed the plausibility check
};

std::string_view ToString(FaultCode code) noexcept;

/// A latched fault and the value that tripped it.
struct Fault {
  FaultCode code = FaultCode::kNone;
  double value = 0.0;         ///< the offending value (A, rad/s, periods, status code, ...)
  std::int64_t sequence = 0;  ///< drive cycle it tripped in
};

}  // namespace bldc::core
