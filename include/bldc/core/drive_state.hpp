#pragma once
/// The drive's state: the one type for it in the tree. DriveStateMachine moves through all four
/// (FAULT latched from any state); ControlCore's stage is one of the first three, never kFault
/// (faults are the state machine's, the control core knows none). The numbering is the LCM
/// wire value (drive_samples_t / drive_state_t / drive_status_t MODE_*), tied to it by
/// static_assert in src/server/lcm_contract.cpp.

#include <cstdint>
#include <string_view>

namespace bldc::core {

enum class DriveState : std::uint8_t { kIdle = 0, kIdentify = 1, kControl = 2, kFault = 3 };

/// "IDLE", "IDENTIFY", "CONTROL", "FAULT" ("UNKNOWN" for a value outside the enum).
std::string_view ToString(DriveState s) noexcept;

}  // namespace bldc::core
