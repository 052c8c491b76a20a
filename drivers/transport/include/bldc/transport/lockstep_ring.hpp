#pragma once
/// The lockstep hand-off through shared memory: one mailbox per direction (command, sample) in
/// a memfd both processes map, each a single-producer single-consumer queue of kSlots frames
/// (lockstep keeps one in flight; a shutdown may follow a command unanswered). The emulator creates
/// it and offers its descriptor with the Hello (SeqpacketSocket::SendWithFd); the drive accepts
/// with the first Command it sends over the socket (wire kCommandViaRing), and from that Command on
/// every Command and Sample goes through the ring; the socket stays open to carry EOF.
///
/// A post writes the frame, then the sequence (release), then wakes the peer with a futex only
/// if the peer said it sleeps. A wait polls the sequence until spin_until_ns (0: no spin), then
/// sleeps on the futex until deadline_ns. A full mailbox refuses the post.
///
/// Error tiers: Create and Map throw std::runtime_error naming the call and strerror; Post and
/// Wait are noexcept and never allocate. Movable, not copyable; unmaps and closes on destruction.

#include <cstddef>
#include <cstdint>
#include <span>

#include "bldc/transport/unix_seqpacket.hpp"

namespace bldc::transport {

class LockstepRing {
 public:
  /// Largest frame a mailbox holds [bytes].
  static constexpr std::size_t kFrameCapacity = 256;
  /// Frames a mailbox queues.
  static constexpr std::uint32_t kSlots = 4;
  enum class Box : std::uint8_t { kCommand = 0, kSample = 1 };
  /// A side waiting on the ring looks at the socket this often for the peer's EOF [ns]: the
  /// bound on how late a dead peer is seen while the ring is quiet.
  static constexpr std::int64_t kPeerCheckNs = 10'000'000;

  LockstepRing() noexcept = default;
  /// A new, zeroed ring in a memfd (close-on-exec).
  static LockstepRing Create();
  /// Maps the ring behind fd (received from the creator); takes ownership of fd, also on throw.
  static LockstepRing Map(int fd);
  ~LockstepRing();
  LockstepRing(LockstepRing&& other) noexcept;
  LockstepRing& operator=(LockstepRing&& other) noexcept;
  LockstepRing(const LockstepRing&) = delete;
  LockstepRing& operator=(const LockstepRing&) = delete;

  bool IsOpen() const noexcept { return shared_ != nullptr; }
  int Fd() const noexcept { return fd_; }

  /// Zeroes both sequences and this side's view of them (a new connection).
  void Reset() noexcept;
  /// Queues frame in box: false (nothing posted) if it is longer than kFrameCapacity or kSlots
  /// frames wait untaken.
  bool Post(Box box, std::span<const std::byte> frame) noexcept;
  /// Takes the oldest untaken frame of box, waiting for one until deadline_ns: kOk (copied into
  /// buffer, received_bytes its length; kTruncated if longer than buffer: dropped) or kTimeout.
  SocketStatus Wait(Box box, std::span<std::byte> buffer, std::size_t& received_bytes,
                    std::int64_t deadline_ns, std::int64_t spin_until_ns) noexcept;

 private:
  struct Shared;
  LockstepRing(int fd, Shared* shared) noexcept : fd_(fd), shared_(shared) {}
  void Release() noexcept;

  int fd_ = -1;
  Shared* shared_ = nullptr;
  std::uint32_t taken_[2] = {0, 0};  // frames taken, per box (the receiver's count)
};

}  // namespace bldc::transport
