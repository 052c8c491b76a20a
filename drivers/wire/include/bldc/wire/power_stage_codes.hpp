#pragma once
/// What the drive and a power stage tell each other on every link, whatever its frames: the
/// drive's mode with each command and the power stage's status bits with each sample. Both the
/// drive's links (bldc::drivers) and the emulated power stage (bldc-plant) depend on these.

#include <cstdint>

#include "bldc/core/drive_state.hpp"
#include "bldc_inv/protocol.h"

namespace bldc::wire {

/// What the drive tells the power stage about itself with every command (the emulator uses it
/// to restart its SNR statistics per stage; an inverter may use it for its own checks): the
/// drive's state, with the numbers of core::DriveState (tied below).
enum class DriveModeCode : std::uint8_t { kIdle = 0, kIdentify = 1, kControl = 2, kFault = 3 };

/// The code of a drive state on the wire.
constexpr DriveModeCode ToModeCode(core::DriveState s) noexcept {
  return static_cast<DriveModeCode>(static_cast<std::uint8_t>(s));
}
static_assert(ToModeCode(core::DriveState::kIdle) == DriveModeCode::kIdle);
static_assert(ToModeCode(core::DriveState::kIdentify) == DriveModeCode::kIdentify);
static_assert(ToModeCode(core::DriveState::kControl) == DriveModeCode::kControl);
static_assert(ToModeCode(core::DriveState::kFault) == DriveModeCode::kFault);
static_assert(static_cast<unsigned>(DriveModeCode::kIdle) == BLDC_INV_MODE_IDLE);
static_assert(static_cast<unsigned>(DriveModeCode::kIdentify) == BLDC_INV_MODE_IDENTIFY);
static_assert(static_cast<unsigned>(DriveModeCode::kControl) == BLDC_INV_MODE_CONTROL);
static_assert(static_cast<unsigned>(DriveModeCode::kFault) == BLDC_INV_MODE_FAULT);

/// Status / fault bits a power stage reports (0 = healthy): the emulator's Sample::status and
/// the CAN inverter's Feedback status and Fault bits alike.
/// The numbers are the CAN protocol's (bldc_inv/protocol.h).
inline constexpr std::uint32_t kStatusWatchdogTripped = BLDC_INV_STATUS_WATCHDOG;   ///< no command
inline constexpr std::uint32_t kStatusIntegratorFailed = BLDC_INV_STATUS_HW_FAULT;  ///< plant died
inline constexpr std::uint32_t kStatusBadCommand = BLDC_INV_STATUS_BAD_COMMAND;     ///< zero held
inline constexpr std::uint32_t kStatusOverCurrent = BLDC_INV_STATUS_OVER_CURRENT;   ///< |ik| > trip
inline constexpr std::uint32_t kStatusFaultMask =
    kStatusWatchdogTripped | kStatusIntegratorFailed | kStatusBadCommand | kStatusOverCurrent;

}  // namespace bldc::wire
