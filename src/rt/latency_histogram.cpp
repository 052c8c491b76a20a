#include "bldc/rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace bldc::rt {
namespace {

// Divided (not multiplied by 1e-3) so that whole-ns values give correctly rounded µs.
double NsToUs(std::int64_t ns) noexcept { return static_cast<double>(ns) / 1000.0; }

}  // namespace

LatencyHistogram::LatencyHistogram() noexcept = default;

void LatencyHistogram::Add(std::int64_t ns) noexcept {
  ns = std::max<std::int64_t>(ns, 0);
  std::size_t bin = kBins - 1;
  if (ns < kFineLimitNs) {
    bin = static_cast<std::size_t>(ns / kFineBinNs);
  } else if (ns < kCoarseLimitNs) {
    bin = kFineBins + static_cast<std::size_t>((ns - kFineLimitNs) / kCoarseBinNs);
  }
  ++counts_[bin];
  ++count_;
  sum_ns_ += ns;
  max_ns_ = std::max(max_ns_, ns);
}

double LatencyHistogram::PercentileUs(double p) const noexcept {
  if (count_ == 0) return 0.0;
  p = std::clamp(p, 0.0, 100.0);
  const double count = static_cast<double>(count_);
  const auto rank =
      std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(p / 100.0 * count)));
  std::int64_t cumulative = 0;
  for (std::size_t bin = 0; bin + 1 < kBins; ++bin) {
    cumulative += counts_[bin];
    if (cumulative < rank) continue;
    const std::int64_t index = static_cast<std::int64_t>(bin);
    const std::int64_t upper_ns =
        bin < kFineBins
            ? (index + 1) * kFineBinNs
            : kFineLimitNs + (index + 1 - static_cast<std::int64_t>(kFineBins)) * kCoarseBinNs;
    return NsToUs(std::min(upper_ns, max_ns_));
  }
  return MaxUs();  // the rank is in the overflow bin
}

double LatencyHistogram::MaxUs() const noexcept { return NsToUs(max_ns_); }

double LatencyHistogram::MeanUs() const noexcept {
  if (count_ == 0) return 0.0;
  return static_cast<double>(sum_ns_) / static_cast<double>(count_) / 1000.0;
}

void LatencyHistogram::Reset() noexcept {
  counts_.fill(0);
  count_ = 0;
  max_ns_ = 0;
  sum_ns_ = 0;
}

}  // namespace bldc::rt
