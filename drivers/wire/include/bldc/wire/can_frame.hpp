#pragma once
/// One CAN or CAN FD frame as the CAN seam passes it: fixed size, no allocation.

#include <array>
#include <cstdint>

namespace bldc::wire {

inline constexpr std::uint8_t kCanClassicMaxBytes = 8;
inline constexpr std::uint8_t kCanFdMaxBytes = 64;

struct CanFrame {
  std::uint32_t id = 0;      ///< 11-bit (or 29-bit when extended) identifier
  bool extended = false;     ///< 29-bit identifier
  bool fd = false;           ///< CAN FD frame (len up to 64)
  bool brs = false;          ///< FD bit-rate switch
  bool error_frame = false;  ///< a SocketCAN error frame (id holds CAN_ERR_* class bits)
  std::uint8_t len = 0;      ///< payload bytes used [0, 8] classic, FD DLC sizes up to 64
  std::array<std::uint8_t, kCanFdMaxBytes> data{};
  std::int64_t rx_timestamp_ns = 0;  ///< kernel rx time (CLOCK_REALTIME for SocketCAN) [ns]
};

/// True when len is a length CAN FD can carry (0..8, 12, 16, 20, 24, 32, 48, 64).
constexpr bool IsValidFdLength(std::uint8_t len) noexcept {
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
         len == 64;
}

}  // namespace bldc::wire
