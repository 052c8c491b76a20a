#pragma once
/// Fixed-size latency histogram: how wake-up jitter is measured and reported instead of
/// assumed.

#include <array>
#include <cstdint>

namespace bldc::rt {

/// 0.1 µs bins from 0 to 1 ms, 10 µs bins from 1 ms to 100 ms, one overflow bin; counts and the
/// exact maximum. Storage is inline (std::array, ≈ 160 KB): construct it at start-up, as a
/// member or static, not on a small thread stack; nothing allocates after construction.
/// Not thread-safe: one owner thread calls everything.
class LatencyHistogram {
 public:
  static constexpr std::int64_t kFineBinNs = 100;
  static constexpr std::int64_t kFineLimitNs = 1'000'000;
  static constexpr std::int64_t kCoarseBinNs = 10'000;
  static constexpr std::int64_t kCoarseLimitNs = 100'000'000;
  static constexpr std::size_t kFineBins = static_cast<std::size_t>(kFineLimitNs / kFineBinNs);
  static constexpr std::size_t kCoarseBins =
      static_cast<std::size_t>((kCoarseLimitNs - kFineLimitNs) / kCoarseBinNs);
  static constexpr std::size_t kBins = kFineBins + kCoarseBins + 1;  ///< + overflow bin

  LatencyHistogram() noexcept;

  /// Records one latency [ns]; negative values count as 0. Real-time safe: O(1), noexcept.
  void Add(std::int64_t ns) noexcept;

  /// The p-th percentile [µs], p in [0, 100] (clamped): the upper edge of the bin holding the
  /// sample of rank ceil(p/100 · Count()) (at least 1), capped at MaxUs() so that no percentile
  /// exceeds the maximum; a rank in the overflow bin gives MaxUs(). 0 when empty.
  /// O(number of bins) ≈ 20 k steps: call it to report, not every cycle.
  double PercentileUs(double p) const noexcept;

  /// Exact largest value recorded [µs]; 0 when empty.
  double MaxUs() const noexcept;
  /// Mean of the recorded values [µs]; 0 when empty.
  double MeanUs() const noexcept;
  /// Number of values recorded.
  std::int64_t Count() const noexcept { return count_; }
  /// Number of values ≥ 100 ms (the overflow bin).
  std::int64_t OverflowCount() const noexcept { return counts_[kBins - 1]; }
  /// Forgets everything recorded. O(number of bins), no allocation.
  void Reset() noexcept;

 private:
  std::array<std::int64_t, kBins> counts_{};
  std::int64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  std::int64_t sum_ns_ = 0;
};

}  // namespace bldc::rt
