#include "bldc/drivers/can_driver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "../support/alloc_counter.hpp"
#include "../support/fake_can_bus.hpp"
#include "bldc/rt/clock.hpp"

namespace bldc::drivers {
namespace {

constexpr std::uint8_t kNode = 3;
constexpr std::int64_t kWaitNs = 2'000'000;  // Read deadline in the tests [ns]

std::int64_t Deadline() { return rt::MonotonicNowNs() + kWaitNs; }

CanDriverConfig Config() {
  CanDriverConfig c;
  c.node_id = kNode;
  c.reply_timeout_ns = kWaitNs;
  c.max_e2e_failures = 100;
  c.watchdog_ns = 0;
  return c;
}

/// The inverter on endpoint B: answers each Command it receives with one Feedback.
class FakeInverter {
 public:
  explicit FakeInverter(test::FakeCanBus& bus) : bus_(bus) {}

  /// Receives one Command; returns false when none is there or it does not decode.
  bool ReceiveCommand() {
    wire::CanFrame f{};
    if (bus_.Receive(f, 0) != transport::CanStatus::kOk) return false;
    return Decode(f, kNode, last_command) == wire::CanCodecStatus::kOk;
  }

  wire::InverterFeedback NextFeedback() {
    wire::InverterFeedback m;
    m.alive_counter = counter_++;
    m.bridge_enabled = last_command.enable;
    m.i_A = {1.25, -0.5, -0.75};
    m.theta_rad = 1.0;
    m.omega_rad_s = 12.345;
    m.bus_V = 48.0;
    m.u_V = last_command.u_V;
    m.sample_time_us = sample_time_us_;
    sample_time_us_ += 100;
    return m;
  }

  void Send(const wire::InverterFeedback& m, std::uint8_t node = kNode) {
    wire::CanFrame f{};
    ASSERT_EQ(Encode(m, node, f), wire::CanCodecStatus::kOk);
    ASSERT_EQ(bus_.Send(f, 0), transport::CanStatus::kOk);
  }

  /// Receives a Command and answers it.
  void Answer() {
    ASSERT_TRUE(ReceiveCommand());
    Send(NextFeedback());
  }

  /// Answers the next Command as soon as it is queued (from inside the sender's Send): the
  /// start-up probe that CanDriver::Open() sends and waits for.
  void AnswerNextCommandAtOnce() {
    bus_.SetOnFrameQueued(
        [](void* self) {
          auto* inverter = static_cast<FakeInverter*>(self);
          inverter->bus_.SetOnFrameQueued(nullptr, nullptr);
          inverter->Answer();
        },
        this);
  }

  wire::InverterCommand last_command{};

 private:
  test::FakeCanBus& bus_;
  std::uint8_t counter_ = 0;
  std::uint32_t sample_time_us_ = 1'000;
};

/// Opens driver against inverter, which answers the start-up probe.
void OpenAgainst(CanDriver& driver, FakeInverter& inverter) {
  inverter.AnswerNextCommandAtOnce();
  driver.Open();
  EXPECT_TRUE(inverter.last_command.sync_request);
  EXPECT_FALSE(inverter.last_command.enable);
}

TEST(CanDriver, ARoundTripDeliversTheInvertersValues) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  ASSERT_EQ(driver.Enable(), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({10.0, -5.0, -5.0}, DriveModeCode::kControl), DriverStatus::kOk);
  inverter.Answer();
  EXPECT_TRUE(inverter.last_command.enable);
  EXPECT_EQ(inverter.last_command.mode, DriveModeCode::kControl);

  Feedback fb;
  ASSERT_EQ(driver.Read(fb, Deadline()), DriverStatus::kOk);
  EXPECT_NEAR(fb.measurement.t_s, 1.1e-3, 1e-12);  // 1.0 ms answered the probe
  EXPECT_NEAR(fb.measurement.i_A[0], 1.25, 0.005);
  EXPECT_NEAR(fb.measurement.i_A[1], -0.5, 0.005);
  EXPECT_NEAR(fb.measurement.i_A[2], -0.75, 0.005);
  EXPECT_NEAR(fb.measurement.omega_rad_s, 12.345, 0.0005);
  EXPECT_NEAR(fb.measurement.theta_rad, 1.0, 1e-4);
  EXPECT_TRUE(fb.measurement.u_applied_valid);
  EXPECT_NEAR(fb.measurement.u_applied_V[0], 10.0, 0.005);
  EXPECT_NEAR(fb.measurement.u_applied_V[1], -5.0, 0.005);
  EXPECT_EQ(fb.peer_status, 0u);

  ASSERT_EQ(driver.Write({1.0, 0.0, -1.0}, DriveModeCode::kControl), DriverStatus::kOk);
  inverter.Answer();
  ASSERT_EQ(driver.Read(fb, Deadline()), DriverStatus::kOk);
  EXPECT_NEAR(fb.measurement.t_s, 1.2e-3, 1e-12);

  const LinkHealth h = driver.Health();
  EXPECT_TRUE(h.connected);
  EXPECT_TRUE(h.enabled);
  EXPECT_EQ(h.commands_sent, 3u);  // the probe and two set-points
  EXPECT_EQ(h.samples_received, 2u);
  EXPECT_GE(h.round_trip_last_us, 0.0);
  EXPECT_GE(h.round_trip_mean_us, 0.0);
  EXPECT_LE(h.round_trip_mean_us, h.round_trip_max_us);
  EXPECT_EQ(driver.Stats().round_trips, 3u);
}

TEST(CanDriver, DisableSendsAZeroVoltageDisabledCommandAtOnce) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  ASSERT_EQ(driver.Enable(), DriverStatus::kOk);
  ASSERT_EQ(driver.Disable(), DriverStatus::kOk);
  ASSERT_TRUE(inverter.ReceiveCommand());
  EXPECT_FALSE(inverter.last_command.enable);
  EXPECT_EQ(inverter.last_command.u_V[0], 0.0);
  EXPECT_FALSE(driver.Health().enabled);
}

TEST(CanDriver, ADroppedFeedbackIsATimeout) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  link.B().Faults().drop_next = 1;
  ASSERT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  inverter.Answer();
  Feedback fb;
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);
  EXPECT_EQ(driver.Health().timeouts, 1u);
}

TEST(CanDriver, NonFiniteVoltagesAreRejected) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  EXPECT_EQ(driver.Write({std::nan(""), 0.0, 0.0}, DriveModeCode::kControl),
            DriverStatus::kInvalidArgument);
  EXPECT_EQ(driver.Health().commands_sent, 1u);  // the probe only
}

TEST(CanDriver, CorruptedDuplicatedAndMisaddressedFramesAreNeverDeliveredAndAreCounted) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  Feedback fb;

  // A good one first, so the receiver is synchronised.
  ASSERT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  inverter.Answer();
  ASSERT_EQ(driver.Read(fb, Deadline()), DriverStatus::kOk);

  // Corrupted: the CRC fails.
  link.B().Faults().corrupt_next = 1;
  link.B().Faults().corrupt_byte = 5;
  inverter.Send(inverter.NextFeedback());
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);
  EXPECT_EQ(driver.Stats().feedback_e2e.crc_errors, 1u);

  // Duplicated: the first copy is delivered, the second is a repeat.
  link.B().Faults().duplicate_next = 1;
  inverter.Send(inverter.NextFeedback());
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kOk);
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);
  EXPECT_EQ(driver.Stats().feedback_e2e.repeated, 1u);

  // Misaddressed: encoded for node 4 but sent with this node's ID (E2E data ID mismatch).
  {
    wire::CanFrame f{};
    ASSERT_EQ(Encode(inverter.NextFeedback(), 4, f), wire::CanCodecStatus::kOk);
    f.id = wire::InverterCanId(wire::InverterMessage::kFeedback, kNode);
    ASSERT_EQ(link.B().Send(f, 0), transport::CanStatus::kOk);
  }
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);

  // Another node's Feedback is simply ignored.
  inverter.Send(inverter.NextFeedback(), 4);
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);

  const CanDriverStats s = driver.Stats();
  EXPECT_EQ(s.e2e_failures, 3u);
  EXPECT_EQ(s.frames_ignored, 1u);
  EXPECT_EQ(driver.Health().protocol_errors, 3u);
  EXPECT_EQ(driver.Health().samples_received, 2u);
}

TEST(CanDriver, ConsecutiveE2eFailuresAreAnE2eFailure) {
  test::FakeCanLink link;
  CanDriverConfig c = Config();
  c.max_e2e_failures = 2;
  CanDriver driver(link.A(), c);
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  ASSERT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  link.B().Faults().corrupt_next = 2;
  link.B().Faults().corrupt_byte = 4;
  inverter.Send(inverter.NextFeedback());
  inverter.Send(inverter.NextFeedback());
  Feedback fb;
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kE2eFailure);
}

TEST(CanDriver, HeartbeatsAreNotedAndAFaultFrameIsAPeerFault) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  ASSERT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  wire::CanFrame f{};
  wire::InverterHeartbeat hb;
  hb.state = 2;
  ASSERT_EQ(Encode(hb, kNode, f), wire::CanCodecStatus::kOk);
  ASSERT_EQ(link.B().Send(f, 0), transport::CanStatus::kOk);
  wire::InverterFault fault;
  fault.fault_bits = 0x00A5'0001u;
  ASSERT_EQ(Encode(fault, kNode, f), wire::CanCodecStatus::kOk);
  ASSERT_EQ(link.B().Send(f, 0), transport::CanStatus::kOk);

  Feedback fb;
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kPeerFault);
  EXPECT_EQ(fb.peer_status, 0x00A5'0001u);
  EXPECT_EQ(driver.Stats().heartbeats_received, 1u);
  EXPECT_EQ(driver.Stats().last_heartbeat_state, 2);
  EXPECT_EQ(driver.Stats().peer_faults, 1u);
}

TEST(CanDriver, BusOffIsReportedAsSuch) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  link.A().SetState(transport::CanBusState::kBusOff);
  Feedback fb;
  EXPECT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kBusOff);
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kBusOff);
  EXPECT_FALSE(driver.Health().connected);
}

TEST(CanDriver, OpenThrowsWhenTheBusIsOffOrTheNodeIdIsInvalid) {
  test::FakeCanLink link;
  link.A().SetState(transport::CanBusState::kBusOff);
  CanDriver driver(link.A(), Config());
  EXPECT_THROW(driver.Open(), std::runtime_error);
  CanDriverConfig c = Config();
  c.node_id = 16;
  CanDriver bad(link.B(), c);
  EXPECT_THROW(bad.Open(), std::runtime_error);
  Feedback fb;
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kNotOpen);
}

TEST(CanDriver, TheWatchdogTurnsALongSilenceIntoALostLink) {
  test::FakeCanLink link;
  CanDriverConfig c = Config();
  c.watchdog_ns = 1;
  CanDriver driver(link.A(), c);
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  Feedback fb;
  ASSERT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kLinkLost);
}

TEST(CanDriver, OpenNamesTheNodeAndTheIdsWhenNoInverterAnswers) {
  test::FakeCanLink link;
  CanDriverConfig c = Config();
  c.open_timeout_ns = 20'000'000;
  CanDriver driver(link.A(), c);
  try {
    driver.Open();
    FAIL() << "Open() returned without an inverter";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("node 3"), std::string::npos) << what;
    EXPECT_NE(what.find("0x183"), std::string::npos) << what;
    EXPECT_NE(what.find("no Feedback"), std::string::npos) << what;
  }
  Feedback fb;
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kNotOpen);
}

TEST(CanDriver, TheFirstReadDeliversTheAnswerToTheProbe) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, Deadline()), DriverStatus::kOk);
  EXPECT_NEAR(fb.measurement.t_s, 1.0e-3, 1e-12);
  EXPECT_EQ(driver.Health().samples_received, 1u);
  // Only once: the next Read waits for the answer to a Write.
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);
}

TEST(CanDriver, RealTimeReadDeliversEveryFeedbackInOrderAndNoNewSampleWhenNone) {
  test::FakeCanLink link;
  CanDriverConfig c = Config();
  c.timing = core::Timing::kRealtime;
  CanDriver driver(link.A(), c);
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  Feedback fb;
  // The probe's answer proved the node is there; in real time it is not handed out as a sample.
  EXPECT_EQ(driver.Read(fb, rt::MonotonicNowNs()), DriverStatus::kNoNewSample);
  inverter.Send(inverter.NextFeedback());  // 1.1 ms
  inverter.Send(inverter.NextFeedback());  // 1.2 ms
  inverter.Send(inverter.NextFeedback());  // 1.3 ms
  for (const double t_s : {1.1e-3, 1.2e-3, 1.3e-3}) {
    ASSERT_EQ(driver.Read(fb, rt::MonotonicNowNs()), DriverStatus::kOk);
    EXPECT_NEAR(fb.measurement.t_s, t_s, 1e-12);
  }
  EXPECT_EQ(driver.Read(fb, rt::MonotonicNowNs()), DriverStatus::kNoNewSample);
  EXPECT_EQ(driver.Health().samples_received, 3u);
  EXPECT_EQ(driver.Health().timeouts, 0u);
}

TEST(CanDriver, HealthCarriesTheE2eAndBusCounters) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  ASSERT_EQ(driver.Write({0.0, 0.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  link.B().Faults().corrupt_next = 1;
  link.B().Faults().corrupt_byte = 6;
  inverter.Send(inverter.NextFeedback());  // corrupted: rejected, its counter value lost
  inverter.Send(inverter.NextFeedback());  // accepted with a gap of one
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, Deadline()), DriverStatus::kOk);
  inverter.Send(inverter.NextFeedback(), 7);  // another node's
  EXPECT_EQ(driver.Read(fb, Deadline()), DriverStatus::kTimeout);
  link.A().SetState(transport::CanBusState::kErrorPassive);
  const LinkHealth h = driver.Health();
  EXPECT_EQ(h.e2e_failures, 1u);
  EXPECT_EQ(h.frames_lost, 1u);
  EXPECT_EQ(h.frames_ignored, 1u);
  EXPECT_EQ(h.bus_state, static_cast<std::uint8_t>(transport::CanBusState::kErrorPassive));
}

TEST(CanDriver, WriteAndReadDoNotAllocate) {
  test::FakeCanLink link;
  CanDriver driver(link.A(), Config());
  FakeInverter inverter(link.B());
  OpenAgainst(driver, inverter);
  ASSERT_EQ(driver.Enable(), DriverStatus::kOk);
  Feedback fb;
  for (int k = 0; k < 10; ++k) {
    DriverStatus w;
    {
      test::AllocationScope scope;
      w = driver.Write({1.0, 2.0, -3.0}, DriveModeCode::kControl);
      EXPECT_EQ(scope.allocations(), 0u);
    }
    ASSERT_EQ(w, DriverStatus::kOk);
    inverter.Answer();
    DriverStatus r;
    {
      test::AllocationScope scope;
      r = driver.Read(fb, Deadline());
      (void)driver.Health();
      EXPECT_EQ(scope.allocations(), 0u);
    }
    ASSERT_EQ(r, DriverStatus::kOk);
  }
  test::AllocationScope scope;
  EXPECT_EQ(driver.Read(fb, rt::MonotonicNowNs() + 100'000), DriverStatus::kTimeout);
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace bldc::drivers
