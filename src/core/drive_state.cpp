#include "bldc/core/drive_state.hpp"

namespace bldc::core {

std::string_view ToString(DriveState s) noexcept {
  switch (s) {
    case DriveState::kIdle:
      return "IDLE";
    case DriveState::kIdentify:
      return "IDENTIFY";
    case DriveState::kControl:
      return "CONTROL";
    case DriveState::kFault:
      return "FAULT";
  }
  return "UNKNOWN";
}

}  // namespace bldc::core
