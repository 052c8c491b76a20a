// EmulatorServer in-process (its loop on a thread, EmulatorDriver on the test thread): the
// lockstep loop and the driver allocate nothing per period, and an integrator failure is
// answered with its status bit and ends the run with exit code 1.

#include "emulator_server.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <memory>
#include <thread>

#include "../support/alloc_counter.hpp"
#include "bldc/drivers/emulator_driver.hpp"
#include "bldc/rt/clock.hpp"

namespace bldc::plant::app {
namespace {

using drivers::DriverStatus;
using wire::DriveModeCode;
constexpr std::int64_t kS = 1'000'000'000;

PlantAppOptions Options(const char* tag) {
  PlantAppOptions o;
  o.socket_path = "/tmp/bldc-server-test-" + std::to_string(::getpid()) + "-" + tag + ".sock";
  o.lcm = false;
  o.quiet = true;
  return o;
}

drivers::EmulatorDriver Driver(const PlantAppOptions& o) {
  drivers::EmulatorDriverConfig c;
  c.socket_path = o.socket_path;
  c.timing = core::Timing::kLockstep;
  return drivers::EmulatorDriver(c);
}

TEST(EmulatorServer, TheLockstepLoopAndTheDriverAllocateNothingPerPeriod) {
  const PlantAppOptions o = Options("alloc");
  auto queue = std::make_unique<TruthQueue>();  // telemetry on: TryPush is on the path too
  EmulatorServer server(o, queue.get());
  int code = -1;
  std::thread loop([&] { code = server.Run(); });
  drivers::EmulatorDriver driver = Driver(o);
  driver.Open();
  driver.Enable();
  drivers::Feedback fb;
  const auto period = [&](int n) {
    const double v = n % 2 == 0 ? 5.0 : -5.0;
    return driver.Read(fb, rt::MonotonicNowNs() + kS) == DriverStatus::kOk &&
           driver.Write({v, -v, 0.0}, DriveModeCode::kIdentify) == DriverStatus::kOk;
  };
  for (int n = 0; n < 10; ++n) ASSERT_TRUE(period(n));  // warm-up
  bool all_ok = true;
  std::size_t allocations = 0;
  {
    test::AllocationScope scope;  // counts both threads: the server loop and the driver
    for (int n = 10; n < 210; ++n) all_ok = period(n) && all_ok;
    allocations = scope.allocations();
  }
  EXPECT_TRUE(all_ok);
  EXPECT_EQ(allocations, 0u);
  ASSERT_EQ(driver.Read(fb, rt::MonotonicNowNs() + kS), DriverStatus::kOk);
  driver.RequestShutdown(rt::MonotonicNowNs() + kS);
  loop.join();
  EXPECT_EQ(code, 0);
  EXPECT_EQ(server.Summary().periods, 210);
  EXPECT_STREQ(server.Summary().exit_reason, "shutdown command");
  EXPECT_EQ(queue->SizeApprox(), 210u) << "one truth record per period";
}

TEST(EmulatorServer, AnIntegratorFailureIsAnsweredWithItsStatusBitAndEndsTheRunWithOne) {
  const PlantAppOptions o = Options("fail");
  EmulatorServer server(o, nullptr);
  int code = -1;
  std::thread loop([&] { code = server.Run(); });
  drivers::EmulatorDriver driver = Driver(o);
  driver.Open();
  driver.Enable();
  drivers::Feedback fb;
  ASSERT_EQ(driver.Read(fb, rt::MonotonicNowNs() + kS), DriverStatus::kOk);
  // Finite, so the driver sends it, but di/dt = u/L overflows: CVODE cannot integrate it.
  ASSERT_EQ(driver.Write({1.7e308, -1.7e308, 0.0}, DriveModeCode::kIdentify), DriverStatus::kOk);
  EXPECT_EQ(driver.Read(fb, rt::MonotonicNowNs() + kS), DriverStatus::kPeerFault);
  EXPECT_NE(fb.peer_status & wire::kStatusIntegratorFailed, 0u);
  EXPECT_EQ(fb.measurement.t_s, 0.0) << "the failed step left the plant where it was";
  loop.join();
  EXPECT_EQ(code, 1);
  EXPECT_NE(server.Summary().plant_status, Status::kOk);
  EXPECT_STREQ(server.Summary().exit_reason, "integrator failure");
}

}  // namespace
}  // namespace bldc::plant::app
