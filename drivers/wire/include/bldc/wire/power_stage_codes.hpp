#pragma once
/// What the drive and a power stage tell each other on every link, whatever its frames: the
/// drive's mode with each command and the power stage's status bits with each sample. Both the
/// drive's links (bldc::drivers) and the emulated power stage (bldc-plant) depend on these.

#include <cstdint>

#include "bldc/core/drive_state.hpp"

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

/// Status / fault bits a power stage reports (0 = healthy): the emulator's Sample::status and
/// the CAN inverter's Feedback status and Fault bits alike.
inline constexpr std::uint32_t kStatusWatchdogTripped = 1u << 0;   ///< no command in time: off
inline constexpr std::uint32_t kStatusIntegratorFailed = 1u << 1;  ///< emulator: plant stopped
inline constexpr std::uint32_t kStatusBadCommand = 1u << 2;   ///< unusable set-point: zero held
inline constexpr std::uint32_t kStatusOverCurrent = 1u << 3;  ///< |ik| over the trip: off
inline constexpr std::uint32_t kStatusFaultMask =
    kStatusWatchdogTripped | kStatusIntegratorFailed | kStatusBadCommand | kStatusOverCurrent;

}  // namespace bldc::wire
