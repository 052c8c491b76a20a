#pragma once
/// RAII AF_UNIX SOCK_SEQPACKET sockets: the local transport between the drive and the emulator
/// (reliable, ordered, message boundaries kept, so one frame is one message).
///
/// Error tiers: set-up (constructors, Connect, Pair) throws std::runtime_error naming the call,
/// the path and strerror; the transfer calls are noexcept, never allocate and return a
/// SocketStatus. Descriptors are non-blocking and close-on-exec; sends use MSG_NOSIGNAL, so a
/// closed peer is kClosed, never SIGPIPE. Deadlines are CLOCK_MONOTONIC [ns]
/// (rt::MonotonicNowNs); waits use ppoll, so they are exact to the scheduler, not to 1 ms.
///
/// Queue depth: Linux sends AF_UNIX SOCK_SEQPACKET through the datagram path, so a receiver
/// holds at most net.unix.max_dgram_qlen (default 10) unread messages; beyond that TrySend
/// returns kWouldBlock. At 10 kHz that is ~1 ms of slack before a stalled reader causes drops.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>

namespace bldc::transport {

enum class SocketStatus : std::uint8_t {
  kOk = 0,
  kWouldBlock = 1,  ///< non-blocking call: nothing to receive / no room to send right now
  kTimeout = 2,     ///< the deadline passed first
  kClosed = 3,      ///< peer closed (EOF), ECONNRESET or EPIPE
  kTruncated = 4,   ///< message longer than the buffer (received size is its real length)
  kError = 5,       ///< any other failure (errno kept in LastErrno())
  kNotOpen = 6,     ///< no descriptor
};

const char* ToString(SocketStatus s) noexcept;

/// One connected endpoint. Movable, not copyable; closes its descriptor in the destructor.
/// One thread at a time per direction (one sender, one receiver).
class SeqpacketSocket {
 public:
  SeqpacketSocket() noexcept = default;
  /// Takes ownership of a connected SOCK_SEQPACKET descriptor (made non-blocking here).
  explicit SeqpacketSocket(int fd) noexcept;
  ~SeqpacketSocket();
  SeqpacketSocket(SeqpacketSocket&& other) noexcept;
  SeqpacketSocket& operator=(SeqpacketSocket&& other) noexcept;
  SeqpacketSocket(const SeqpacketSocket&) = delete;
  SeqpacketSocket& operator=(const SeqpacketSocket&) = delete;

  /// Connects to a listener at path, retrying while the path is missing or refuses (the
  /// server is still starting) until timeout_ns has passed. Throws std::runtime_error with the
  /// path and the last strerror when it gives up, or at once for other errors.
  static SeqpacketSocket Connect(const std::string& path, std::int64_t timeout_ns);

  /// A connected pair (socketpair), for tests and in-process links. Throws on failure.
  static std::pair<SeqpacketSocket, SeqpacketSocket> Pair();

  /// Sends one message, waiting for room until deadline_ns.
  SocketStatus Send(std::span<const std::byte> message, std::int64_t deadline_ns) noexcept;
  /// Sends one message if there is room now; kWouldBlock otherwise (nothing sent).
  SocketStatus TrySend(std::span<const std::byte> message) noexcept;

  /// Receives one message into buffer, waiting until deadline_ns. received_bytes is the
  /// message's length (larger than buffer.size() with kTruncated; the rest is discarded).
  /// Until spin_until_ns (capped at deadline_ns) it busy-polls instead of sleeping: waking a
  /// sleeping CPU costs tens of µs on some machines (VMs), spinning costs a CPU. 0: no spin.
  SocketStatus Receive(std::span<std::byte> buffer, std::size_t& received_bytes,
                       std::int64_t deadline_ns, std::int64_t spin_until_ns = 0) noexcept;
  /// Send, with a descriptor attached (SCM_RIGHTS; the peer gets its own copy, fd stays ours).
  SocketStatus SendWithFd(std::span<const std::byte> message, int fd,
                          std::int64_t deadline_ns) noexcept;
  /// Receive, also taking a descriptor attached to the message (close-on-exec; the caller owns
  /// it) into fd, or -1 if none came. Start-up only: waits without spinning.
  SocketStatus ReceiveWithFd(std::span<std::byte> buffer, std::size_t& received_bytes, int& fd,
                             std::int64_t deadline_ns) noexcept;
  /// Receives one message if one is queued; kWouldBlock otherwise. Messages the peer sent
  /// before closing are delivered before kClosed, even when the close was a reset.
  SocketStatus TryReceive(std::span<std::byte> buffer, std::size_t& received_bytes) noexcept;

  /// Waits until a message is queued (or the peer closed) or deadline_ns: kOk, kTimeout,
  /// kClosed or kError. Does not consume anything.
  SocketStatus WaitReadable(std::int64_t deadline_ns) noexcept;

  bool IsOpen() const noexcept { return fd_ >= 0; }
  int NativeHandle() const noexcept { return fd_; }
  /// errno of the last kError (0 if none).
  int LastErrno() const noexcept { return last_errno_; }
  /// Sets SO_SNDBUF [bytes] (tests use a small one to fill the queue). Returns false on failure.
  bool SetSendBufferBytes(int bytes) noexcept;
  void Close() noexcept;

 private:
  SocketStatus Wait(short events, std::int64_t deadline_ns) noexcept;
  SocketStatus Classify(int err) noexcept;

  int fd_ = -1;
  int last_errno_ = 0;
};

/// A listening socket bound to a filesystem path. The constructor removes a stale socket file
/// left by a dead server (one that refuses connections) but refuses to replace a live server
/// or a file that is not a socket. The destructor closes it and unlinks the path if it is
/// still the socket this object created.
class SeqpacketListener {
 public:
  /// Throws std::runtime_error naming the path and the failing call (path too long, in use by
  /// a live server, not a socket, bind/listen refused).
  explicit SeqpacketListener(std::string path, int backlog = 1);
  ~SeqpacketListener();
  SeqpacketListener(const SeqpacketListener&) = delete;
  SeqpacketListener& operator=(const SeqpacketListener&) = delete;

  /// Accepts one connection, waiting until deadline_ns: kOk (out is the new connection),
  /// kTimeout or kError.
  SocketStatus Accept(SeqpacketSocket& out, std::int64_t deadline_ns) noexcept;
  /// Accepts a pending connection if there is one: kOk or kWouldBlock (or kError).
  SocketStatus TryAccept(SeqpacketSocket& out) noexcept;

  const std::string& Path() const noexcept { return path_; }
  int LastErrno() const noexcept { return last_errno_; }

 private:
  std::string path_;
  int fd_ = -1;
  int last_errno_ = 0;
  unsigned long long inode_ = 0;  // of the socket file we bound, to unlink only our own
  unsigned long long device_ = 0;
};

}  // namespace bldc::transport
