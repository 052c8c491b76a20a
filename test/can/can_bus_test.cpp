#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <stdexcept>
#include <string>

#include "../support/fake_can_bus.hpp"
#include "bldc/transport/can_socket_bus.hpp"

namespace bldc::transport {
namespace {

wire::CanFrame FdFrame(std::uint32_t id, std::uint8_t first) {
  wire::CanFrame f{};
  f.id = id;
  f.fd = true;
  f.len = 16;
  f.data[0] = first;
  return f;
}

TEST(FakeCanBus, DeliversWhatOneEndSendsToTheOtherEndStampedWithTheSendTime) {
  test::FakeCanLink link;
  link.SetNow(1'000);
  ASSERT_EQ(link.A().Send(FdFrame(0x101, 7), 0), CanStatus::kOk);
  wire::CanFrame got{};
  ASSERT_EQ(link.B().Receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x101u);
  EXPECT_EQ(got.data[0], 7);
  EXPECT_EQ(got.rx_timestamp_ns, 1'000);
  EXPECT_EQ(link.A().Receive(got, 0), CanStatus::kTimeout);
  EXPECT_EQ(link.B().Receive(got, 0), CanStatus::kTimeout);
}

TEST(FakeCanBus, DropsDuplicatesCorruptsAndDelaysFramesAsPlanned) {
  test::FakeCanLink link;
  wire::CanFrame got{};
  link.A().Faults().drop_next = 1;
  ASSERT_EQ(link.A().Send(FdFrame(0x101, 1), 0), CanStatus::kOk);
  EXPECT_EQ(link.B().Receive(got, 0), CanStatus::kTimeout);

  link.A().Faults().duplicate_next = 1;
  ASSERT_EQ(link.A().Send(FdFrame(0x101, 2), 0), CanStatus::kOk);
  EXPECT_EQ(link.B().Receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(link.B().Receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.data[0], 2);
  EXPECT_EQ(link.B().Receive(got, 0), CanStatus::kTimeout);

  link.A().Faults().corrupt_next = 1;
  link.A().Faults().corrupt_byte = 0;
  link.A().Faults().corrupt_mask = 0x80;
  ASSERT_EQ(link.A().Send(FdFrame(0x101, 3), 0), CanStatus::kOk);
  ASSERT_EQ(link.B().Receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.data[0], 0x83);

  link.A().Faults().delay_ns = 500;
  link.SetNow(10'000);
  ASSERT_EQ(link.A().Send(FdFrame(0x101, 4), 0), CanStatus::kOk);
  EXPECT_EQ(link.B().Receive(got, 0), CanStatus::kTimeout);
  link.SetNow(10'500);
  ASSERT_EQ(link.B().Receive(got, 0), CanStatus::kOk);
  EXPECT_EQ(got.rx_timestamp_ns, 10'000);
}

TEST(FakeCanBus, ReportsBusOffOnSendAndReceiveAndCountsTheRestart) {
  test::FakeCanLink link;
  link.A().SetState(CanBusState::kBusOff);
  wire::CanFrame got{};
  EXPECT_EQ(link.A().Send(FdFrame(0x101, 1), 0), CanStatus::kBusOff);
  EXPECT_EQ(link.A().Receive(got, 0), CanStatus::kBusOff);
  link.A().SetState(CanBusState::kErrorActive);
  EXPECT_EQ(link.A().Send(FdFrame(0x101, 1), 0), CanStatus::kOk);
  EXPECT_EQ(link.A().Counters().bus_off_events, 1u);
  EXPECT_EQ(link.A().Counters().restarts, 1u);
}

TEST(FakeCanBus, RejectsAClassicFrameLongerThanEightBytes) {
  test::FakeCanLink link;
  wire::CanFrame f = FdFrame(0x101, 1);
  f.fd = false;
  EXPECT_EQ(link.A().Send(f, 0), CanStatus::kInvalidFrame);
  f.fd = true;
  f.len = 13;
  EXPECT_EQ(link.A().Send(f, 0), CanStatus::kInvalidFrame);
}

TEST(SocketCanBus, FailsWithAClearMessageWhenTheKernelOrInterfaceIsMissing) {
  const int probe = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  const int err = errno;
  if (probe >= 0) ::close(probe);
  const std::array<std::uint32_t, 1> ids{0x181};
  try {
    SocketCanBus bus("bldcnocan0", ids);
    FAIL() << "opened a CAN interface that does not exist";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (probe < 0 && err == EAFNOSUPPORT) {
      EXPECT_NE(what.find("this kernel has no SocketCAN (AF_CAN)"), std::string::npos) << what;
    } else {
      EXPECT_NE(what.find("no CAN interface 'bldcnocan0'"), std::string::npos) << what;
    }
  }
  if (probe >= 0) GTEST_SKIP() << "this kernel has AF_CAN; checked the missing-interface message";
}

}  // namespace
}  // namespace bldc::transport
