#pragma once
/// The one seam for a CAN bus: SocketCanBus (Linux raw socket) and FakeCanBus (the test double
/// in test/support) implement it. The inverter codec (bldc/wire/can_inverter_protocol.hpp)
/// never sees it.

#include <cstdint>

#include "bldc/wire/can_frame.hpp"

namespace bldc::transport {

/// Banded results (moteus style): 0 ok; 1–9 nothing yet (not an error); 2x bus state faults;
/// 3x interface / socket faults; 4x bad calls.
enum class CanStatus : std::uint8_t {
  kOk = 0,
  kTimeout = 1,        ///< no frame (Receive) or no room (Send) by the deadline
  kErrorPassive = 20,  ///< controller is error passive: frames may still pass, link degraded
  kBusOff = 21,        ///< controller is bus-off: nothing is sent until it restarts
  kNoInterface = 30,   ///< the interface is gone or down
  kIoError = 31,       ///< another socket error
  kInvalidFrame = 40,  ///< len not a valid (FD) length, FD frame on a classic-only socket
};

const char* ToString(CanStatus s) noexcept;

/// Controller state as the error frames report it (ISO 11898-1 fault confinement).
enum class CanBusState : std::uint8_t {
  kErrorActive = 0,
  kErrorWarning = 1,  ///< an error counter reached 96
  kErrorPassive = 2,  ///< an error counter reached 128
  kBusOff = 3,        ///< TEC above 255: the controller has left the bus
};

const char* ToString(CanBusState s) noexcept;

/// Counters of a bus endpoint, for telemetry.
struct CanBusCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t error_frames = 0;  ///< error frames received (any class)
  std::uint64_t bus_off_events = 0;
  std::uint64_t restarts = 0;  ///< controller restarted after bus-off
  std::uint64_t tx_timeouts = 0;
  std::uint64_t rx_timeouts = 0;
  std::uint8_t tx_error_count = 0;  ///< last TEC reported by an error frame
  std::uint8_t rx_error_count = 0;  ///< last REC reported by an error frame
};

/// Construction may throw (std::runtime_error naming what failed); Send / Receive / State /
/// Counters are for the real-time thread: noexcept, non-allocating, bounded by the deadline.
class CanBus {
 public:
  virtual ~CanBus() = default;
  /// Queues one frame for transmission, waiting for room until deadline_ns (CLOCK_MONOTONIC).
  /// kBusOff while the controller is bus-off.
  virtual CanStatus Send(const wire::CanFrame& frame, std::int64_t deadline_ns) noexcept = 0;
  /// The next data frame, waiting until deadline_ns (CLOCK_MONOTONIC). Error frames are consumed
  /// here and update State(); kBusOff is returned as soon as one reports bus-off.
  virtual CanStatus Receive(wire::CanFrame& out, std::int64_t deadline_ns) noexcept = 0;
  virtual CanBusState State() const noexcept = 0;
  virtual CanBusCounters Counters() const noexcept = 0;
};

}  // namespace bldc::transport
