#pragma once
/// Bounded lock-free single-producer single-consumer ring: how telemetry leaves the real-time
/// thread without allocating, locking or blocking.

#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

#include "bldc/rt/cache_line.hpp"

namespace bldc::rt {

/// Ring of kCapacity slots stored inline (no heap). Exactly one thread calls TryPush and exactly
/// one (other) thread calls TryPop; both are wait-free, noexcept and never allocate.
/// Head and tail indices are free-running counters on separate cache lines, published with
/// release and observed with acquire; each side caches the other's index so that the common
/// case touches only its own cache line. All kCapacity slots are usable.
template <typename T, std::size_t kCapacity>
class SpscQueue {
  static_assert(kCapacity >= 2 && (kCapacity & (kCapacity - 1)) == 0,
                "SpscQueue capacity must be a power of two (>= 2)");
  static_assert(std::is_trivially_copyable_v<T>,
                "SpscQueue elements must be trivially copyable (copied without constructors)");
  static_assert(std::is_default_constructible_v<T>, "SpscQueue storage default-constructs T");

 public:
  SpscQueue() noexcept = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer thread. Copies v into the ring; returns false (and leaves the ring unchanged)
  /// when it is full: the caller counts the drop. Never blocks.
  bool TryPush(const T& v) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ == kCapacity) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ == kCapacity) return false;
    }
    slots_[tail & kMask] = v;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer thread. Moves the oldest element into out; returns false (out untouched) when
  /// the ring is empty. Never blocks.
  bool TryPop(T& out) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    out = slots_[head & kMask];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Any thread. Number of queued elements, in [0, Capacity()]; already stale when it returns
  /// if the other side is active (exact when both sides are idle).
  std::size_t SizeApprox() const noexcept {
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    const std::size_t size = tail - head;  // head read first, so tail >= head
    return size > kCapacity ? kCapacity : size;
  }

  /// Number of slots, all usable.
  static constexpr std::size_t Capacity() noexcept { return kCapacity; }

 private:
  static constexpr std::size_t kMask = kCapacity - 1;

  // Consumer-owned line: its index (read by the producer) and its copy of the producer's.
  alignas(kCacheLineBytes) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_ = 0;
  // Producer-owned line.
  alignas(kCacheLineBytes) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_ = 0;
  alignas(kCacheLineBytes) std::array<T, kCapacity> slots_{};
};

}  // namespace bldc::rt
