// Proves that what the real-time loop calls on bldc::rt never allocates: every operator new in
// the process is counted (test/support/alloc_counter) while the calls run.

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "../support/alloc_counter.hpp"
#include "bldc/rt/clock.hpp"
#include "bldc/rt/latency_histogram.hpp"
#include "bldc/rt/latest_value.hpp"
#include "bldc/rt/periodic_timer.hpp"
#include "bldc/rt/spsc_queue.hpp"
#include "bldc/rt/stop_flag.hpp"

namespace bldc::rt {
namespace {

struct Telemetry {
  std::int64_t sample_time_ns;
  double omega_rad_s;
};

TEST(RealTimePath, NeverAllocatesInQueueMailboxTimerHistogramClockOrStopFlag) {
  // Set-up may allocate; only the loop below is counted.
  auto queue = std::make_unique<SpscQueue<Telemetry, 64>>();
  auto mailbox = std::make_unique<LatestValue<Telemetry>>();
  auto histogram = std::make_unique<LatencyHistogram>();
  PeriodicTimer timer(100'000);  // 100 µs
  timer.Start(MonotonicNowNs() + timer.period_ns());

  const bldc::test::AllocationScope scope;
  std::int64_t popped = 0, read = 0, dropped = 0;
  for (int cycle = 0; cycle < 200; ++cycle) {
    const WakeInfo wake = timer.WaitNext();
    histogram->Add(wake.latency_ns);
    const Telemetry sample{wake.woke_ns, 0.5 * cycle};
    if (!queue->TryPush(sample)) ++dropped;  // the consumer below keeps up with half of them
    mailbox->Write(sample);
    Telemetry out{};
    if (mailbox->TryRead(out)) ++read;
    if (cycle % 2 == 0 && queue->TryPop(out)) ++popped;
    if (StopRequested()) break;
    (void)RealtimeNowUs();
  }
  (void)histogram->PercentileUs(99.0);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(read, 200);
  EXPECT_EQ(popped, 100);
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(popped + dropped + static_cast<std::int64_t>(queue->SizeApprox()), 200);
}

}  // namespace
}  // namespace bldc::rt
