// The lockstep ring: frames cross a shared mapping (the creator's and a second mapping of the
// same descriptor, as in the other process), a wait times out at its deadline, a sleeping
// waiter is woken by a post from another thread, and neither Post nor Wait allocates.

#include "bldc/transport/lockstep_ring.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <thread>

#include "../support/alloc_counter.hpp"
#include "bldc/rt/clock.hpp"

namespace bldc::transport {
namespace {

using Box = LockstepRing::Box;
using rt::kNsPerMs;

std::array<std::byte, 8> Frame(std::uint8_t tag) {
  std::array<std::byte, 8> f{};
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = std::byte{static_cast<std::uint8_t>(tag + k)};
  return f;
}

TEST(LockstepRing, AFramePostedInOneMappingArrivesWholeInAnotherMappingOfTheSameFd) {
  LockstepRing plant = LockstepRing::Create();
  LockstepRing drive = LockstepRing::Map(::dup(plant.Fd()));
  ASSERT_TRUE(drive.Post(Box::kCommand, Frame(1)));
  std::array<std::byte, 16> rx{};
  std::size_t n = 0;
  ASSERT_EQ(plant.Wait(Box::kCommand, rx, n, rt::MonotonicNowNs() + 100 * kNsPerMs, 0),
            SocketStatus::kOk);
  ASSERT_EQ(n, 8u);
  EXPECT_EQ(rx[0], std::byte{1});
  EXPECT_EQ(rx[7], std::byte{8});
  ASSERT_TRUE(plant.Post(Box::kSample, Frame(20)));
  ASSERT_EQ(drive.Wait(Box::kSample, rx, n, rt::MonotonicNowNs() + 100 * kNsPerMs, 0),
            SocketStatus::kOk);
  EXPECT_EQ(rx[0], std::byte{20});
}

TEST(LockstepRing, AWaitWithNothingNewTimesOutAtItsDeadline) {
  LockstepRing ring = LockstepRing::Create();
  ASSERT_TRUE(ring.Post(Box::kSample, Frame(1)));
  std::array<std::byte, 16> rx{};
  std::size_t n = 0;
  ASSERT_EQ(ring.Wait(Box::kSample, rx, n, rt::MonotonicNowNs() + 10 * kNsPerMs, 0),
            SocketStatus::kOk);
  const std::int64_t t0 = rt::MonotonicNowNs();
  EXPECT_EQ(ring.Wait(Box::kSample, rx, n, t0 + 20 * kNsPerMs, t0 + 5 * kNsPerMs),
            SocketStatus::kTimeout);
  EXPECT_GE(rt::MonotonicNowNs() - t0, 20 * kNsPerMs);
}

TEST(LockstepRing, ASleepingWaiterIsWokenByAPostFromAnotherThread) {
  LockstepRing plant = LockstepRing::Create();
  LockstepRing drive = LockstepRing::Map(::dup(plant.Fd()));
  std::thread poster([&] {
    ::usleep(20000);
    ASSERT_TRUE(plant.Post(Box::kSample, Frame(7)));
  });
  std::array<std::byte, 16> rx{};
  std::size_t n = 0;
  const std::int64_t t0 = rt::MonotonicNowNs();
  EXPECT_EQ(drive.Wait(Box::kSample, rx, n, t0 + 5000 * kNsPerMs, 0), SocketStatus::kOk);
  EXPECT_LT(rt::MonotonicNowNs() - t0, 2000 * kNsPerMs);
  EXPECT_EQ(rx[0], std::byte{7});
  poster.join();
}

TEST(LockstepRing, AFrameLongerThanTheBufferIsTruncatedAndTooLongAPostIsRefused) {
  LockstepRing ring = LockstepRing::Create();
  std::array<std::byte, LockstepRing::kFrameCapacity + 1> big{};
  EXPECT_FALSE(ring.Post(Box::kCommand, big));
  ASSERT_TRUE(ring.Post(Box::kCommand, Frame(1)));
  std::array<std::byte, 4> small{};
  std::size_t n = 0;
  EXPECT_EQ(ring.Wait(Box::kCommand, small, n, rt::MonotonicNowNs() + 10 * kNsPerMs, 0),
            SocketStatus::kTruncated);
  EXPECT_EQ(n, 8u);
}

TEST(LockstepRing, PostAndWaitDoNotAllocate) {
  LockstepRing plant = LockstepRing::Create();
  LockstepRing drive = LockstepRing::Map(::dup(plant.Fd()));
  std::array<std::byte, 16> rx{};
  std::size_t n = 0;
  const auto f = Frame(3);
  const test::AllocationScope allocations;
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(drive.Post(Box::kCommand, f));
    ASSERT_EQ(plant.Wait(Box::kCommand, rx, n, rt::MonotonicNowNs() + 10 * kNsPerMs, 0),
              SocketStatus::kOk);
  }
  EXPECT_EQ(allocations.allocations(), 0u);
}

}  // namespace
}  // namespace bldc::transport
