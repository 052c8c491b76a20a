#pragma once
/// How a sampled loop advances time: the one type for the drive, the emulator, the links and
/// the configuration (loop.timing). The values are also the emulator wire's timing byte.

#include <cstdint>
#include <optional>
#include <string_view>

namespace bldc::core {

enum class Timing : std::uint8_t {
  kLockstep = 0,  ///< one period per command/reply pair, as fast as both sides answer
  kRealtime = 1,  ///< one period per wall-clock period; the drive sleeps to deadlines
};

/// "lockstep" / "realtime", the spelling of loop.timing.
constexpr std::string_view ToString(Timing t) noexcept {
  return t == Timing::kLockstep ? "lockstep" : "realtime";
}

/// The Timing a loop.timing string names, or nullopt.
constexpr std::optional<Timing> ParseTiming(std::string_view s) noexcept {
  if (s == "lockstep") return Timing::kLockstep;
  if (s == "realtime") return Timing::kRealtime;
  return std::nullopt;
}

}  // namespace bldc::core
