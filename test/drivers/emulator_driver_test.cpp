// EmulatorDriver against a scripted fake emulator on a real socket: the Hello, lockstep
// sequencing and its errors, the polled real-time mode, link loss, and no allocation in the
// real-time calls.

#include "bldc/drivers/emulator_driver.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "../support/alloc_counter.hpp"
#include "bldc/rt/clock.hpp"

namespace bldc::drivers {
namespace {

using rt::kNsPerMs;
using rt::MonotonicNowNs;

/// The emulator's side of the link, scripted by the test on its own thread.
class FakeEmulator {
 public:
  explicit FakeEmulator(core::Timing timing, const char* tag)
      : path_("/tmp/bldc-emudrv-test-" + std::to_string(::getpid()) + "-" + tag + ".sock"),
        listener_(path_) {
    hello_.timing = timing;
    hello_.params = core::MotorParams{0.8, 3e-3, 0.5, 2.5e-4};
    hello_.period_s = 1e-4;
  }

  const std::string& Path() const { return path_; }
  wire::HelloFrame& Hello() { return hello_; }

  /// Opens driver while this side accepts and sends the Hello and the connect Sample.
  void Connect(EmulatorDriver& driver) {
    std::thread server([this] {
      if (listener_.Accept(conn_, MonotonicNowNs() + 2000 * kNsPerMs) !=
          transport::SocketStatus::kOk)
        return;
      wire::HelloBuffer h{};
      Encode(hello_, h);
      conn_.Send(h, MonotonicNowNs() + 1000 * kNsPerMs);
      // Not asserted: a driver that refuses the Hello may have closed the link already.
      conn_.Send(EncodedSample(0, 0, 0), MonotonicNowNs() + 1000 * kNsPerMs);
    });
    try {
      driver.Open();
    } catch (...) {
      server.join();
      throw;
    }
    server.join();
  }

  void SendSample(std::uint64_t sequence, std::uint64_t command_sequence,
                  std::uint32_t status = 0) {
    ASSERT_EQ(conn_.Send(EncodedSample(sequence, command_sequence, status),
                         MonotonicNowNs() + 1000 * kNsPerMs),
              transport::SocketStatus::kOk);
  }

  static wire::SampleBuffer EncodedSample(std::uint64_t sequence, std::uint64_t command_sequence,
                                          std::uint32_t status) {
    wire::SampleFrame s;
    s.sequence = sequence;
    s.command_sequence = command_sequence;
    s.measured.t_s = 1e-4 * static_cast<double>(sequence);
    s.measured.i_A = {0.1 * static_cast<double>(sequence), -0.2, 0.1};
    s.truth.omega_rad_s = 10.0 + static_cast<double>(sequence);
    s.tau_load_Nm = 0.01;
    s.u_V = {0.5, 0.0, -0.5};
    s.status = status;
    wire::SampleBuffer b{};
    Encode(s, b);
    return b;
  }

  /// Receives the next Command (fails the test if none within 1 s).
  wire::CommandFrame ReceiveCommand() {
    std::array<std::byte, wire::kMaxFrameBytes + 1> buf{};
    std::size_t n = 0;
    wire::CommandFrame c;
    EXPECT_EQ(conn_.Receive(buf, n, MonotonicNowNs() + 1000 * kNsPerMs),
              transport::SocketStatus::kOk);
    EXPECT_EQ(Decode(std::span<const std::byte>(buf.data(), n), c), wire::DecodeStatus::kOk);
    return c;
  }
  bool NothingQueued() {
    std::array<std::byte, wire::kMaxFrameBytes + 1> buf{};
    std::size_t n = 0;
    return conn_.TryReceive(buf, n) == transport::SocketStatus::kWouldBlock;
  }
  void SendRaw(std::span<const std::byte> bytes) { conn_.TrySend(bytes); }
  void Close() { conn_.Close(); }

 private:
  std::string path_;
  transport::SeqpacketListener listener_;
  transport::SeqpacketSocket conn_;
  wire::HelloFrame hello_;
};

EmulatorDriverConfig ConfigFor(const FakeEmulator& fake, bool lockstep) {
  EmulatorDriverConfig c;
  c.socket_path = fake.Path();
  c.connect_timeout_ns = 2000 * kNsPerMs;
  c.timing = lockstep ? core::Timing::kLockstep : core::Timing::kRealtime;
  return c;
}

TEST(EmulatorDriver, OpenReadsTheHelloAndExposesTheTrueParametersAndPeriod) {
  FakeEmulator fake(core::Timing::kLockstep, "hello");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  EXPECT_EQ(driver.Hello().params.Rs_Ohm, 0.8);
  EXPECT_EQ(driver.Hello().period_s, 1e-4);
  EXPECT_EQ(driver.Hello().timing, core::Timing::kLockstep);
  EXPECT_TRUE(driver.Health().connected);
  EXPECT_EQ(driver.Name(), "emulator");
}

TEST(EmulatorDriver, OpenRefusesAnEmulatorRunningTheOtherTiming) {
  FakeEmulator fake(core::Timing::kRealtime, "timing");
  EmulatorDriver driver(ConfigFor(fake, true));
  try {
    fake.Connect(driver);
    FAIL() << "accepted a real-time emulator in lockstep";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("realtime"), std::string::npos) << e.what();
  }
}

TEST(EmulatorDriver, OpenWithoutAnEmulatorThrowsNamingTheSocketPath) {
  EmulatorDriverConfig c;
  c.socket_path = "/tmp/bldc-emudrv-test-nobody.sock";
  c.connect_timeout_ns = 10 * kNsPerMs;
  EmulatorDriver driver(c);
  try {
    driver.Open();
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(c.socket_path), std::string::npos) << e.what();
  }
}

TEST(EmulatorDriver, CallsBeforeOpenReturnNotOpen) {
  EmulatorDriver driver(EmulatorDriverConfig{});
  Feedback fb;
  EXPECT_EQ(driver.Enable(), DriverStatus::kNotOpen);
  EXPECT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kNotOpen);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs()), DriverStatus::kNotOpen);
  EXPECT_FALSE(driver.Health().connected);
}

TEST(EmulatorDriver, InLockstepTheFirstReadReturnsTheConnectSampleWithTruth) {
  FakeEmulator fake(core::Timing::kLockstep, "first");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  EXPECT_EQ(fb.sequence, 0);
  EXPECT_TRUE(fb.has_truth);
  EXPECT_EQ(fb.truth.omega_rad_s, 10.0);
  EXPECT_EQ(fb.tau_load_Nm, 0.01);
  EXPECT_GT(fb.sample_utime, 0);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kNoNewSample);
}

TEST(EmulatorDriver, InLockstepEachWriteIsAnsweredByTheSampleCarryingItsSequence) {
  FakeEmulator fake(core::Timing::kLockstep, "lockstep");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);

  // Disabled: the command carries zero voltage and no enable flag.
  ASSERT_EQ(driver.Write({5.0, -5.0, 0.0}, DriveModeCode::kIdle), DriverStatus::kOk);
  wire::CommandFrame c = fake.ReceiveCommand();
  EXPECT_EQ(c.sequence, 1u);
  EXPECT_FALSE(c.enable);
  EXPECT_EQ(c.u_V[0], 0.0);
  fake.SendSample(1, 1);
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  EXPECT_EQ(fb.sequence, 1);

  ASSERT_EQ(driver.Enable(), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({5.0, -5.0, 0.25}, DriveModeCode::kIdentify), DriverStatus::kOk);
  c = fake.ReceiveCommand();
  EXPECT_EQ(c.sequence, 2u);
  EXPECT_TRUE(c.enable);
  EXPECT_EQ(c.mode, DriveModeCode::kIdentify);
  EXPECT_EQ(c.u_V[2], 0.25);
  fake.SendSample(2, 2);
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  EXPECT_EQ(fb.sequence, 2);
  EXPECT_DOUBLE_EQ(fb.measurement.i_A[0], 0.2);
  EXPECT_TRUE(fb.measurement.u_applied_valid);
  EXPECT_EQ(fb.measurement.u_applied_V[2], -0.5) << "the emulator's applied voltage, not ours";

  const LinkHealth h = driver.Health();
  EXPECT_EQ(h.commands_sent, 2u);
  EXPECT_EQ(h.samples_received, 3u);
  EXPECT_TRUE(h.enabled);
  EXPECT_GT(h.round_trip_last_us, 0.0);
  EXPECT_EQ(driver.Stats().round_trips, 2u);
}

TEST(EmulatorDriver, InLockstepAReplyWithAnotherSequenceIsAProtocolError) {
  FakeEmulator fake(core::Timing::kLockstep, "wrongseq");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kOk);
  fake.ReceiveCommand();
  fake.SendSample(1, 7);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kProtocolError);
  EXPECT_EQ(driver.Health().protocol_errors, 1u);
}

TEST(EmulatorDriver, InLockstepAGarbledReplyIsAProtocolError) {
  FakeEmulator fake(core::Timing::kLockstep, "garbled");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kOk);
  fake.ReceiveCommand();
  const std::array<std::byte, 8> junk{};
  fake.SendRaw(junk);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kProtocolError);
}

TEST(EmulatorDriver, InLockstepNoReplyByTheDeadlineIsATimeout) {
  FakeEmulator fake(core::Timing::kLockstep, "timeout");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kOk);
  const std::int64_t start = MonotonicNowNs();
  EXPECT_EQ(driver.Read(fb, start + 3 * kNsPerMs), DriverStatus::kTimeout);
  EXPECT_GE(MonotonicNowNs() - start, 3 * kNsPerMs);
  EXPECT_EQ(driver.Health().timeouts, 1u);
}

TEST(EmulatorDriver, APeerThatClosesMakesEveryLaterCallReturnLinkLost) {
  FakeEmulator fake(core::Timing::kLockstep, "closed");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kOk);
  fake.Close();
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kLinkLost);
  EXPECT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kLinkLost);
  EXPECT_EQ(driver.Enable(), DriverStatus::kLinkLost);
  EXPECT_FALSE(driver.Health().connected);
}

TEST(EmulatorDriver, ANonFiniteVoltageIsRefusedAndNothingIsSent) {
  FakeEmulator fake(core::Timing::kLockstep, "nan");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  driver.Enable();
  EXPECT_EQ(driver.Write({std::numeric_limits<double>::quiet_NaN(), 0, 0}, DriveModeCode::kIdle),
            DriverStatus::kInvalidArgument);
  EXPECT_EQ(driver.Write({0, std::numeric_limits<double>::infinity(), 0}, DriveModeCode::kIdle),
            DriverStatus::kInvalidArgument);
  EXPECT_TRUE(fake.NothingQueued());
  EXPECT_EQ(driver.Health().commands_sent, 0u);
}

TEST(EmulatorDriver, APeerFaultBitIsReportedWithTheSampleFilledIn) {
  FakeEmulator fake(core::Timing::kRealtime, "fault");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kOk);
  fake.SendSample(1, 0, wire::kStatusIntegratorFailed);
  ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kPeerFault);
  EXPECT_EQ(fb.sequence, 1);
  EXPECT_EQ(fb.peer_status, wire::kStatusIntegratorFailed);
  EXPECT_EQ(driver.Stats().peer_faults, 1u);
}

TEST(EmulatorDriver, InRealTimeReadReturnsEverySampleInOrderAndCountsTheLostOnes) {
  FakeEmulator fake(core::Timing::kRealtime, "order");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  for (std::uint64_t k = 1; k <= 5; ++k) fake.SendSample(k, 0);
  Feedback fb;
  for (std::int64_t k = 0; k <= 5; ++k) {  // the connect sample, then 1..5
    ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kOk);
    EXPECT_EQ(fb.sequence, k);
  }
  EXPECT_EQ(driver.Read(fb, 0), DriverStatus::kNoNewSample);
  fake.SendSample(8, 0);  // 6 and 7 never came
  ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kOk);
  EXPECT_EQ(fb.sequence, 8);
  EXPECT_EQ(driver.Health().frames_lost, 2u);
  EXPECT_EQ(driver.Health().samples_received, 7u);
  fake.SendSample(3, 0);  // older than the last one returned: never reordered
  EXPECT_EQ(driver.Read(fb, 0), DriverStatus::kProtocolError);
  EXPECT_EQ(driver.Health().protocol_errors, 1u);
}

TEST(EmulatorDriver, InRealTimeReadWaitsForTheNextSampleUntilItsDeadline) {
  FakeEmulator fake(core::Timing::kRealtime, "wait");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kOk);
  std::int64_t start = MonotonicNowNs();
  EXPECT_EQ(driver.Read(fb, start + 3 * kNsPerMs), DriverStatus::kNoNewSample);
  EXPECT_GE(MonotonicNowNs() - start, 3 * kNsPerMs);
  std::thread sender([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    fake.SendSample(1, 0);
  });
  start = MonotonicNowNs();
  EXPECT_EQ(driver.Read(fb, start + 5000 * kNsPerMs), DriverStatus::kOk);
  EXPECT_LT(MonotonicNowNs() - start, 4000 * kNsPerMs) << "it returns when the sample comes";
  sender.join();
  EXPECT_EQ(fb.sequence, 1);
}

TEST(EmulatorDriver, InRealTimeWriteNeverBlocksAndCountsDropsWhenTheSocketIsFull) {
  FakeEmulator fake(core::Timing::kRealtime, "full");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  driver.Enable();
  int drops = 0;
  std::int64_t worst_ns = 0;
  for (int k = 0; k < 5000 && drops < 10; ++k) {
    const std::int64_t t0 = MonotonicNowNs();
    const DriverStatus s = driver.Write({1.0, 0.0, -1.0}, DriveModeCode::kControl);
    worst_ns = std::max(worst_ns, MonotonicNowNs() - t0);
    if (s == DriverStatus::kTimeout) {
      ++drops;
    } else {
      ASSERT_EQ(s, DriverStatus::kOk);
    }
  }
  EXPECT_EQ(drops, 10) << "the fake never reads, so the socket must fill";
  EXPECT_EQ(driver.Stats().send_drops, 10u);
  EXPECT_LT(worst_ns, 5 * kNsPerMs) << "a Write must not block";
}

TEST(EmulatorDriver, InRealTimeTheRoundTripIsTakenFromTheFirstSampleThatAppliedTheCommand) {
  FakeEmulator fake(core::Timing::kRealtime, "rtt");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kOk);
  driver.Enable();
  ASSERT_EQ(driver.Write({1, 1, 1}, DriveModeCode::kControl), DriverStatus::kOk);
  fake.ReceiveCommand();
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  fake.SendSample(1, 1);
  fake.SendSample(2, 1);
  ASSERT_EQ(driver.Read(fb, 0), DriverStatus::kOk);
  EXPECT_EQ(driver.Stats().round_trips, 1u);
  EXPECT_GE(driver.Health().round_trip_last_us, 2000.0);
}

TEST(EmulatorDriver, InRealTimeDisableSendsAZeroVoltageDisabledCommandAtOnce) {
  FakeEmulator fake(core::Timing::kRealtime, "disable");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  driver.Enable();
  ASSERT_EQ(driver.Write({3, 3, 3}, DriveModeCode::kControl), DriverStatus::kOk);
  fake.ReceiveCommand();
  ASSERT_EQ(driver.Disable(), DriverStatus::kOk);
  const wire::CommandFrame c = fake.ReceiveCommand();
  EXPECT_FALSE(c.enable);
  EXPECT_EQ(c.u_V[0], 0.0);
  EXPECT_EQ(c.mode, DriveModeCode::kControl);
}

TEST(EmulatorDriver, RequestShutdownSendsTheShutdownFlag) {
  FakeEmulator fake(core::Timing::kLockstep, "shutdown");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  ASSERT_EQ(driver.RequestShutdown(MonotonicNowNs() + 1000 * kNsPerMs), DriverStatus::kOk);
  EXPECT_TRUE(fake.ReceiveCommand().shutdown);
}

TEST(EmulatorDriver, RequestShutdownWaitsForRoomInAFullSocketUntilItsDeadline) {
  FakeEmulator fake(core::Timing::kRealtime, "shutfull");
  EmulatorDriver driver(ConfigFor(fake, false));
  fake.Connect(driver);
  int sent = 0;
  while (driver.Write({0, 0, 0}, DriveModeCode::kIdle) == DriverStatus::kOk) ++sent;
  const std::int64_t start = MonotonicNowNs();
  EXPECT_EQ(driver.RequestShutdown(start + 5 * kNsPerMs), DriverStatus::kTimeout);
  EXPECT_GE(MonotonicNowNs() - start, 5 * kNsPerMs);
  std::thread reader([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    for (int k = 0; k < sent; ++k) fake.ReceiveCommand();
  });
  EXPECT_EQ(driver.RequestShutdown(MonotonicNowNs() + 1000 * kNsPerMs), DriverStatus::kOk);
  reader.join();
  EXPECT_TRUE(fake.ReceiveCommand().shutdown);
}

TEST(EmulatorDriver, WriteAndReadDoNotAllocate) {
  FakeEmulator fake(core::Timing::kLockstep, "alloc");
  EmulatorDriver driver(ConfigFor(fake, true));
  fake.Connect(driver);
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs), DriverStatus::kOk);
  driver.Enable();
  std::size_t allocations = 0;
  for (std::uint64_t k = 1; k <= 50; ++k) {
    test::AllocationScope scope;
    const DriverStatus w = driver.Write({1.0, -1.0, 0.0}, DriveModeCode::kControl);
    allocations += scope.allocations();
    ASSERT_EQ(w, DriverStatus::kOk);
    fake.ReceiveCommand();
    fake.SendSample(k, k);
    test::AllocationScope read_scope;
    const DriverStatus r = driver.Read(fb, MonotonicNowNs() + 100 * kNsPerMs);
    const LinkHealth h = driver.Health();
    allocations += read_scope.allocations();
    ASSERT_EQ(r, DriverStatus::kOk);
    ASSERT_EQ(h.samples_received, k + 1);
  }
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace bldc::drivers
