#include "bldc/transport/can_bus.hpp"

namespace bldc::transport {

const char* ToString(CanStatus s) noexcept {
  switch (s) {
    case CanStatus::kOk:
      return "ok";
    case CanStatus::kTimeout:
      return "timeout";
    case CanStatus::kErrorPassive:
      return "error passive";
    case CanStatus::kBusOff:
      return "bus-off";
    case CanStatus::kNoInterface:
      return "no interface";
    case CanStatus::kIoError:
      return "i/o error";
    case CanStatus::kInvalidFrame:
      return "invalid frame";
  }
  return "unknown";
}

const char* ToString(CanBusState s) noexcept {
  switch (s) {
    case CanBusState::kErrorActive:
      return "error active";
    case CanBusState::kErrorWarning:
      return "error warning";
    case CanBusState::kErrorPassive:
      return "error passive";
    case CanBusState::kBusOff:
      return "bus-off";
  }
  return "unknown";
}

}  // namespace bldc::transport
