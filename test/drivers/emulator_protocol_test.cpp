// The emulator wire format: every frame survives a round trip bit for bit, every malformed
// frame is rejected with its own status, and random bytes never crash the decoder.

#include "bldc/wire/emulator_protocol.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace bldc::wire {
namespace {

template <std::size_t N>
std::span<const std::byte> Bytes(const std::array<std::byte, N>& a, std::size_t n = N) {
  return std::span<const std::byte>(a.data(), n);
}

bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

HelloFrame SomeHello() {
  HelloFrame h;
  h.params = core::MotorParams{0.71, 2.9e-3, 0.51, 2.1e-4};
  h.period_s = 1e-4;
  h.period_ns = 100'000;
  h.timing = core::Timing::kRealtime;
  h.noise_mode = WireNoiseMode::kAbsolute;
  h.snr_db = 17.5;
  h.sigma_i_A = 0.01;
  h.sigma_omega_rad_s = 0.2;
  h.sigma_theta_rad = 1e-3;
  h.seed = 0xDEADBEEFCAFEF00Dull;
  h.load_constant_Nm = -0.01;
  h.watchdog_ns = 20'000'000;
  h.t_s = 1.2345;
  return h;
}

CommandFrame SomeCommand() {
  CommandFrame c;
  c.sequence = 42;
  c.u_V = {12.5, -6.25, std::nextafter(0.0, 1.0)};
  c.enable = true;
  c.shutdown = false;
  c.mode = DriveModeCode::kControl;
  c.basis_sequence = 0x1122334455667788ull;
  return c;
}

SampleFrame SomeSample() {
  SampleFrame s;
  s.sequence = 123456789012ull;
  s.command_sequence = 41;
  s.measured = core::Measurement{0.0123, {1.0 / 3.0, -2.0 / 7.0, 1e-300}, 52.5, -3.75};
  s.truth = core::MotorState{{0.3, -0.25, -0.05}, 52.0, -3.7};
  s.tau_load_Nm = 0.01;
  s.u_V = {1.0, 2.0, -3.0};
  s.status = kStatusWatchdogTripped | kStatusBadCommand;
  s.flags = kSampleBridgeEnabled;
  s.service_ns = 31'415;
  s.overruns = 7;
  return s;
}

TEST(EmulatorProtocol, AHelloSurvivesARoundTripBitForBit) {
  HelloBuffer buf{};
  const HelloFrame sent = SomeHello();
  Encode(sent, buf);
  HelloFrame got;
  ASSERT_EQ(Decode(Bytes(buf), got), DecodeStatus::kOk);
  EXPECT_TRUE(SameBits(got.params.Rs_Ohm, sent.params.Rs_Ohm));
  EXPECT_TRUE(SameBits(got.params.L_H, sent.params.L_H));
  EXPECT_TRUE(SameBits(got.params.ep_Nm_A, sent.params.ep_Nm_A));
  EXPECT_TRUE(SameBits(got.params.J_kgm2, sent.params.J_kgm2));
  EXPECT_TRUE(SameBits(got.period_s, sent.period_s));
  EXPECT_EQ(got.period_ns, sent.period_ns);
  EXPECT_EQ(got.timing, sent.timing);
  EXPECT_EQ(got.noise_mode, sent.noise_mode);
  EXPECT_TRUE(SameBits(got.snr_db, sent.snr_db));
  EXPECT_TRUE(SameBits(got.sigma_i_A, sent.sigma_i_A));
  EXPECT_TRUE(SameBits(got.sigma_omega_rad_s, sent.sigma_omega_rad_s));
  EXPECT_TRUE(SameBits(got.sigma_theta_rad, sent.sigma_theta_rad));
  EXPECT_EQ(got.seed, sent.seed);
  EXPECT_TRUE(SameBits(got.load_constant_Nm, sent.load_constant_Nm));
  EXPECT_EQ(got.watchdog_ns, sent.watchdog_ns);
  EXPECT_TRUE(SameBits(got.t_s, sent.t_s));
}

TEST(EmulatorProtocol, ACommandSurvivesARoundTripIncludingEveryFlagAndMode) {
  for (const DriveModeCode mode : {DriveModeCode::kIdle, DriveModeCode::kIdentify,
                                   DriveModeCode::kControl, DriveModeCode::kFault}) {
    for (int flags = 0; flags < 4; ++flags) {
      CommandFrame sent = SomeCommand();
      sent.mode = mode;
      sent.enable = (flags & 1) != 0;
      sent.shutdown = (flags & 2) != 0;
      CommandBuffer buf{};
      Encode(sent, buf);
      CommandFrame got;
      ASSERT_EQ(Decode(Bytes(buf), got), DecodeStatus::kOk);
      EXPECT_EQ(got.sequence, sent.sequence);
      for (std::size_t k = 0; k < 3; ++k) EXPECT_TRUE(SameBits(got.u_V[k], sent.u_V[k]));
      EXPECT_EQ(got.enable, sent.enable);
      EXPECT_EQ(got.shutdown, sent.shutdown);
      EXPECT_EQ(got.mode, sent.mode);
      EXPECT_EQ(got.basis_sequence, sent.basis_sequence);
    }
  }
}

TEST(EmulatorProtocol, ASampleSurvivesARoundTripBitForBitIncludingNonFiniteValues) {
  SampleFrame sent = SomeSample();
  sent.measured.omega_rad_s = std::numeric_limits<double>::quiet_NaN();
  sent.truth.theta_rad = -std::numeric_limits<double>::infinity();
  sent.truth.i_A[2] = -0.0;
  SampleBuffer buf{};
  Encode(sent, buf);
  SampleFrame got;
  ASSERT_EQ(Decode(Bytes(buf), got), DecodeStatus::kOk);
  EXPECT_EQ(got.sequence, sent.sequence);
  EXPECT_EQ(got.command_sequence, sent.command_sequence);
  EXPECT_TRUE(SameBits(got.measured.t_s, sent.measured.t_s));
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(SameBits(got.measured.i_A[k], sent.measured.i_A[k]));
    EXPECT_TRUE(SameBits(got.truth.i_A[k], sent.truth.i_A[k]));
    EXPECT_TRUE(SameBits(got.u_V[k], sent.u_V[k]));
  }
  EXPECT_TRUE(SameBits(got.measured.omega_rad_s, sent.measured.omega_rad_s));
  EXPECT_TRUE(SameBits(got.measured.theta_rad, sent.measured.theta_rad));
  EXPECT_TRUE(SameBits(got.truth.omega_rad_s, sent.truth.omega_rad_s));
  EXPECT_TRUE(SameBits(got.truth.theta_rad, sent.truth.theta_rad));
  EXPECT_TRUE(SameBits(got.tau_load_Nm, sent.tau_load_Nm));
  EXPECT_EQ(got.status, sent.status);
  EXPECT_EQ(got.flags, sent.flags);
  EXPECT_EQ(got.service_ns, sent.service_ns);
  EXPECT_EQ(got.overruns, sent.overruns);
}

TEST(EmulatorProtocol, TheHeaderIsLittleEndianWithMagicVersionTypeLengthAndSequence) {
  CommandBuffer buf{};
  CommandFrame c = SomeCommand();
  c.sequence = 0x0102030405060708ull;
  Encode(c, buf);
  const std::uint8_t expected[kFrameHeaderBytes] = {0x42,
                                                    0x4C,
                                                    0x44,
                                                    0x45,  // "BLDE"
                                                    0x03,
                                                    0x00,  // version 3
                                                    0x02,  // kCommand
                                                    0x00,  // flags
                                                    static_cast<std::uint8_t>(kCommandFrameBytes),
                                                    0x00,
                                                    0x00,
                                                    0x00,
                                                    0x08,
                                                    0x07,
                                                    0x06,
                                                    0x05,
                                                    0x04,
                                                    0x03,
                                                    0x02,
                                                    0x01};  // sequence
  for (std::size_t k = 0; k < kFrameHeaderBytes; ++k) {
    EXPECT_EQ(std::to_integer<std::uint8_t>(buf[k]), expected[k]) << "byte " << k;
  }
  FrameHeader h;
  ASSERT_EQ(DecodeHeader(Bytes(buf), h), DecodeStatus::kOk);
  EXPECT_EQ(h.type, FrameType::kCommand);
  EXPECT_EQ(h.length_bytes, kCommandFrameBytes);
  EXPECT_EQ(h.sequence, c.sequence);
}

TEST(EmulatorProtocol, AFrameWithAnotherMagicIsRejectedAsBadMagic) {
  CommandBuffer buf{};
  Encode(SomeCommand(), buf);
  buf[0] = std::byte{0x00};
  CommandFrame got;
  EXPECT_EQ(Decode(Bytes(buf), got), DecodeStatus::kBadMagic);
  EXPECT_EQ(Decode(Bytes(buf, 2), got), DecodeStatus::kBadMagic);
  EXPECT_EQ(Decode(std::span<const std::byte>{}, got), DecodeStatus::kBadMagic);
}

TEST(EmulatorProtocol, AFrameOfAnotherProtocolVersionIsRejectedAsBadVersion) {
  SampleBuffer buf{};
  Encode(SomeSample(), buf);
  buf[4] = std::byte{0x02};  // version 2: its Sample had no stall fields
  SampleFrame got;
  EXPECT_EQ(Decode(Bytes(buf), got), DecodeStatus::kBadVersion);
  buf[4] = std::byte{0x04};
  EXPECT_EQ(Decode(Bytes(buf), got), DecodeStatus::kBadVersion);
}

TEST(EmulatorProtocol, AFrameShorterOrLongerThanItsTypeIsRejectedAsBadLength) {
  SampleBuffer buf{};
  Encode(SomeSample(), buf);
  SampleFrame got;
  EXPECT_EQ(Decode(Bytes(buf, kFrameHeaderBytes - 1), got), DecodeStatus::kBadLength);
  EXPECT_EQ(Decode(Bytes(buf, kSampleFrameBytes - 1), got), DecodeStatus::kBadLength);
  // The header's length agrees with the bytes but not with the type's size.
  std::array<std::byte, kSampleFrameBytes + 8> longer{};
  std::memcpy(longer.data(), buf.data(), buf.size());
  longer[8] = static_cast<std::byte>(longer.size());
  EXPECT_EQ(Decode(Bytes(longer), got), DecodeStatus::kBadLength);
  // The header's length disagrees with the bytes received.
  buf[8] = std::byte{0x10};
  EXPECT_EQ(Decode(Bytes(buf), got), DecodeStatus::kBadLength);
}

TEST(EmulatorProtocol, AnUnknownTypeOrAnotherTypeThanExpectedIsRejectedAsBadType) {
  CommandBuffer buf{};
  Encode(SomeCommand(), buf);
  SampleFrame as_sample;
  HelloFrame as_hello;
  EXPECT_EQ(Decode(Bytes(buf), as_sample), DecodeStatus::kBadType);
  EXPECT_EQ(Decode(Bytes(buf), as_hello), DecodeStatus::kBadType);
  for (const std::uint8_t t : {std::uint8_t{0}, std::uint8_t{4}, std::uint8_t{0xFF}}) {
    buf[6] = std::byte{t};
    FrameHeader h;
    EXPECT_EQ(DecodeHeader(Bytes(buf), h), DecodeStatus::kBadType) << int{t};
  }
}

TEST(EmulatorProtocol, OutOfRangeEnumsAndReservedBitsAreRejectedAsBadField) {
  CommandFrame c;
  {
    CommandBuffer buf{};
    Encode(SomeCommand(), buf);
    buf[7] = std::byte{0x01};  // header flags are reserved
    EXPECT_EQ(Decode(Bytes(buf), c), DecodeStatus::kBadField);
  }
  {
    CommandBuffer buf{};
    Encode(SomeCommand(), buf);
    buf[kFrameHeaderBytes + 25] = std::byte{4};  // mode 4 does not exist
    EXPECT_EQ(Decode(Bytes(buf), c), DecodeStatus::kBadField);
  }
  {
    CommandBuffer buf{};
    Encode(SomeCommand(), buf);
    buf[kFrameHeaderBytes + 24] = std::byte{0x08};  // unknown command flag
    EXPECT_EQ(Decode(Bytes(buf), c), DecodeStatus::kBadField);
  }
  {
    CommandBuffer buf{};
    Encode(SomeCommand(), buf);
    buf[kFrameHeaderBytes + 31] = std::byte{0x01};  // padding
    EXPECT_EQ(Decode(Bytes(buf), c), DecodeStatus::kBadField);
  }
  {
    HelloBuffer buf{};
    Encode(SomeHello(), buf);
    buf[kFrameHeaderBytes + 48] = std::byte{2};  // timing 2 does not exist
    HelloFrame h;
    EXPECT_EQ(Decode(Bytes(buf), h), DecodeStatus::kBadField);
  }
  {
    HelloBuffer buf{};
    Encode(SomeHello(), buf);
    buf[kFrameHeaderBytes + 49] = std::byte{3};  // noise mode 3 does not exist
    HelloFrame h;
    EXPECT_EQ(Decode(Bytes(buf), h), DecodeStatus::kBadField);
  }
  {
    SampleBuffer buf{};
    Encode(SomeSample(), buf);
    buf[kFrameHeaderBytes + 128] = std::byte{0x80};  // unknown status bit
    SampleFrame s;
    EXPECT_EQ(Decode(Bytes(buf), s), DecodeStatus::kBadField);
  }
  {
    SampleBuffer buf{};
    Encode(SomeSample(), buf);
    buf[kFrameHeaderBytes + 132] = std::byte{0x04};  // unknown info flag
    SampleFrame s;
    EXPECT_EQ(Decode(Bytes(buf), s), DecodeStatus::kBadField);
  }
  {
    SampleFrame sent = SomeSample();
    sent.flags = kSampleBridgeEnabled;  // no kSampleAfterStall, yet a held time
    sent.stall_ns = 5;
    SampleBuffer buf{};
    Encode(sent, buf);
    SampleFrame s;
    EXPECT_EQ(Decode(Bytes(buf), s), DecodeStatus::kBadField);
  }
  {
    HelloFrame sent = SomeHello();
    sent.stall_absorb_ns = 300'000;
    sent.stall_limit_ns = 200'000;  // a limit below the bound
    HelloBuffer buf{};
    Encode(sent, buf);
    HelloFrame h;
    EXPECT_EQ(Decode(Bytes(buf), h), DecodeStatus::kBadField);
  }
}

TEST(EmulatorProtocol, TheStallFieldsSurviveARoundTrip) {
  HelloFrame hello = SomeHello();
  hello.stall_absorb_ns = 200'000;
  hello.stall_limit_ns = 2'000'000'000;
  HelloBuffer hb{};
  Encode(hello, hb);
  HelloFrame h;
  ASSERT_EQ(Decode(Bytes(hb), h), DecodeStatus::kOk);
  EXPECT_EQ(h.stall_absorb_ns, hello.stall_absorb_ns);
  EXPECT_EQ(h.stall_limit_ns, hello.stall_limit_ns);
  SampleFrame sent = SomeSample();
  sent.flags = kSampleBridgeEnabled | kSampleAfterStall;
  sent.stall_ns = 98'765'432;
  sent.stalls_absorbed = 17;
  SampleBuffer sb{};
  Encode(sent, sb);
  SampleFrame got;
  ASSERT_EQ(Decode(Bytes(sb), got), DecodeStatus::kOk);
  EXPECT_EQ(got.flags, sent.flags);
  EXPECT_EQ(got.stall_ns, sent.stall_ns);
  EXPECT_EQ(got.stalls_absorbed, sent.stalls_absorbed);
}

TEST(EmulatorProtocol, ARejectedDecodeLeavesTheOutputUntouched) {
  SampleBuffer buf{};
  Encode(SomeSample(), buf);
  buf[4] = std::byte{0x09};
  SampleFrame got;
  got.sequence = 777;
  ASSERT_NE(Decode(Bytes(buf), got), DecodeStatus::kOk);
  EXPECT_EQ(got.sequence, 777u);
}

TEST(EmulatorProtocol, SeededRandomBytesAndBitFlipsNeverCrashAndAreMostlyRejected) {
  std::mt19937_64 rng(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> size(0, kMaxFrameBytes + 16);
  std::vector<std::byte> noise(kMaxFrameBytes + 16);
  int accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const std::size_t n = size(rng);
    for (std::size_t k = 0; k < n; ++k) noise[k] = static_cast<std::byte>(byte(rng));
    const std::span<const std::byte> bytes(noise.data(), n);
    HelloFrame h;
    CommandFrame c;
    SampleFrame s;
    FrameHeader hd;
    accepted += Decode(bytes, h) == DecodeStatus::kOk;
    accepted += Decode(bytes, c) == DecodeStatus::kOk;
    accepted += Decode(bytes, s) == DecodeStatus::kOk;
    accepted += DecodeHeader(bytes, hd) == DecodeStatus::kOk;
  }
  EXPECT_EQ(accepted, 0) << "pure noise has a 2^-48 chance per try of a valid magic+version";

  // Valid frames with one flipped bit: decoding stays in bounds; a flip in the header is caught.
  SampleBuffer valid{};
  Encode(SomeSample(), valid);
  std::uniform_int_distribution<std::size_t> bit(0, kSampleFrameBytes * 8 - 1);
  for (int trial = 0; trial < 5000; ++trial) {
    SampleBuffer flipped = valid;
    const std::size_t b = bit(rng);
    flipped[b / 8] ^= static_cast<std::byte>(1u << (b % 8));
    SampleFrame s;
    const DecodeStatus st = Decode(Bytes(flipped), s);
    const bool in_checked_header = b / 8 < 12;  // magic, version, type, flags, length
    if (in_checked_header) {
      EXPECT_NE(st, DecodeStatus::kOk) << "bit " << b;
    }
  }
}

TEST(EmulatorProtocol, EveryStatusHasAName) {
  for (const DecodeStatus s :
       {DecodeStatus::kOk, DecodeStatus::kBadMagic, DecodeStatus::kBadVersion,
        DecodeStatus::kBadLength, DecodeStatus::kBadType, DecodeStatus::kBadField}) {
    EXPECT_NE(std::string(ToString(s)), "unknown DecodeStatus");
  }
  EXPECT_EQ(core::ToString(core::Timing::kLockstep), "lockstep");
  EXPECT_EQ(core::ToString(core::Timing::kRealtime), "realtime");
}

}  // namespace
}  // namespace bldc::wire
