#include "bldc/core/fault.hpp"

namespace bldc::core {

std::string_view ToString(FaultCode code) noexcept {
  switch (code) {
    case FaultCode::kNone: return "none";
    case FaultCode::kLinkLost: return "link_lost";
    case FaultCode::kFeedbackTimeout: return "feedback_timeout";
    case FaultCode::kProtocolError: return "protocol_error";
    case FaultCode::kPeerFault: return "peer_fault";
    case FaultCode::kNonFiniteMeasurement: return "non_finite_measurement";
    case FaultCode::kOverCurrent: return "over_current";
    case FaultCode::kOverSpeed: return "over_speed";
    case FaultCode::kIdentificationImplausible: return "identification_implausible";
  }
  return "unknown";
}

}  // namespace bldc::core
