// LinkBookkeeping: the enable state, the LinkHealth counters, coasted samples and the round
// trips every link keeps the same way (unit, no transport).
#include "bldc/drivers/link_bookkeeping.hpp"

#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"

namespace bldc::drivers {
namespace {

TEST(LinkBookkeeping, StartsDisconnectedDisabledAndWithEveryCounterZero) {
  const LinkBookkeeping link;
  const LinkHealth h = link.Health();
  EXPECT_FALSE(h.connected);
  EXPECT_FALSE(h.enabled);
  EXPECT_EQ(h.commands_sent, 0u);
  EXPECT_EQ(h.samples_received, 0u);
  EXPECT_EQ(h.coasted_samples, 0u);
  EXPECT_EQ(h.round_trip_mean_us, 0.0) << "no round trip yet: mean 0, not NaN";
  EXPECT_EQ(link.round_trips(), 0u);
}

TEST(LinkBookkeeping, AnOpenBridgeIsACoastOnlyOnceItWasSeenClosedSinceTheLastEnable) {
  LinkBookkeeping link;
  link.CountSample(false);  // disabled: an open bridge is what the drive asked for
  link.Enable();
  link.CountSample(false);  // enabled, bridge not closed yet: still closing
  EXPECT_EQ(link.Health().coasted_samples, 0u);
  link.CountSample(true);
  link.CountSample(false);  // closed, then open while enabled: a coast
  link.CountSample(false);
  EXPECT_EQ(link.Health().coasted_samples, 2u);
  link.Enable();  // a new Enable forgets the closed bridge
  link.CountSample(false);
  EXPECT_EQ(link.Health().coasted_samples, 2u);
  link.CountSample(true);
  link.Disable();
  link.CountSample(false);  // disabled: not a coast
  EXPECT_EQ(link.Health().coasted_samples, 2u);
  EXPECT_EQ(link.Health().samples_received, 8u);
}

TEST(LinkBookkeeping, RoundTripsGiveTheLastTheMaximumAndTheMean) {
  LinkBookkeeping link;
  link.CountRoundTrip(30.0);
  link.CountRoundTrip(90.0);
  link.CountRoundTrip(60.0);
  const LinkHealth h = link.Health();
  EXPECT_EQ(h.round_trip_last_us, 60.0);
  EXPECT_EQ(h.round_trip_max_us, 90.0);
  EXPECT_DOUBLE_EQ(h.round_trip_mean_us, 60.0);
  EXPECT_EQ(link.round_trips(), 3u);
  EXPECT_DOUBLE_EQ(link.round_trip_sum_us(), 180.0);
}

TEST(LinkBookkeeping, ResetStartsANewConnectionFromZero) {
  LinkBookkeeping link;
  link.SetConnected(true);
  link.Enable();
  link.CountCommandSent();
  link.CountTimeout();
  link.CountProtocolError();
  link.CountRoundTrip(10.0);
  const LinkHealth before = link.Health();
  EXPECT_TRUE(before.connected);
  EXPECT_TRUE(before.enabled);
  EXPECT_EQ(before.commands_sent, 1u);
  EXPECT_EQ(before.timeouts, 1u);
  EXPECT_EQ(before.protocol_errors, 1u);
  link.Reset();
  const LinkHealth after = link.Health();
  EXPECT_FALSE(after.connected);
  EXPECT_FALSE(after.enabled);
  EXPECT_EQ(after.commands_sent, 0u);
  EXPECT_EQ(after.timeouts, 0u);
  EXPECT_EQ(after.round_trip_max_us, 0.0);
  EXPECT_EQ(link.round_trips(), 0u);
}

TEST(LinkBookkeeping, NothingAllocates) {
  LinkBookkeeping link;
  const test::AllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    link.Enable();
    link.CountCommandSent();
    link.CountSample((k % 3) != 0);
    link.CountRoundTrip(static_cast<double>(k));
    (void)link.Health();
  }
  link.Reset();
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace bldc::drivers
