#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "bldc/rt/latest_value.hpp"

namespace bldc::rt {
namespace {

/// Eight copies of one counter: a torn read (fields from two writes) shows as unequal fields.
struct Stamp {
  std::array<std::int64_t, 8> fields;
};

TEST(LatestValueStress, ReaderNeverSeesATornValueAndValuesNeverGoBackwards) {
  // The writer keeps going until the reader has taken many values, so the two threads really
  // overlap however the scheduler starts them (and under TSan's slowdown).
  // The writer stops on time, not on a count: on a loaded 2-CPU machine the reader may be
  // starved for a long while (50 M writes once left it 94 reads in CI).
  // When the two threads share one CPU (two busy processes beside the test are enough), the
  // reader takes one value per time slice, a few hundred a second: so each side yields the CPU
  // when the other has not moved on (the writer after 256 writes the reader took none of, the
  // reader when nothing is fresh). With a CPU each, sched_yield returns at once.
  // Every successful read takes a value written since the one before, so each is an overlap;
  // 2000 of them is the floor (measured: ~20 000 in 0.2 s with a CPU each, ~1000 a second with
  // the asan build, ctest -j2 and two busy processes sharing the 2 CPUs).
  constexpr std::int64_t kMinWrites = 200'000, kMinReads = 2'000;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  LatestValue<Stamp> mailbox;
  std::atomic<std::int64_t> reads_taken{0};
  std::atomic<std::int64_t> last_written{0};
  std::thread writer([&] {
    std::int64_t counter = 0, reads_seen = 0, unread_writes = 0;
    do {
      ++counter;
      Stamp stamp{};
      stamp.fields.fill(counter);
      mailbox.Write(stamp);
      const std::int64_t reads_now = reads_taken.load(std::memory_order_relaxed);
      if (reads_now != reads_seen) {
        reads_seen = reads_now;
        unread_writes = 0;
      } else if (++unread_writes >= 256) {
        unread_writes = 0;
        std::this_thread::yield();
      }
    } while (counter < kMinWrites || (reads_taken.load(std::memory_order_relaxed) < kMinReads &&
                                      std::chrono::steady_clock::now() < give_up));
    last_written.store(counter, std::memory_order_release);
  });
  std::int64_t last = 0, reads = 0, torn = 0, not_newer = 0;
  const auto check = [&](const Stamp& stamp) {
    reads_taken.store(++reads, std::memory_order_relaxed);
    for (const std::int64_t field : stamp.fields) {
      if (field != stamp.fields[0]) ++torn;
    }
    if (stamp.fields[0] <= last) ++not_newer;
    last = stamp.fields[0];
  };
  Stamp out{};
  while (last_written.load(std::memory_order_acquire) == 0) {
    if (mailbox.TryRead(out)) {
      check(out);
    } else {
      std::this_thread::yield();
    }
  }
  writer.join();
  if (mailbox.TryRead(out)) check(out);
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(not_newer, 0);
  EXPECT_EQ(last, last_written.load());  // the final write is always delivered
  EXPECT_GE(reads, kMinReads);
  EXPECT_FALSE(mailbox.TryRead(out));
  RecordProperty("writes", std::to_string(last));
  RecordProperty("reads", std::to_string(reads));
}

}  // namespace
}  // namespace bldc::rt
