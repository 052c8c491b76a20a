#include "bldc/transport/can_socket_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace bldc::transport {

using wire::CanFrame;
using wire::IsValidFdLength;
using wire::kCanClassicMaxBytes;
using wire::kCanFdMaxBytes;
namespace {

std::int64_t MonotonicNowNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// Waits (ppoll: a real-time Read's deadline is a fraction of a millisecond, poll's unit) until
/// fd has `events` or deadline_ns passes. False at the deadline, at once when it has passed;
/// true when ready or interrupted (the caller tries again).
bool WaitFor(int fd, short events, std::int64_t deadline_ns) noexcept {
  const std::int64_t left_ns = deadline_ns - MonotonicNowNs();
  if (left_ns <= 0) return false;
  pollfd p{fd, events, 0};
  const timespec ts{static_cast<time_t>(left_ns / 1'000'000'000),
                    static_cast<long>(left_ns % 1'000'000'000)};
  return ::ppoll(&p, 1, &ts, nullptr) != 0;
}

[[noreturn]] void ThrowErrno(const std::string& what, int err) {
  throw std::runtime_error(what + ": " + std::generic_category().message(err));
}

}  // namespace

CanSocket::~CanSocket() {
  if (fd_ >= 0) ::close(fd_);
}

SocketCanBus::SocketCanBus(const std::string& interface, std::span<const std::uint32_t> accept_ids)
    : socket_(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW)) {
  const int fd = socket_.Fd();
  if (fd < 0) {
    const int err = errno;
    if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
      throw std::runtime_error("this kernel has no SocketCAN (AF_CAN): socket(PF_CAN) failed: " +
                               std::generic_category().message(err) +
                               " (load the can and can_raw modules)");
    }
    ThrowErrno("socket(PF_CAN, SOCK_RAW, CAN_RAW)", err);
  }
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    throw std::runtime_error("no CAN interface '" + interface + "' (bad interface name)");
  }
  const unsigned index = ::if_nametoindex(interface.c_str());
  if (index == 0) throw std::runtime_error("no CAN interface '" + interface + "'");

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface.c_str(), interface.size() + 1);
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) != 0)
    ThrowErrno("SIOCGIFFLAGS on '" + interface + "'", errno);
  if ((ifr.ifr_flags & IFF_UP) == 0) {
    throw std::runtime_error("CAN interface '" + interface +
                             "' is down (bring it up: "
                             "ip link set " +
                             interface +
                             " up type can bitrate 1000000 dbitrate 5000000 fd on restart-ms "
                             "100; see scripts/can-up)");
  }
  if (::ioctl(fd, SIOCGIFMTU, &ifr) != 0) ThrowErrno("SIOCGIFMTU on '" + interface + "'", errno);
  const bool fd_mtu = ifr.ifr_mtu == static_cast<int>(CANFD_MTU);

  // FD frames when the interface carries them (MTU 72); classic only otherwise.
  const int enable = 1;
  fd_enabled_ =
      fd_mtu && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &enable, sizeof(enable)) == 0;

  std::vector<can_filter> filters;
  filters.reserve(accept_ids.size());
  for (const std::uint32_t id : accept_ids) {
    filters.push_back(can_filter{id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
  }
  if (!filters.empty() &&
      ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                   static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
    ThrowErrno("setsockopt(CAN_RAW_FILTER) on '" + interface + "'", errno);
  }
  const can_err_mask_t err_mask =
      CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED | CAN_ERR_TX_TIMEOUT | CAN_ERR_PROT;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) != 0) {
    ThrowErrno("setsockopt(CAN_RAW_ERR_FILTER) on '" + interface + "'", errno);
  }
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &enable, sizeof(enable)) != 0) {
    ThrowErrno("setsockopt(SO_TIMESTAMPNS) on '" + interface + "'", errno);
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    ThrowErrno("bind to CAN interface '" + interface + "'", errno);
  }
}

CanStatus SocketCanBus::Send(const CanFrame& frame, std::int64_t deadline_ns) noexcept {
  if (state_ == CanBusState::kBusOff) return CanStatus::kBusOff;
  if (!IsValidFdLength(frame.len) || (!frame.fd && frame.len > kCanClassicMaxBytes) ||
      (frame.fd && !fd_enabled_)) {
    return CanStatus::kInvalidFrame;
  }
  canfd_frame raw{};
  raw.can_id =
      frame.extended ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  raw.len = frame.len;
  raw.flags = static_cast<std::uint8_t>(frame.fd && frame.brs ? CANFD_BRS : 0);
  std::memcpy(raw.data, frame.data.data(), frame.len);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;
  for (;;) {
    const ssize_t n = ::send(socket_.Fd(), &raw, size, 0);
    if (n == static_cast<ssize_t>(size)) {
      ++counters_.tx_frames;
      return CanStatus::kOk;
    }
    const int err = n < 0 ? errno : EIO;
    if (err == ENETDOWN || err == ENODEV || err == ENXIO) return CanStatus::kNoInterface;
    if (err != EAGAIN && err != EWOULDBLOCK && err != ENOBUFS && err != EINTR) {
      return CanStatus::kIoError;
    }
    if (!WaitFor(socket_.Fd(), POLLOUT, deadline_ns)) {
      ++counters_.tx_timeouts;
      return CanStatus::kTimeout;
    }
  }
}

void SocketCanBus::ApplyErrorFrame(const CanFrame& f) noexcept {
  ++counters_.error_frames;
  if (f.len >= 8) {
    counters_.tx_error_count = f.data[6];
    counters_.rx_error_count = f.data[7];
  }
  if ((f.id & CAN_ERR_BUSOFF) != 0) {
    if (state_ != CanBusState::kBusOff) ++counters_.bus_off_events;
    state_ = CanBusState::kBusOff;
    return;
  }
  if ((f.id & CAN_ERR_RESTARTED) != 0) {
    ++counters_.restarts;
    state_ = CanBusState::kErrorActive;
  }
  if ((f.id & CAN_ERR_CRTL) != 0 && f.len >= 2) {
    const std::uint8_t c = f.data[1];
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      state_ = CanBusState::kErrorPassive;
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      state_ = CanBusState::kErrorWarning;
    } else if ((c & CAN_ERR_CRTL_ACTIVE) != 0) {
      state_ = CanBusState::kErrorActive;
    }
  }
}

CanStatus SocketCanBus::Receive(CanFrame& out, std::int64_t deadline_ns) noexcept {
  for (;;) {
    canfd_frame raw{};
    iovec iov{&raw, sizeof(raw)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(socket_.Fd(), &msg, 0);
    if (n < 0) {
      const int err = errno;
      if (err == ENETDOWN || err == ENODEV || err == ENXIO) return CanStatus::kNoInterface;
      if (err != EAGAIN && err != EWOULDBLOCK && err != EINTR) return CanStatus::kIoError;
      if (!WaitFor(socket_.Fd(), POLLIN, deadline_ns)) {
        ++counters_.rx_timeouts;
        return state_ == CanBusState::kBusOff ? CanStatus::kBusOff : CanStatus::kTimeout;
      }
      continue;
    }
    if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
      return CanStatus::kIoError;
    }
    CanFrame f{};
    f.fd = n == static_cast<ssize_t>(CANFD_MTU);
    f.brs = f.fd && (raw.flags & CANFD_BRS) != 0;
    f.extended = (raw.can_id & CAN_EFF_FLAG) != 0;
    f.error_frame = (raw.can_id & CAN_ERR_FLAG) != 0;
    f.id = f.error_frame ? (raw.can_id & CAN_ERR_MASK)
                         : (raw.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK));
    f.len = raw.len > kCanFdMaxBytes ? kCanFdMaxBytes : raw.len;
    std::memcpy(f.data.data(), raw.data, f.len);
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        f.rx_timestamp_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      }
    }
    if (f.error_frame) {
      ApplyErrorFrame(f);
      if (state_ == CanBusState::kBusOff) return CanStatus::kBusOff;
      continue;
    }
    if (state_ == CanBusState::kBusOff) state_ = CanBusState::kErrorActive;  // frames flow again
    ++counters_.rx_frames;
    out = f;
    return CanStatus::kOk;
  }
}

}  // namespace bldc::transport
