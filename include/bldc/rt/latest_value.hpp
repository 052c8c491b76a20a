#pragma once
/// Latest-value mailbox: how commands and set-points enter the real-time thread. The reader
/// never waits for the writer and never sees a half-written value.

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

#include "bldc/rt/cache_line.hpp"

namespace bldc::rt {

/// Wait-free triple buffer for one writer thread and one reader thread. The writer fills its
/// private back buffer and swaps it with the shared middle one; the reader, when the middle one
/// is fresh, swaps it with its private front buffer. Both swaps go through one atomic index
/// word (acq_rel exchange) that also carries a "fresh" bit, so no buffer is ever accessed by
/// two threads at once (TSan-clean, no torn values). Values written between two reads are
/// overwritten: only the latest is delivered. No allocation, no lock, noexcept.
template <typename T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>,
                "LatestValue holds trivially copyable values (copied on the real-time path)");
  static_assert(std::is_default_constructible_v<T>, "LatestValue default-constructs T");

 public:
  LatestValue() noexcept = default;
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;

  /// Writer thread only. Publishes v, replacing any value the reader has not taken yet.
  void Write(const T& v) noexcept {
    buffers_[write_index_].value = v;
    const std::uint32_t previous =
        middle_.exchange(write_index_ | kFreshBit, std::memory_order_acq_rel);
    write_index_ = previous & kIndexMask;
  }

  /// Reader thread only. If a value was written since the last successful read, copies the
  /// latest one into out and returns true; otherwise returns false and leaves out untouched.
  bool TryRead(T& out) noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFreshBit) == 0) return false;
    const std::uint32_t previous = middle_.exchange(read_index_, std::memory_order_acq_rel);
    read_index_ = previous & kIndexMask;
    out = buffers_[read_index_].value;
    return true;
  }

 private:
  static constexpr std::uint32_t kFreshBit = 4;
  static constexpr std::uint32_t kIndexMask = 3;

  struct alignas(kCacheLineBytes) Slot {
    T value{};
  };

  std::array<Slot, 3> buffers_{};
  alignas(kCacheLineBytes) std::atomic<std::uint32_t> middle_{1};  // index | kFreshBit
  alignas(kCacheLineBytes) std::uint32_t write_index_ = 0;         // writer-owned
  alignas(kCacheLineBytes) std::uint32_t read_index_ = 2;          // reader-owned
};

}  // namespace bldc::rt
