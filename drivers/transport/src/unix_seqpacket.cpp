#include "bldc/transport/unix_seqpacket.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>

#include "bldc/rt/clock.hpp"

namespace bldc::transport {
namespace {

std::string ErrnoText(int err) { return std::generic_category().message(err); }

[[noreturn]] void ThrowErrno(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(what + " " + path + ": " + ErrnoText(err));
}

sockaddr_un AddressOf(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    throw std::runtime_error("unix socket path must be 1.." +
                             std::to_string(sizeof(addr.sun_path) - 1) + " characters, got '" +
                             path + "' (" + std::to_string(path.size()) + ")");
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

int NewSocket(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd < 0) ThrowErrno("socket(AF_UNIX, SOCK_SEQPACKET) for", path, errno);
  return fd;
}

/// connect() once: 0 on success, else errno. Closes fd on failure.
int TryConnect(int fd, const sockaddr_un& addr) noexcept {
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0) return 0;
  const int err = errno;
  ::close(fd);
  return err;
}

void SetNonBlocking(int fd) noexcept {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

/// Waits for events on fd until deadline_ns (EINTR resumed with the remaining time).
/// Returns 1 when ready, 0 on timeout, -errno on failure.
int PollUntil(int fd, short events, std::int64_t deadline_ns) noexcept {
  pollfd p{fd, events, 0};
  for (;;) {
    const std::int64_t left_ns = deadline_ns - rt::MonotonicNowNs();
    timespec ts{};
    if (left_ns > 0) {
      ts.tv_sec = static_cast<time_t>(left_ns / rt::kNsPerS);
      ts.tv_nsec = static_cast<long>(left_ns % rt::kNsPerS);
    }
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return 1;
    if (r == 0) return 0;
    if (errno != EINTR) return -errno;
  }
}

}  // namespace

const char* ToString(SocketStatus s) noexcept {
  switch (s) {
    case SocketStatus::kOk:
      return "kOk";
    case SocketStatus::kWouldBlock:
      return "kWouldBlock";
    case SocketStatus::kTimeout:
      return "kTimeout";
    case SocketStatus::kClosed:
      return "kClosed";
    case SocketStatus::kTruncated:
      return "kTruncated";
    case SocketStatus::kError:
      return "kError";
    case SocketStatus::kNotOpen:
      return "kNotOpen";
  }
  return "unknown SocketStatus";
}

// ---------------------------------------------------------------------------------------------
// SeqpacketSocket

SeqpacketSocket::SeqpacketSocket(int fd) noexcept : fd_(fd) {
  if (fd_ >= 0) SetNonBlocking(fd_);
}

SeqpacketSocket::~SeqpacketSocket() { Close(); }

SeqpacketSocket::SeqpacketSocket(SeqpacketSocket&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), last_errno_(other.last_errno_) {}

SeqpacketSocket& SeqpacketSocket::operator=(SeqpacketSocket&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = std::exchange(other.fd_, -1);
    last_errno_ = other.last_errno_;
  }
  return *this;
}

void SeqpacketSocket::Close() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

SeqpacketSocket SeqpacketSocket::Connect(const std::string& path, std::int64_t timeout_ns) {
  const sockaddr_un addr = AddressOf(path);
  const std::int64_t give_up_ns = rt::MonotonicNowNs() + timeout_ns;
  for (;;) {
    const int fd = NewSocket(path);
    const int err = TryConnect(fd, addr);
    if (err == 0) return SeqpacketSocket(fd);
    const bool server_not_ready = err == ENOENT || err == ECONNREFUSED || err == EAGAIN;
    if (!server_not_ready) ThrowErrno("connect to", path, err);
    if (rt::MonotonicNowNs() >= give_up_ns) {
      throw std::runtime_error("connect to " + path + ": no server after " +
                               std::to_string(static_cast<double>(timeout_ns) / 1e9) +
                               " s (last error: " + ErrnoText(err) + ")");
    }
    const timespec pause{0, 2'000'000};  // 2 ms between attempts
    ::nanosleep(&pause, nullptr);
  }
}

std::pair<SeqpacketSocket, SeqpacketSocket> SeqpacketSocket::Pair() {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0) {
    ThrowErrno("socketpair(AF_UNIX, SOCK_SEQPACKET)", "", errno);
  }
  return {SeqpacketSocket(fds[0]), SeqpacketSocket(fds[1])};
}

bool SeqpacketSocket::SetSendBufferBytes(int bytes) noexcept {
  if (fd_ < 0) return false;
  return ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof(bytes)) == 0;
}

SocketStatus SeqpacketSocket::Classify(int err) noexcept {
  switch (err) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
      return SocketStatus::kWouldBlock;
    case EPIPE:
    case ECONNRESET:
    case ENOTCONN:
      return SocketStatus::kClosed;
    default:
      last_errno_ = err;
      return SocketStatus::kError;
  }
}

SocketStatus SeqpacketSocket::Wait(short events, std::int64_t deadline_ns) noexcept {
  if (fd_ < 0) return SocketStatus::kNotOpen;
  const int r = PollUntil(fd_, events, deadline_ns);
  if (r > 0) return SocketStatus::kOk;
  if (r == 0) return SocketStatus::kTimeout;
  last_errno_ = -r;
  return SocketStatus::kError;
}

SocketStatus SeqpacketSocket::WaitReadable(std::int64_t deadline_ns) noexcept {
  return Wait(POLLIN, deadline_ns);
}

SocketStatus SeqpacketSocket::TrySend(std::span<const std::byte> message) noexcept {
  if (fd_ < 0) return SocketStatus::kNotOpen;
  for (;;) {
    const ssize_t n = ::send(fd_, message.data(), message.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n >= 0) {
      if (static_cast<std::size_t>(n) == message.size()) return SocketStatus::kOk;
      last_errno_ = EMSGSIZE;  // SOCK_SEQPACKET sends whole messages or nothing
      return SocketStatus::kError;
    }
    if (errno != EINTR) return Classify(errno);
  }
}

SocketStatus SeqpacketSocket::Send(std::span<const std::byte> message,
                                   std::int64_t deadline_ns) noexcept {
  for (;;) {
    const SocketStatus s = TrySend(message);
    if (s != SocketStatus::kWouldBlock) return s;
    const SocketStatus w = Wait(POLLOUT, deadline_ns);
    if (w != SocketStatus::kOk) return w;
  }
}

SocketStatus SeqpacketSocket::SendWithFd(std::span<const std::byte> message, int fd,
                                         std::int64_t deadline_ns) noexcept {
  if (fd_ < 0) return SocketStatus::kNotOpen;
  for (;;) {
    iovec iov{const_cast<std::byte*>(message.data()), message.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &fd, sizeof(int));
    const ssize_t n = ::sendmsg(fd_, &msg, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n >= 0) {
      if (static_cast<std::size_t>(n) == message.size()) return SocketStatus::kOk;
      last_errno_ = EMSGSIZE;
      return SocketStatus::kError;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return Classify(errno);
    const SocketStatus w = Wait(POLLOUT, deadline_ns);
    if (w != SocketStatus::kOk) return w;
  }
}

SocketStatus SeqpacketSocket::ReceiveWithFd(std::span<std::byte> buffer,
                                            std::size_t& received_bytes, int& fd,
                                            std::int64_t deadline_ns) noexcept {
  received_bytes = 0;
  fd = -1;
  if (fd_ < 0) return SocketStatus::kNotOpen;
  for (;;) {
    iovec iov{buffer.data(), buffer.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC | MSG_CMSG_CLOEXEC);
    if (n > 0) {
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_RIGHTS &&
            c->cmsg_len == CMSG_LEN(sizeof(int))) {
          std::memcpy(&fd, CMSG_DATA(c), sizeof(int));
        }
      }
      received_bytes = static_cast<std::size_t>(n);
      return received_bytes > buffer.size() ? SocketStatus::kTruncated : SocketStatus::kOk;
    }
    if (n == 0) return SocketStatus::kClosed;
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return Classify(errno);
    const SocketStatus w = Wait(POLLIN, deadline_ns);
    if (w != SocketStatus::kOk) return w;
  }
}

SocketStatus SeqpacketSocket::TryReceive(std::span<std::byte> buffer,
                                         std::size_t& received_bytes) noexcept {
  received_bytes = 0;
  if (fd_ < 0) return SocketStatus::kNotOpen;
  bool reset_reported = false;
  for (;;) {
    // MSG_TRUNC: the return value is the message's real length (Linux ≥ 3.4 for AF_UNIX).
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n > 0) {
      received_bytes = static_cast<std::size_t>(n);
      return received_bytes > buffer.size() ? SocketStatus::kTruncated : SocketStatus::kOk;
    }
    if (n == 0) return SocketStatus::kClosed;  // EOF: we never send empty messages
    // A peer that closes with unread data of its own makes the kernel report ECONNRESET once,
    // ahead of the messages it sent before closing (unix_release_sock): read on, so those
    // (a shutdown command, a last sample) still arrive; kClosed comes with the EOF after them.
    // The kernel clears the error as it reports it, so one more read is enough (bounded).
    if (errno == ECONNRESET && !reset_reported) {
      reset_reported = true;
      continue;
    }
    if (errno != EINTR) return Classify(errno);
  }
}

SocketStatus SeqpacketSocket::Receive(std::span<std::byte> buffer, std::size_t& received_bytes,
                                      std::int64_t deadline_ns,
                                      std::int64_t spin_until_ns) noexcept {
  const std::int64_t spin_end_ns = std::min(spin_until_ns, deadline_ns);
  while (spin_end_ns > 0 && rt::MonotonicNowNs() < spin_end_ns) {
    const SocketStatus s = TryReceive(buffer, received_bytes);
    if (s != SocketStatus::kWouldBlock) return s;
  }
  for (;;) {
    const SocketStatus s = TryReceive(buffer, received_bytes);
    if (s != SocketStatus::kWouldBlock) return s;
    const SocketStatus w = Wait(POLLIN, deadline_ns);
    if (w != SocketStatus::kOk) return w;
  }
}

// ---------------------------------------------------------------------------------------------
// SeqpacketListener

SeqpacketListener::SeqpacketListener(std::string path, int backlog) : path_(std::move(path)) {
  const sockaddr_un addr = AddressOf(path_);
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      throw std::runtime_error("socket path " + path_ +
                               " exists and is not a socket: refusing to replace it");
    }
    const int probe = NewSocket(path_);
    const int err = TryConnect(probe, addr);
    if (err == 0) {
      ::close(probe);
      throw std::runtime_error("socket path " + path_ +
                               " is in use by a running server (is another bldc-plant up?)");
    }
    if (err != ECONNREFUSED) ThrowErrno("probing existing socket", path_, err);
    if (::unlink(path_.c_str()) != 0 && errno != ENOENT) {
      ThrowErrno("removing stale socket", path_, errno);
    }
  }
  fd_ = NewSocket(path_);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    ThrowErrno("bind", path_, err);
  }
  if (::listen(fd_, backlog) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    ::unlink(path_.c_str());
    ThrowErrno("listen on", path_, err);
  }
  SetNonBlocking(fd_);
  if (::stat(path_.c_str(), &st) == 0) {
    inode_ = static_cast<unsigned long long>(st.st_ino);
    device_ = static_cast<unsigned long long>(st.st_dev);
  }
}

SeqpacketListener::~SeqpacketListener() {
  if (fd_ >= 0) ::close(fd_);
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) &&
      static_cast<unsigned long long>(st.st_ino) == inode_ &&
      static_cast<unsigned long long>(st.st_dev) == device_) {
    ::unlink(path_.c_str());
  }
}

SocketStatus SeqpacketListener::TryAccept(SeqpacketSocket& out) noexcept {
  for (;;) {
    const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd >= 0) {
      out = SeqpacketSocket(fd);
      return SocketStatus::kOk;
    }
    const int err = errno;
    if (err == EINTR) continue;
    // A connection that was reset while queued is not an error of the listener: try again.
    if (err == ECONNABORTED) continue;
    if (err == EAGAIN || err == EWOULDBLOCK) return SocketStatus::kWouldBlock;
    last_errno_ = err;
    return SocketStatus::kError;
  }
}

SocketStatus SeqpacketListener::Accept(SeqpacketSocket& out, std::int64_t deadline_ns) noexcept {
  for (;;) {
    const SocketStatus s = TryAccept(out);
    if (s != SocketStatus::kWouldBlock) return s;
    const int r = PollUntil(fd_, POLLIN, deadline_ns);
    if (r == 0) return SocketStatus::kTimeout;
    if (r < 0) {
      last_errno_ = -r;
      return SocketStatus::kError;
    }
  }
}

}  // namespace bldc::transport
