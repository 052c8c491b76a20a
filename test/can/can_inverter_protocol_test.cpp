#include "bldc/wire/can_inverter_protocol.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "../support/fake_can_bus.hpp"

namespace bldc::wire {
namespace {

constexpr std::uint8_t kNode = 3;
constexpr std::int64_t kMaxAge_ns = 200'000;

InverterFeedback SomeFeedback(std::uint8_t counter) {
  InverterFeedback m{};
  m.alive_counter = counter;
  m.bridge_enabled = true;
  m.i_A = {1.23, -4.56, 3.33};
  m.theta_rad = 2.5;
  m.omega_rad_s = -1234.567;
  m.bus_V = 48.12;
  m.u_V = {12.34, -24.0, 11.66};
  m.status = 0x00010004u;
  m.sample_time_us = 4'000'000'123u;
  return m;
}

InverterCommand SomeCommand(std::uint8_t counter) {
  InverterCommand m{};
  m.alive_counter = counter;
  m.enable = true;
  m.mode = DriveModeCode::kControl;
  m.u_V = {10.5, -20.25, 9.75};
  m.basis_time_us = 0xDEAD'BEEFu;
  return m;
}

TEST(CanInverterProtocol, CommandRoundTripsWithinTheTenMillivoltStep) {
  CanFrame f{};
  ASSERT_EQ(Encode(SomeCommand(42), kNode, f), CanCodecStatus::kOk);
  EXPECT_EQ(f.id, 0x103u);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.len, 16);
  InverterCommand got{};
  ASSERT_EQ(Decode(f, kNode, got), CanCodecStatus::kOk);
  EXPECT_EQ(got.alive_counter, 42);
  EXPECT_TRUE(got.enable);
  EXPECT_EQ(got.mode, DriveModeCode::kControl);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(got.u_V[k], SomeCommand(0).u_V[k], 0.005);
  EXPECT_EQ(got.basis_time_us, 0xDEAD'BEEFu);
  EXPECT_EQ(f.data[12], 0xEF);  // little-endian at bytes 12..15
  EXPECT_EQ(f.data[15], 0xDE);
}

TEST(CanInverterProtocol, FeedbackRoundTripsEveryFieldWithinItsScale) {
  CanFrame f{};
  const InverterFeedback sent = SomeFeedback(7);
  ASSERT_EQ(Encode(sent, kNode, f), CanCodecStatus::kOk);
  EXPECT_EQ(f.id, 0x183u);
  EXPECT_EQ(f.len, 32);
  InverterFeedback got{};
  ASSERT_EQ(Decode(f, kNode, got), CanCodecStatus::kOk);
  EXPECT_EQ(got.alive_counter, 7);
  EXPECT_TRUE(got.bridge_enabled);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(got.i_A[k], sent.i_A[k], 0.005);
    EXPECT_NEAR(got.u_V[k], sent.u_V[k], 0.005);
  }
  EXPECT_NEAR(got.theta_rad, sent.theta_rad, kThetaScale_rad);
  EXPECT_NEAR(got.omega_rad_s, sent.omega_rad_s, 0.0005);
  EXPECT_NEAR(got.bus_V, sent.bus_V, 0.005);
  EXPECT_EQ(got.status, sent.status);
  EXPECT_EQ(got.sample_time_us, sent.sample_time_us);
}

TEST(CanInverterProtocol, FeedbackWrapsANegativeOrLargeAngleIntoZeroToTwoPi) {
  InverterFeedback m = SomeFeedback(0);
  m.theta_rad = -0.5;
  CanFrame f{};
  ASSERT_EQ(Encode(m, kNode, f), CanCodecStatus::kOk);
  InverterFeedback got{};
  ASSERT_EQ(Decode(f, kNode, got), CanCodecStatus::kOk);
  EXPECT_NEAR(got.theta_rad, 2.0 * M_PI - 0.5, kThetaScale_rad);
}

TEST(CanInverterProtocol, HeartbeatAndFaultRoundTrip) {
  CanFrame f{};
  ASSERT_EQ(Encode(InverterHeartbeat{9, 2, 123456}, kNode, f), CanCodecStatus::kOk);
  EXPECT_EQ(f.id, 0x703u);
  EXPECT_EQ(f.len, 8);
  InverterHeartbeat hb{};
  ASSERT_EQ(Decode(f, kNode, hb), CanCodecStatus::kOk);
  EXPECT_EQ(hb.alive_counter, 9);
  EXPECT_EQ(hb.state, 2);
  EXPECT_EQ(hb.uptime_ms, 123456u);
  ASSERT_EQ(Encode(InverterFault{1, 0xDEADBEEFu}, kNode, f), CanCodecStatus::kOk);
  EXPECT_EQ(f.id, 0x083u);
  InverterFault fault{};
  ASSERT_EQ(Decode(f, kNode, fault), CanCodecStatus::kOk);
  EXPECT_EQ(fault.fault_bits, 0xDEADBEEFu);
}

TEST(CanInverterProtocol, RejectsANodeIdAboveFifteenOnEncodeAndDecode) {
  CanFrame f{};
  EXPECT_EQ(Encode(SomeCommand(0), 16, f), CanCodecStatus::kBadNodeId);
  EXPECT_EQ(Encode(SomeFeedback(0), 255, f), CanCodecStatus::kBadNodeId);
  ASSERT_EQ(Encode(SomeCommand(0), 15, f), CanCodecStatus::kOk);
  EXPECT_EQ(f.id, 0x10Fu);
  InverterCommand got{};
  EXPECT_EQ(Decode(f, 16, got), CanCodecStatus::kBadNodeId);
  E2eReceiver rx(3, kMaxAge_ns);
  EXPECT_EQ(DecodeChecked(f, 16, rx, 0, got), E2eStatus::kBadNodeId);
}

TEST(CanInverterProtocol, RejectsNonFiniteAndOutOfRangeValuesOnEncode) {
  CanFrame f{};
  InverterCommand c = SomeCommand(0);
  c.u_V[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(Encode(c, kNode, f), CanCodecStatus::kOutOfRange);
  c.u_V[1] = 400.0;
  EXPECT_EQ(Encode(c, kNode, f), CanCodecStatus::kOutOfRange);
  InverterFeedback m = SomeFeedback(0);
  m.bus_V = -1.0;
  EXPECT_EQ(Encode(m, kNode, f), CanCodecStatus::kOutOfRange);
}

TEST(CanInverterProtocol, AFrameForAnotherNodeIsRejectedAsMisaddressed) {
  CanFrame f{};
  ASSERT_EQ(Encode(SomeFeedback(1), 4, f), CanCodecStatus::kOk);
  InverterFeedback got{};
  EXPECT_EQ(Decode(f, kNode, got), CanCodecStatus::kWrongId);
  E2eReceiver rx(3, kMaxAge_ns);
  EXPECT_EQ(DecodeChecked(f, kNode, rx, 0, got), E2eStatus::kWrongDataId);
  EXPECT_EQ(rx.Counters().wrong_data_id, 1u);
}

TEST(CanInverterProtocol, AFrameWhoseIdWasRewrittenToOurNodeFailsTheDataIdCrc) {
  CanFrame f{};
  ASSERT_EQ(Encode(SomeFeedback(1), 4, f), CanCodecStatus::kOk);
  f.id = InverterCanId(InverterMessage::kFeedback, kNode);
  InverterFeedback got{};
  EXPECT_EQ(Decode(f, kNode, got), CanCodecStatus::kCrcError);
}

TEST(CanInverterProtocol, AnotherMessageTypeOrAClassicFrameIsRejected) {
  CanFrame f{};
  ASSERT_EQ(Encode(SomeCommand(1), kNode, f), CanCodecStatus::kOk);
  InverterFeedback fb{};
  EXPECT_EQ(Decode(f, kNode, fb), CanCodecStatus::kWrongId);
  f.fd = false;
  InverterCommand c{};
  EXPECT_EQ(Decode(f, kNode, c), CanCodecStatus::kWrongId);
}

/// Sends feedback frames A → B over a fake link and checks each on B.
class CanE2eOverFakeBus : public ::testing::Test {
 protected:
  E2eStatus SendAndCheck(std::uint8_t counter, std::int64_t receive_at_ns) {
    CanFrame f{};
    EXPECT_EQ(Encode(SomeFeedback(counter), kNode, f), CanCodecStatus::kOk);
    EXPECT_EQ(link_.A().Send(f, 0), transport::CanStatus::kOk);
    return ReceiveAndCheck(receive_at_ns);
  }
  E2eStatus ReceiveAndCheck(std::int64_t receive_at_ns) {
    link_.SetNow(receive_at_ns);
    CanFrame got{};
    if (link_.B().Receive(got, 0) != transport::CanStatus::kOk)
      return E2eStatus::kStale;  // nothing came
    InverterFeedback fb{};
    return DecodeChecked(got, kNode, rx_, receive_at_ns, fb);
  }
  test::FakeCanLink link_;
  E2eReceiver rx_{3, kMaxAge_ns};
};

TEST_F(CanE2eOverFakeBus, InOrderFramesAreOkAndTheCounterWrapsAt256) {
  EXPECT_EQ(SendAndCheck(254, 0), E2eStatus::kOk);
  EXPECT_EQ(SendAndCheck(255, 0), E2eStatus::kOk);
  EXPECT_EQ(SendAndCheck(0, 0), E2eStatus::kOk);
  EXPECT_EQ(rx_.Counters().ok, 3u);
}

TEST_F(CanE2eOverFakeBus, ADroppedFrameIsCountedAsLostAndTheNextIsStillUsable) {
  EXPECT_EQ(SendAndCheck(1, 0), E2eStatus::kOk);
  link_.A().Faults().drop_next = 1;
  CanFrame f{};
  ASSERT_EQ(Encode(SomeFeedback(2), kNode, f), CanCodecStatus::kOk);
  ASSERT_EQ(link_.A().Send(f, 0), transport::CanStatus::kOk);
  EXPECT_EQ(SendAndCheck(3, 0), E2eStatus::kOkSomeLost);
  EXPECT_EQ(rx_.Counters().lost_frames, 1u);
}

TEST_F(CanE2eOverFakeBus, ACounterJumpBeyondMaxDeltaIsAWrongSequenceAndNotUsable) {
  EXPECT_EQ(SendAndCheck(1, 0), E2eStatus::kOk);
  EXPECT_EQ(SendAndCheck(10, 0), E2eStatus::kWrongSequence);
  EXPECT_FALSE(IsUsable(E2eStatus::kWrongSequence));
  EXPECT_EQ(SendAndCheck(11, 0), E2eStatus::kOk);
  EXPECT_EQ(SendAndCheck(5, 0), E2eStatus::kWrongSequence);  // went backwards
  EXPECT_EQ(rx_.Counters().wrong_sequence, 2u);
}

TEST_F(CanE2eOverFakeBus, ADuplicatedFrameIsRepeatedAndNotActedOn) {
  link_.A().Faults().duplicate_next = 1;
  EXPECT_EQ(SendAndCheck(1, 0), E2eStatus::kOk);
  EXPECT_EQ(ReceiveAndCheck(0), E2eStatus::kRepeated);
  EXPECT_EQ(rx_.Counters().repeated, 1u);
}

TEST_F(CanE2eOverFakeBus, ACorruptedByteInAnyPositionIsACrcError) {
  EXPECT_EQ(SendAndCheck(1, 0), E2eStatus::kOk);
  std::uint8_t counter = 2;
  for (std::uint8_t byte = 0; byte < kFeedbackFrameBytesCan; ++byte) {
    link_.A().Faults().corrupt_next = 1;
    link_.A().Faults().corrupt_byte = byte;
    link_.A().Faults().corrupt_mask = 0x10;
    EXPECT_EQ(SendAndCheck(counter, 0), E2eStatus::kCrcError) << "byte " << int{byte};
  }
  EXPECT_EQ(rx_.Counters().crc_errors, kFeedbackFrameBytesCan);
  EXPECT_EQ(SendAndCheck(counter, 0), E2eStatus::kOk);  // a corrupt frame never moved the counter
}

TEST_F(CanE2eOverFakeBus, ADelayedFrameOlderThanMaxAgeIsStale) {
  EXPECT_EQ(SendAndCheck(1, 0), E2eStatus::kOk);
  link_.A().Faults().delay_ns = kMaxAge_ns + 1;
  link_.SetNow(1'000'000);
  EXPECT_EQ(SendAndCheck(2, 1'000'000 + kMaxAge_ns + 1), E2eStatus::kStale);
  EXPECT_EQ(rx_.Counters().stale, 1u);
  link_.A().Faults().delay_ns = 0;
  link_.SetNow(2'000'000);
  EXPECT_EQ(SendAndCheck(3, 2'000'000), E2eStatus::kOkSomeLost);
}

TEST(CanInverterProtocol, DecodeCheckedLeavesTheOutputUntouchedWhenTheFrameIsRejected) {
  CanFrame f{};
  ASSERT_EQ(Encode(SomeFeedback(1), kNode, f), CanCodecStatus::kOk);
  f.data[5] ^= 1;
  E2eReceiver rx(3, kMaxAge_ns);
  InverterFeedback out{};
  out.bus_V = -7.0;
  EXPECT_EQ(DecodeChecked(f, kNode, rx, 0, out), E2eStatus::kCrcError);
  EXPECT_EQ(out.bus_V, -7.0);
}

}  // namespace
}  // namespace bldc::wire
