#include "bldc/rt/stop_flag.hpp"

#include <gtest/gtest.h>

#include <csignal>

namespace bldc::rt {
namespace {

TEST(StopFlag, IsSetByRequestStopAndClearedByClearStopRequest) {
  ClearStopRequest();
  EXPECT_FALSE(StopRequested());
  RequestStop();
  EXPECT_TRUE(StopRequested());
  ClearStopRequest();
  EXPECT_FALSE(StopRequested());
}

TEST(StopFlag, IsSetBySigtermAndBySigintOnceTheHandlersAreInstalled) {
  for (const int signal : {SIGTERM, SIGINT}) {
    ClearStopRequest();
    ASSERT_TRUE(InstallStopSignalHandlers());
    ASSERT_EQ(std::raise(signal), 0);
    EXPECT_TRUE(StopRequested()) << "signal " << signal;
  }
  ClearStopRequest();
}

}  // namespace
}  // namespace bldc::rt
