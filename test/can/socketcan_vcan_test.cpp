// SocketCanBus and CanDriver on a real kernel CAN stack: the virtual interface vcan0 (label
// socketcan). Hosts without AF_CAN or without vcan0 skip every test with the reason; with
// BLDC_REQUIRE_AF_CAN=1 (set by the SocketCanInVm ctest, which runs this under scripts/vmrun)
// they fail instead, so a VM run cannot pass by skipping.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>
#include <thread>

#include "bldc/drivers/can_driver.hpp"
#include "bldc/transport/can_socket_bus.hpp"
#include "bldc/wire/can_inverter_protocol.hpp"

namespace bldc::drivers {
namespace {

constexpr const char* kIf = "vcan0";
constexpr std::uint8_t kNode = 2;

std::int64_t NowNs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::int64_t DeadlineIn(std::int64_t ns) { return NowNs(CLOCK_MONOTONIC) + ns; }

/// Empty when AF_CAN and vcan0 are usable, else why not.
std::string WhyNoVcan() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    return std::string("this kernel has no SocketCAN (AF_CAN): ") + std::strerror(errno);
  }
  ::close(fd);
  if (::if_nametoindex(kIf) == 0) return std::string("no CAN interface '") + kIf + "'";
  return {};
}

bool Required() {
  const char* v = std::getenv("BLDC_REQUIRE_AF_CAN");
  return v != nullptr && std::string(v) == "1";
}

#define BLDC_REQUIRE_VCAN()                                                        \
  do {                                                                             \
    const std::string why = WhyNoVcan();                                           \
    if (!why.empty()) {                                                            \
      if (Required()) FAIL() << "BLDC_REQUIRE_AF_CAN=1 but " << why;               \
      GTEST_SKIP() << why << " (run under scripts/vmrun: ctest -R SocketCanInVm)"; \
    }                                                                              \
  } while (0)

/// ifreq ioctl on vcan0 through an AF_CAN socket; false with errno on failure.
bool IfIoctl(unsigned long request, ifreq& ifr) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  std::memset(ifr.ifr_name, 0, sizeof(ifr.ifr_name));
  std::strncpy(ifr.ifr_name, kIf, IFNAMSIZ - 1);
  const bool ok = ::ioctl(fd, request, &ifr) == 0;
  const int err = errno;
  ::close(fd);
  errno = err;
  return ok;
}

int Mtu() {
  ifreq ifr{};
  return IfIoctl(SIOCGIFMTU, ifr) ? ifr.ifr_mtu : -1;
}

/// Takes vcan0 down, sets its MTU and brings it up again (vcan changes MTU only while down).
bool SetMtu(int mtu) {
  ifreq ifr{};
  if (!IfIoctl(SIOCGIFFLAGS, ifr)) return false;
  const short up_flags = ifr.ifr_flags;
  ifr.ifr_flags = static_cast<short>(up_flags & ~IFF_UP);
  if (!IfIoctl(SIOCSIFFLAGS, ifr)) return false;
  ifr.ifr_mtu = mtu;
  const bool set = IfIoctl(SIOCSIFMTU, ifr);
  ifr.ifr_flags = static_cast<short>(up_flags | IFF_UP);
  return IfIoctl(SIOCSIFFLAGS, ifr) && set;
}

wire::CanFrame Frame(std::uint32_t id, bool fd, std::uint8_t len) {
  wire::CanFrame f{};
  f.id = id;
  f.fd = fd;
  f.brs = fd;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

TEST(SocketCanVcan, OpensTheInterface) {
  BLDC_REQUIRE_VCAN();
  transport::SocketCanBus bus(kIf, {});
  EXPECT_EQ(bus.State(), transport::CanBusState::kErrorActive);
  EXPECT_EQ(bus.Counters().tx_frames, 0u);
  EXPECT_THROW(transport::SocketCanBus("bldcnocan0", {}), std::runtime_error);
}

TEST(SocketCanVcan, AnFdFrameArrivesOnASecondBusWithItsKernelTimestamp) {
  BLDC_REQUIRE_VCAN();
  ASSERT_EQ(Mtu(), static_cast<int>(CANFD_MTU)) << "vcan0 must be CAN FD (vmrun --mtu 72)";
  transport::SocketCanBus tx(kIf, {});
  transport::SocketCanBus rx(kIf, {});
  ASSERT_TRUE(tx.FdEnabled());
  ASSERT_TRUE(rx.FdEnabled());
  const std::int64_t before = NowNs(CLOCK_REALTIME);
  const wire::CanFrame sent = Frame(0x123, true, 64);
  ASSERT_EQ(tx.Send(sent, DeadlineIn(100'000'000)), transport::CanStatus::kOk);
  wire::CanFrame got{};
  ASSERT_EQ(rx.Receive(got, DeadlineIn(1'000'000'000)), transport::CanStatus::kOk);
  const std::int64_t after = NowNs(CLOCK_REALTIME);
  EXPECT_EQ(got.id, 0x123u);
  EXPECT_TRUE(got.fd);
  EXPECT_TRUE(got.brs);
  EXPECT_FALSE(got.extended);
  ASSERT_EQ(got.len, 64);
  for (std::uint8_t i = 0; i < 64; ++i) EXPECT_EQ(got.data[i], sent.data[i]) << int{i};
  EXPECT_GE(got.rx_timestamp_ns, before);
  EXPECT_LE(got.rx_timestamp_ns, after);
  EXPECT_EQ(tx.Counters().tx_frames, 1u);
  EXPECT_EQ(rx.Counters().rx_frames, 1u);
  // A socket does not get its own frames back (no CAN_RAW_RECV_OWN_MSGS).
  EXPECT_EQ(tx.Receive(got, DeadlineIn(20'000'000)), transport::CanStatus::kTimeout);
}

TEST(SocketCanVcan, AClassicOnlyInterfaceCarriesClassicFramesAndRefusesFdFrames) {
  BLDC_REQUIRE_VCAN();
  const int old_mtu = Mtu();
  if (old_mtu != static_cast<int>(CAN_MTU)) {
    ASSERT_TRUE(SetMtu(CAN_MTU)) << "cannot set vcan0 mtu 16 (need CAP_NET_ADMIN): "
                                 << std::strerror(errno);
  }
  struct Restore {
    int mtu;
    ~Restore() {
      if (mtu != static_cast<int>(CAN_MTU)) SetMtu(mtu);
    }
  } restore{old_mtu};
  ASSERT_EQ(Mtu(), static_cast<int>(CAN_MTU));
  transport::SocketCanBus tx(kIf, {});
  transport::SocketCanBus rx(kIf, {});
  const wire::CanFrame classic = Frame(0x181, false, 8);
  ASSERT_EQ(tx.Send(classic, DeadlineIn(100'000'000)), transport::CanStatus::kOk);
  wire::CanFrame got{};
  ASSERT_EQ(rx.Receive(got, DeadlineIn(1'000'000'000)), transport::CanStatus::kOk);
  EXPECT_FALSE(got.fd);
  EXPECT_EQ(got.id, 0x181u);
  EXPECT_EQ(got.len, 8);
  EXPECT_EQ(got.data[7], classic.data[7]);
  // The kernel refuses a CAN FD frame on a 16-byte MTU interface; nothing reaches rx.
  EXPECT_NE(tx.Send(Frame(0x182, true, 16), DeadlineIn(100'000'000)), transport::CanStatus::kOk);
  EXPECT_EQ(rx.Receive(got, DeadlineIn(50'000'000)), transport::CanStatus::kTimeout);
}

TEST(SocketCanVcan, TheIdFilterDropsOtherIds) {
  BLDC_REQUIRE_VCAN();
  transport::SocketCanBus tx(kIf, {});
  const std::array<std::uint32_t, 2> ids{0x201, 0x202};
  transport::SocketCanBus rx(kIf, ids);
  for (const std::uint32_t id : {0x200u, 0x201u, 0x7FFu, 0x202u, 0x203u}) {
    ASSERT_EQ(tx.Send(Frame(id, false, 4), DeadlineIn(100'000'000)), transport::CanStatus::kOk)
        << id;
  }
  // An extended frame whose low bits match is dropped too.
  wire::CanFrame ext = Frame(0x201, false, 4);
  ext.extended = true;
  ASSERT_EQ(tx.Send(ext, DeadlineIn(100'000'000)), transport::CanStatus::kOk);
  wire::CanFrame got{};
  ASSERT_EQ(rx.Receive(got, DeadlineIn(1'000'000'000)), transport::CanStatus::kOk);
  EXPECT_EQ(got.id, 0x201u);
  EXPECT_FALSE(got.extended);
  ASSERT_EQ(rx.Receive(got, DeadlineIn(1'000'000'000)), transport::CanStatus::kOk);
  EXPECT_EQ(got.id, 0x202u);
  EXPECT_EQ(rx.Receive(got, DeadlineIn(50'000'000)), transport::CanStatus::kTimeout);
}

TEST(SocketCanVcan, CanDriverRoundTripsWithAnInverterThread) {
  BLDC_REQUIRE_VCAN();
  ASSERT_EQ(Mtu(), static_cast<int>(CANFD_MTU)) << "vcan0 must be CAN FD (vmrun --mtu 72)";
  transport::SocketCanBus drive_bus(kIf, {});
  transport::SocketCanBus inverter_bus(kIf, {});
  std::atomic<bool> stop{false};
  std::atomic<int> answered{0};
  // The inverter: answers every Command for kNode with a Feedback echoing its voltages.
  std::thread inverter([&] {
    std::uint8_t counter = 0;
    std::uint32_t sample_time_us = 5'000;
    while (!stop.load()) {
      wire::CanFrame f{};
      if (inverter_bus.Receive(f, DeadlineIn(10'000'000)) != transport::CanStatus::kOk) continue;
      wire::InverterCommand cmd{};
      if (Decode(f, kNode, cmd) != wire::CanCodecStatus::kOk) continue;
      wire::InverterFeedback m{};
      m.alive_counter = counter++;
      m.bridge_enabled = cmd.enable;
      m.i_A = {2.0, -1.0, -1.0};
      m.theta_rad = 0.5;
      m.omega_rad_s = 100.0;
      m.bus_V = 48.0;
      m.u_V = cmd.u_V;
      m.sample_time_us = sample_time_us;
      sample_time_us += 100;
      wire::CanFrame out{};
      if (Encode(m, kNode, out) != wire::CanCodecStatus::kOk) continue;
      if (inverter_bus.Send(out, DeadlineIn(10'000'000)) == transport::CanStatus::kOk) ++answered;
    }
  });

  CanDriverConfig config;
  config.node_id = kNode;
  config.reply_timeout_ns = 500'000'000;  // generous: the VM runs under TCG
  config.watchdog_ns = 0;
  CanDriver driver(drive_bus, config);
  driver.Open();
  ASSERT_EQ(driver.Enable(), DriverStatus::kOk);
  constexpr int kRounds = 20;
  int ok = 0;
  for (int k = 0; k < kRounds; ++k) {
    const double u = 0.5 * k;
    ASSERT_EQ(driver.Write({u, -u, 0.0}, DriveModeCode::kControl), DriverStatus::kOk);
    Feedback fb;
    const DriverStatus s = driver.Read(fb, DeadlineIn(1'000'000'000));
    EXPECT_EQ(s, DriverStatus::kOk) << "round " << k;
    if (s != DriverStatus::kOk) continue;
    ++ok;
    EXPECT_NEAR(fb.measurement.i_A[0], 2.0, 0.005);
    EXPECT_NEAR(fb.measurement.omega_rad_s, 100.0, 0.001);
    EXPECT_TRUE(fb.measurement.u_applied_valid);
    EXPECT_NEAR(fb.measurement.u_applied_V[0], u, 0.005);
    EXPECT_NEAR(fb.measurement.u_applied_V[1], -u, 0.005);
    EXPECT_EQ(fb.peer_status, 0u);
  }
  stop = true;
  inverter.join();
  EXPECT_EQ(ok, kRounds);
  EXPECT_EQ(answered.load(), kRounds + 1);  // and Open()'s probe
  const LinkHealth h = driver.Health();
  EXPECT_TRUE(h.connected);
  EXPECT_EQ(h.commands_sent, static_cast<std::uint64_t>(kRounds + 1));
  EXPECT_EQ(h.samples_received, static_cast<std::uint64_t>(kRounds));
  EXPECT_EQ(driver.Stats().round_trips, static_cast<std::uint64_t>(kRounds + 1));
  EXPECT_EQ(driver.Stats().e2e_failures, 0u);
}

}  // namespace
}  // namespace bldc::drivers
