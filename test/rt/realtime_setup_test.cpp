#include "bldc/rt/realtime_setup.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace bldc::rt {
namespace {

TEST(ValidateRealtimeRequest, AcceptsTheDefaultsAndATypicalRequest) {
  EXPECT_EQ(ValidateRealtimeRequest(RealtimeRequest{}), "");
  RealtimeRequest req;
  req.priority = 80;
  req.cpu = 0;
  req.lock_memory = true;
  EXPECT_EQ(ValidateRealtimeRequest(req), "");
}

TEST(ValidateRealtimeRequest, NamesAPriorityOutsideTheFifoRange) {
  RealtimeRequest req;
  req.priority = 150;
  const std::string problems = ValidateRealtimeRequest(req);
  EXPECT_NE(problems.find("priority 150"), std::string::npos) << problems;
  EXPECT_NE(problems.find("1..99"), std::string::npos) << problems;
  req.priority = -3;
  EXPECT_NE(ValidateRealtimeRequest(req).find("priority -3"), std::string::npos);
}

TEST(ValidateRealtimeRequest, NamesACpuThatDoesNotExist) {
  RealtimeRequest req;
  req.cpu = 9999;
  const std::string problems = ValidateRealtimeRequest(req);
  EXPECT_NE(problems.find("cpu 9999"), std::string::npos) << problems;
  req.cpu = -2;
  EXPECT_NE(ValidateRealtimeRequest(req).find("cpu -2"), std::string::npos);
}

TEST(ApplyRealtimeToThisThread, ReportsBothBadValuesOnSeparateLinesAndGrantsNothing) {
  RealtimeRequest req;
  req.priority = 150;
  req.cpu = 9999;
  req.prefault_stack_bytes = 0;
  const RealtimeReport report = ApplyRealtimeToThisThread(req);
  EXPECT_FALSE(report.fifo_granted);
  EXPECT_FALSE(report.cpu_pinned);
  EXPECT_FALSE(report.AllGranted(req));
  EXPECT_NE(report.problems.find("priority 150"), std::string::npos) << report.problems;
  EXPECT_NE(report.problems.find("cpu 9999"), std::string::npos) << report.problems;
  EXPECT_EQ(std::count(report.problems.begin(), report.problems.end(), '\n'), 2);
}

TEST(ApplyRealtimeToThisThread, SucceedsTriviallyWhenAskedForNoPriorityAndNoCpu) {
  RealtimeRequest req;  // priority 0, cpu -1, no memory lock, default stack prefault
  const RealtimeReport report = ApplyRealtimeToThisThread(req);
  EXPECT_TRUE(report.AllGranted(req)) << report.problems;
  EXPECT_EQ(report.problems, "");
  EXPECT_FALSE(report.fifo_granted);
  EXPECT_FALSE(report.cpu_pinned);
  EXPECT_FALSE(report.memory_locked);
  EXPECT_EQ(report.stack_prefaulted_bytes, req.prefault_stack_bytes);
}

}  // namespace
}  // namespace bldc::rt
