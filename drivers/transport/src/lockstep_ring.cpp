#include "bldc/transport/lockstep_ring.hpp"

#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <time.h>  // NOLINT(modernize-deprecated-headers): POSIX timespec
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>

#include "bldc/rt/clock.hpp"

namespace bldc::transport {

struct LockstepRing::Shared {
  struct Slot {
    std::uint32_t bytes = 0;
    std::byte frame[kFrameCapacity]{};
  };
  struct alignas(64) Mailbox {
    std::atomic<std::uint32_t> sequence{0};           // frames posted
    std::atomic<std::uint32_t> sleeping{0};           // the receiver is (about to be) in futex wait
    alignas(64) std::atomic<std::uint32_t> taken{0};  // frames taken by the receiver
    alignas(64) Slot slots[kSlots]{};
  };
  Mailbox box[2];
};

namespace {

static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

[[noreturn]] void Throw(const char* call, int err) {
  throw std::runtime_error(std::string("lockstep ring: ") + call +
                           " failed: " + std::generic_category().message(err));
}

// Polls between reads of the sequence while spinning.
constexpr int kPollsPerClockRead = 64;

}  // namespace

LockstepRing LockstepRing::Create() {
  const int fd = static_cast<int>(::syscall(SYS_memfd_create, "bldc-lockstep", MFD_CLOEXEC));
  if (fd < 0) Throw("memfd_create", errno);
  if (::ftruncate(fd, static_cast<off_t>(sizeof(Shared))) != 0) {
    const int err = errno;
    ::close(fd);
    Throw("ftruncate", err);
  }
  LockstepRing ring = Map(fd);
  new (ring.shared_) Shared();
  return ring;
}

LockstepRing LockstepRing::Map(int fd) {
  void* p = ::mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED) {
    const int err = errno;
    ::close(fd);
    Throw("mmap", err);
  }
  return LockstepRing(fd, static_cast<Shared*>(p));
}

LockstepRing::~LockstepRing() { Release(); }

LockstepRing::LockstepRing(LockstepRing&& other) noexcept
    : fd_(other.fd_), shared_(other.shared_), taken_{other.taken_[0], other.taken_[1]} {
  other.fd_ = -1;
  other.shared_ = nullptr;
}

LockstepRing& LockstepRing::operator=(LockstepRing&& other) noexcept {
  if (this != &other) {
    Release();
    fd_ = other.fd_;
    shared_ = other.shared_;
    taken_[0] = other.taken_[0];
    taken_[1] = other.taken_[1];
    other.fd_ = -1;
    other.shared_ = nullptr;
  }
  return *this;
}

void LockstepRing::Release() noexcept {
  if (shared_ != nullptr) ::munmap(shared_, sizeof(Shared));
  if (fd_ >= 0) ::close(fd_);
  shared_ = nullptr;
  fd_ = -1;
}

void LockstepRing::Reset() noexcept {
  if (shared_ == nullptr) return;
  for (Shared::Mailbox& b : shared_->box) {
    b.sequence.store(0);
    b.sleeping.store(0);
    b.taken.store(0);
  }
  taken_[0] = taken_[1] = 0;
}

bool LockstepRing::Post(Box box, std::span<const std::byte> frame) noexcept {
  if (shared_ == nullptr || frame.size() > kFrameCapacity) return false;
  Shared::Mailbox& b = shared_->box[static_cast<int>(box)];
  const std::uint32_t seq = b.sequence.load(std::memory_order_relaxed);       // this side's own
  if (seq - b.taken.load(std::memory_order_acquire) >= kSlots) return false;  // full
  Shared::Slot& slot = b.slots[seq % kSlots];
  std::memcpy(slot.frame, frame.data(), frame.size());
  slot.bytes = static_cast<std::uint32_t>(frame.size());
  // seq_cst store, then load: with the receiver's seq_cst store of `sleeping` and load of the
  // sequence, one of the two sees the other's store, so no wake-up is lost.
  b.sequence.store(seq + 1);
  if (b.sleeping.load() != 0) {
    ::syscall(SYS_futex, &b.sequence, FUTEX_WAKE, 1, nullptr, nullptr, 0);
  }
  return true;
}

SocketStatus LockstepRing::Wait(Box box, std::span<std::byte> buffer, std::size_t& received_bytes,
                                std::int64_t deadline_ns, std::int64_t spin_until_ns) noexcept {
  received_bytes = 0;
  if (shared_ == nullptr) return SocketStatus::kNotOpen;
  Shared::Mailbox& b = shared_->box[static_cast<int>(box)];
  std::uint32_t& taken = taken_[static_cast<int>(box)];
  const auto take = [&] {
    const Shared::Slot& slot = b.slots[taken % kSlots];
    const std::size_t n = std::min<std::size_t>(slot.bytes, kFrameCapacity);
    received_bytes = n;
    const bool fits = n <= buffer.size();
    if (fits) std::memcpy(buffer.data(), slot.frame, n);
    b.taken.store(++taken, std::memory_order_release);
    return fits ? SocketStatus::kOk : SocketStatus::kTruncated;
  };
  const std::int64_t spin_end_ns = std::min(spin_until_ns, deadline_ns);
  do {
    for (int k = 0; k < kPollsPerClockRead; ++k) {
      if (b.sequence.load(std::memory_order_acquire) != taken) return take();
    }
  } while (spin_end_ns > 0 && rt::MonotonicNowNs() < spin_end_ns);
  for (;;) {
    b.sleeping.store(1);
    const std::uint32_t seq = b.sequence.load();
    if (seq != taken) {
      b.sleeping.store(0);
      return take();
    }
    const std::int64_t left_ns = deadline_ns - rt::MonotonicNowNs();
    if (left_ns <= 0) {
      b.sleeping.store(0);
      return SocketStatus::kTimeout;
    }
    const timespec rel{static_cast<time_t>(left_ns / rt::kNsPerS),
                       static_cast<long>(left_ns % rt::kNsPerS)};
    ::syscall(SYS_futex, &b.sequence, FUTEX_WAIT, seq, &rel, nullptr, 0);
    b.sleeping.store(0);
  }
}

}  // namespace bldc::transport
