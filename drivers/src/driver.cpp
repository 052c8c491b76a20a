#include "bldc/drivers/driver.hpp"

namespace bldc::drivers {

const char* ToString(DriverStatus s) noexcept {
  switch (s) {
    case DriverStatus::kOk:
      return "kOk";
    case DriverStatus::kNoNewSample:
      return "kNoNewSample";
    case DriverStatus::kPeerHolding:
      return "kPeerHolding";
    case DriverStatus::kTimeout:
      return "kTimeout";
    case DriverStatus::kLinkLost:
      return "kLinkLost";
    case DriverStatus::kProtocolError:
      return "kProtocolError";
    case DriverStatus::kBusOff:
      return "kBusOff";
    case DriverStatus::kE2eFailure:
      return "kE2eFailure";
    case DriverStatus::kPeerFault:
      return "kPeerFault";
    case DriverStatus::kNotOpen:
      return "kNotOpen";
    case DriverStatus::kInvalidArgument:
      return "kInvalidArgument";
  }
  return "unknown DriverStatus";
}

}  // namespace bldc::drivers
