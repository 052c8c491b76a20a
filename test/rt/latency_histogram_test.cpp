#include "bldc/rt/latency_histogram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

namespace bldc::rt {
namespace {

// The histogram is ~160 KB: tests keep it on the heap, as the drive keeps it in a member.
std::unique_ptr<LatencyHistogram> MakeHistogram() { return std::make_unique<LatencyHistogram>(); }

TEST(LatencyHistogram, ReportsZeroForEveryStatisticWhenEmpty) {
  const auto histogram = MakeHistogram();
  EXPECT_EQ(histogram->Count(), 0);
  EXPECT_EQ(histogram->PercentileUs(50.0), 0.0);
  EXPECT_EQ(histogram->PercentileUs(100.0), 0.0);
  EXPECT_EQ(histogram->MaxUs(), 0.0);
  EXPECT_EQ(histogram->MeanUs(), 0.0);
}

TEST(LatencyHistogram, ReportsAConstantLatencyAtEveryPercentile) {
  const auto histogram = MakeHistogram();
  for (int i = 0; i < 1000; ++i) histogram->Add(12'340);  // 12.34 µs
  EXPECT_EQ(histogram->Count(), 1000);
  for (const double p : {0.0, 1.0, 50.0, 99.0, 99.9, 100.0}) {
    // Upper edge of the 0.1 µs bin [12.3, 12.4) is 12.4, capped at the exact maximum 12.34.
    EXPECT_DOUBLE_EQ(histogram->PercentileUs(p), 12.34) << "p = " << p;
  }
  EXPECT_DOUBLE_EQ(histogram->MaxUs(), 12.34);
  EXPECT_DOUBLE_EQ(histogram->MeanUs(), 12.34);
}

TEST(LatencyHistogram, GivesTheUpperBinEdgeOfTheRankForUniformData) {
  const auto histogram = MakeHistogram();
  for (std::int64_t us = 1; us <= 100; ++us) histogram->Add(us * 1000 + 50);  // 1.05 .. 100.05 µs
  EXPECT_EQ(histogram->Count(), 100);
  EXPECT_NEAR(histogram->PercentileUs(50.0), 50.1, 1e-9);  // rank 50: 50.05 µs, bin [50.0, 50.1)
  EXPECT_NEAR(histogram->PercentileUs(99.0), 99.1, 1e-9);
  EXPECT_NEAR(histogram->PercentileUs(1.0), 1.1, 1e-9);
  EXPECT_NEAR(histogram->PercentileUs(0.0), 1.1, 1e-9);       // rank at least 1
  EXPECT_NEAR(histogram->PercentileUs(100.0), 100.05, 1e-9);  // capped at the maximum
  EXPECT_NEAR(histogram->MaxUs(), 100.05, 1e-9);
  EXPECT_NEAR(histogram->MeanUs(), 50.55, 1e-9);
}

TEST(LatencyHistogram, MatchesTheExactPercentilesOfSeededRandomDataWithinOneBin) {
  const auto histogram = MakeHistogram();
  std::mt19937_64 rng(20240611);
  std::uniform_int_distribution<std::int64_t> latency_ns(0, 5 * 1'000'000);  // 0 .. 5 ms
  std::vector<std::int64_t> values(20000);
  for (auto& v : values) {
    v = latency_ns(rng);
    histogram->Add(v);
  }
  std::sort(values.begin(), values.end());
  for (const double p : {50.0, 90.0, 99.0, 99.9}) {
    const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * 20000.0));
    const double exact_us = static_cast<double>(values[rank - 1]) * 1e-3;
    const double bin_us = exact_us < 1000.0 ? 0.1 : 10.0;
    EXPECT_GE(histogram->PercentileUs(p), exact_us) << "p = " << p;
    EXPECT_LE(histogram->PercentileUs(p), exact_us + bin_us) << "p = " << p;
  }
}

TEST(LatencyHistogram, CountsNegativeValuesAsZero) {
  const auto histogram = MakeHistogram();
  histogram->Add(-5000);
  EXPECT_EQ(histogram->Count(), 1);
  EXPECT_EQ(histogram->PercentileUs(50.0), 0.0);
  EXPECT_EQ(histogram->MaxUs(), 0.0);
}

TEST(LatencyHistogram, PutsValuesBeyondHundredMillisecondsInTheOverflowBinAndReportsTheMax) {
  const auto histogram = MakeHistogram();
  for (int i = 0; i < 98; ++i) histogram->Add(2'000);  // 2 µs
  histogram->Add(50 * 1'000'000 + 5'000);              // 50.005 ms: a 10 µs bin
  histogram->Add(250 * 1'000'000);                     // 250 ms: overflow
  EXPECT_EQ(histogram->OverflowCount(), 1);
  EXPECT_DOUBLE_EQ(histogram->PercentileUs(50.0), 2.1);       // upper edge of [2.0, 2.1) µs
  EXPECT_DOUBLE_EQ(histogram->PercentileUs(99.0), 50'010.0);  // upper edge of [50.0, 50.01) ms
  EXPECT_DOUBLE_EQ(histogram->PercentileUs(100.0), 250'000.0);
  EXPECT_DOUBLE_EQ(histogram->MaxUs(), 250'000.0);
}

TEST(LatencyHistogram, ForgetsEverythingOnReset) {
  const auto histogram = MakeHistogram();
  histogram->Add(7'000);
  histogram->Add(200 * 1'000'000);
  histogram->Reset();
  EXPECT_EQ(histogram->Count(), 0);
  EXPECT_EQ(histogram->OverflowCount(), 0);
  EXPECT_EQ(histogram->MaxUs(), 0.0);
  EXPECT_EQ(histogram->PercentileUs(99.0), 0.0);
  histogram->Add(3'000);
  EXPECT_DOUBLE_EQ(histogram->PercentileUs(50.0), 3.0);
}

}  // namespace
}  // namespace bldc::rt
