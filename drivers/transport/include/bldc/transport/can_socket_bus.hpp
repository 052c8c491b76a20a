#pragma once
/// A Linux SocketCAN raw socket as a CanBus: CAN FD frames when the interface allows them
/// (CAN_RAW_FD_FRAMES, else classic only), a kernel ID filter, error frames for bus-off,
/// controller problems and restarts (decoded into State() and Counters()), kernel rx timestamps
/// (SO_TIMESTAMPNS via recvmsg), non-blocking with poll() to the caller's deadline.

#include <cstdint>
#include <span>
#include <string>

#include "bldc/transport/can_bus.hpp"

namespace bldc::transport {

/// Owns one AF_CAN socket descriptor; closes it in the destructor.
class CanSocket {
 public:
  explicit CanSocket(int fd) noexcept : fd_(fd) {}
  ~CanSocket();
  CanSocket(CanSocket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  CanSocket& operator=(CanSocket&&) = delete;
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;
  int Fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
};

class SocketCanBus final : public CanBus {
 public:
  /// Opens interface (e.g. "can0") and lets through only standard IDs in accept_ids (all IDs
  /// when empty). Throws std::runtime_error: "this kernel has no SocketCAN (AF_CAN)",
  /// "no CAN interface 'can0'", or naming the socket call that failed.
  SocketCanBus(const std::string& interface, std::span<const std::uint32_t> accept_ids);

  CanStatus Send(const wire::CanFrame& frame, std::int64_t deadline_ns) noexcept override;
  CanStatus Receive(wire::CanFrame& out, std::int64_t deadline_ns) noexcept override;
  CanBusState State() const noexcept override { return state_; }
  CanBusCounters Counters() const noexcept override { return counters_; }
  bool FdEnabled() const noexcept { return fd_enabled_; }

 private:
  void ApplyErrorFrame(const wire::CanFrame& f) noexcept;

  CanSocket socket_;
  bool fd_enabled_ = false;
  CanBusState state_ = CanBusState::kErrorActive;
  CanBusCounters counters_{};
};

}  // namespace bldc::transport
