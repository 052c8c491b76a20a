// The drive server over the CAN link, in one process: DriveServer (its control and publisher
// threads, LCM on a private port) with CanDriver on a FakeCanLink whose other end is the
// virtual inverter (CanInverterServer), answering from inside the driver's Send on the control
// thread. Checks the paper's run end to end with the CAN counters on BLDC_LINK_STATS, and each
// CAN fault the drive must end in its safe state with the reason: the inverter's fault report,
// bus-off, a run of E2E failures.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <optional>
#include <thread>

#include "../support/fake_can_bus.hpp"
#include "bldc/core/drive_state_machine.hpp"
#include "bldc/drivers/can_driver.hpp"
#include "bldc/server/drive_server.hpp"
#include "bldc_lcm/link_stats_t.hpp"
#include "can_inverter_server.hpp"

namespace bldc {
namespace {

constexpr std::uint8_t kNode = 2;
constexpr const char* kUrl = "udpm://239.255.76.67:7697?ttl=0";

/// The bench: the link, the inverter on end B (answering from the responder), an optional
/// fault to inject once the inverter has served `inject_after` frames.
struct Bench {
  enum class Inject : std::uint8_t { kNone, kBusOff, kE2eBurst };

  explicit Bench(const plant::app::PlantAppOptions& o) : inverter(o, link.B(), nullptr) {
    link.B().SetOnFrameQueued(&Bench::OnFrame, this);
  }

  static void OnFrame(void* self) {
    auto* b = static_cast<Bench*>(self);
    if (++b->frames == b->inject_after) {
      if (b->inject == Inject::kBusOff) b->link.A().SetState(transport::CanBusState::kBusOff);
      if (b->inject == Inject::kE2eBurst) {
        // Three Feedbacks on this node's ID encoded for another node (wrong data ID), queued
        // ahead of the inverter's answer: three E2E failures in a row.
        for (int k = 0; k < 3; ++k) {
          wire::InverterFeedback m;
          m.alive_counter = static_cast<std::uint8_t>(k);
          wire::CanFrame f{};
          wire::Encode(m, kNode + 1, f);
          f.id = wire::InverterCanId(wire::InverterMessage::kFeedback, kNode);
          b->link.B().Send(f, 0);
        }
      }
    }
    b->inverter.Poll();
  }

  test::FakeCanLink link;
  plant::app::CanInverterServer inverter;
  Inject inject = Inject::kNone;
  std::int64_t inject_after = 0;
  std::int64_t frames = 0;
};

plant::app::PlantAppOptions InverterOptions() {
  plant::app::PlantAppOptions o;
  o.can_interface = "fake";
  o.node_id = kNode;
  o.noise = false;
  o.lcm = false;
  o.quiet = true;
  return o;
}

server::DriveServerConfig ServerConfig() {
  server::DriveServerConfig c;
  c.timing = server::Timing::kLockstep;
  c.controller.max_missed_samples = 0;
  c.lockstep_timeout_s = 0.2;
  // As bldc-drive is told (driver.can.inverter_watchdog_ms): its wait for the fit, slow under
  // the sanitizers, then stays inside the inverter's watchdog.
  c.peer_watchdog_s = InverterOptions().watchdog_ms * 1e-3;
  c.lcm_url = kUrl;
  c.exit_when_done = true;
  c.exit_on_fault = true;
  c.driver_name = "can";
  core::DriveCommand start;
  start.type = core::CommandType::kStartIdentification;
  start.seq = 0;
  start.identification_s = 0.05;
  start.control_s = 0.3;
  c.initial_command = start;
  return c;
}

struct Outcome {
  server::DriveRunResult result;
  std::optional<bldc_lcm::link_stats_t> link_stats;
};

/// Runs the server on a thread (so this one can listen on LCM) until it exits.
Outcome RunServer(Bench& bench, const server::DriveServerConfig& cfg) {
  drivers::CanDriverConfig dc;
  dc.node_id = kNode;
  dc.reply_timeout_ns = 0;  // the answer is queued before Send returns
  dc.watchdog_ns = 0;
  auto driver = std::make_unique<drivers::CanDriver>(bench.link.A(), dc);
  driver->Open();
  Outcome out;
  lcm::LCM lcm(kUrl);
  EXPECT_TRUE(lcm.good());
  // A lambda, not a member-function subscription: g++ 12 miscompiles LCM's member-function
  // callback under -fsanitize=vptr (tools/sanitizers/README.md).
  lcm.subscribe<bldc_lcm::link_stats_t>(
      "BLDC_LINK_STATS", [&out](const lcm::ReceiveBuffer*, const std::string&,
                                const bldc_lcm::link_stats_t* m) { out.link_stats = *m; });
  server::DriveServer server(cfg, std::move(driver), core::PaperMotor());
  std::atomic<bool> done{false};
  std::thread t([&] {
    out.result = server.Run();
    done = true;
  });
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!done && std::chrono::steady_clock::now() < end) lcm.handleTimeout(10);
  t.join();
  for (int k = 0; k < 20; ++k) lcm.handleTimeout(10);  // the final statistics
  return out;
}

std::string FirstFaultName(const server::DriveRunResult& r) {
  return r.summary.faults.empty() ? "none" : r.summary.faults.front().name;
}

TEST(CanDriveServer, ThePaperRunOverCanPublishesTheCanCountersOnLcm) {
  Bench bench(InverterOptions());
  bench.link.B().Faults().duplicate_next = 1;  // one repeated Feedback: one E2E failure
  const Outcome o = RunServer(bench, ServerConfig());
  EXPECT_EQ(o.result.exit_code, 0) << FirstFaultName(o.result);
  EXPECT_EQ(o.result.summary.link.driver, "can");
  EXPECT_EQ(o.result.summary.link.e2e_failures, 1);
  EXPECT_GT(o.result.summary.link.samples_received, 3000);
  for (const double e :
       report::RelativeErrors(o.result.summary.estimate.params, core::PaperMotor())) {
    EXPECT_LT(std::abs(e), 2e-3);
  }
  ASSERT_TRUE(o.link_stats.has_value()) << "no BLDC_LINK_STATS received";
  EXPECT_EQ(o.link_stats->driver, "can");
  EXPECT_EQ(o.link_stats->e2e_failures, 1);
  EXPECT_EQ(o.link_stats->frames_lost, 0);
  EXPECT_GT(o.link_stats->samples_received, 0);
  EXPECT_GT(o.link_stats->heartbeats, 0);
  EXPECT_EQ(o.link_stats->bus_state, 0);
}

TEST(CanDriveServer, AnInverterFaultReportIsAPeerFault) {
  plant::app::PlantAppOptions o = InverterOptions();
  o.trip_current_A = 5.0;  // the inverter trips before the drive's own 15 A
  Bench bench(o);
  const Outcome out = RunServer(bench, ServerConfig());
  EXPECT_EQ(out.result.exit_code, 1);
  EXPECT_EQ(out.result.fault.code, core::FaultCode::kPeerFault);
  EXPECT_EQ(FirstFaultName(out.result), "peer_fault");
  EXPECT_NE(static_cast<std::uint32_t>(out.result.fault.value) & wire::kStatusOverCurrent, 0u);
  EXPECT_FALSE(bench.inverter.Stage().Latest().bridge_on);
}

// The drive can no longer send: the inverter's own watchdog is what opens its bridge
// (CanInverterServer.TheWatchdogZeroesTheVoltageAndSendsOneFaultFrame).
TEST(CanDriveServer, BusOffIsABusOffFault) {
  Bench bench(InverterOptions());
  bench.inject = Bench::Inject::kBusOff;
  bench.inject_after = 1000;
  const Outcome out = RunServer(bench, ServerConfig());
  EXPECT_EQ(out.result.exit_code, 1);
  EXPECT_EQ(out.result.fault.code, core::FaultCode::kBusOff);
  EXPECT_EQ(FirstFaultName(out.result), "bus_off");
}

TEST(CanDriveServer, ARunOfE2eFailuresIsAnE2eFault) {
  Bench bench(InverterOptions());
  bench.inject = Bench::Inject::kE2eBurst;
  bench.inject_after = 1000;
  const Outcome out = RunServer(bench, ServerConfig());
  EXPECT_EQ(out.result.exit_code, 1);
  EXPECT_EQ(out.result.fault.code, core::FaultCode::kE2eFailure);
  EXPECT_EQ(FirstFaultName(out.result), "e2e_failure");
  EXPECT_EQ(out.result.summary.link.e2e_failures, 3);
  // The drive's disable reached the inverter: zero volts, bridge open.
  EXPECT_FALSE(bench.inverter.Stage().Latest().bridge_on);
  EXPECT_EQ(bench.inverter.Stage().Latest().u_V[0], 0.0);
}

}  // namespace
}  // namespace bldc
