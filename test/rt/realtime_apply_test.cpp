// Applies real requests, each on a thread of its own so the test process keeps its policy.
// Whether SCHED_FIFO is granted depends on the machine (root / CAP_SYS_NICE / rtprio limit);
// either outcome is correct as long as it is reported truthfully.

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <string>
#include <thread>

#include "bldc/rt/realtime_setup.hpp"

namespace bldc::rt {
namespace {

TEST(ApplyRealtimeToThisThread, PinsTheCallingThreadToCpuZero) {
  RealtimeReport report;
  int running_on = -1;
  std::thread worker([&] {
    RealtimeRequest req;
    req.cpu = 0;
    report = ApplyRealtimeToThisThread(req);
    running_on = sched_getcpu();
  });
  worker.join();
  EXPECT_TRUE(report.cpu_pinned) << report.problems;
  EXPECT_EQ(running_on, 0);
}

TEST(ApplyRealtimeToThisThread, EitherGrantsFifoOrSaysWhyNot) {
  RealtimeReport report;
  int policy = -1;
  sched_param param{};
  std::thread worker([&] {
    RealtimeRequest req;
    req.priority = 10;
    report = ApplyRealtimeToThisThread(req);
    pthread_getschedparam(pthread_self(), &policy, &param);
  });
  worker.join();
  if (report.fifo_granted) {
    EXPECT_EQ(policy, SCHED_FIFO);
    EXPECT_EQ(param.sched_priority, 10);
    EXPECT_EQ(report.problems, "");
  } else {
    EXPECT_NE(policy, SCHED_FIFO);
    EXPECT_NE(report.problems.find("SCHED_FIFO priority 10 refused"), std::string::npos)
        << report.problems;
  }
}

TEST(ApplyRealtimeToThisThread, CapsAStackPrefaultLargerThanHalfTheStackAndSaysSo) {
  RealtimeRequest req;
  req.prefault_stack_bytes = std::size_t{1} << 40;  // 1 TiB
  const RealtimeReport report = ApplyRealtimeToThisThread(req);
  EXPECT_LT(report.stack_prefaulted_bytes, req.prefault_stack_bytes);
  EXPECT_GT(report.stack_prefaulted_bytes, 0u);
  EXPECT_NE(report.problems.find("prefault_stack_bytes 1099511627776"), std::string::npos)
      << report.problems;
}

}  // namespace
}  // namespace bldc::rt
