// The drive's codec (bldc::wire, double precision) against the inverter library's
// (bldc_inv, single precision, what a real inverter and the virtual one run): frames encoded by
// one decode in the other, and the same inputs encode to the same bytes wherever the two
// precisions round alike (values a quarter of a quantum off a step).

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "bldc/wire/can_inverter_protocol.hpp"
#include "bldc_inv/protocol.h"

namespace bldc::wire {
namespace {

bldc_inv_frame ToC(const CanFrame& f) {
  bldc_inv_frame out{};
  out.id = f.id;
  out.extended = f.extended;
  out.fd = f.fd;
  out.brs = f.brs;
  out.len = f.len;
  std::memcpy(out.data, f.data.data(), f.len);
  return out;
}

void ExpectSameBytes(const CanFrame& cpp, const bldc_inv_frame& c) {
  ASSERT_EQ(cpp.id, c.id);
  ASSERT_EQ(cpp.len, c.len);
  EXPECT_EQ(cpp.fd, c.fd);
  EXPECT_EQ(cpp.brs, c.brs);
  EXPECT_EQ(std::memcmp(cpp.data.data(), c.data, c.len), 0);
}

TEST(FirmwareCodec, ACommandFromTheDriveDecodesInTheLibraryWithTheSameValues) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> raw(-32768, 32767);
  for (int k = 0; k < 500; ++k) {
    InverterCommand m;
    m.alive_counter = static_cast<std::uint8_t>(k);
    m.enable = (k & 1) != 0;
    m.sync_request = (k % 7) == 0;
    m.mode = static_cast<DriveModeCode>(k % 4);
    std::int16_t r[3];
    for (std::size_t j = 0; j < 3; ++j) {
      r[j] = static_cast<std::int16_t>(raw(rng));
      m.u_V[j] = r[j] * kVoltScale_V;
    }
    m.basis_time_us = static_cast<std::uint32_t>(rng());
    const auto node = static_cast<std::uint8_t>(k % 16);
    CanFrame f{};
    ASSERT_EQ(Encode(m, node, f), CanCodecStatus::kOk);
    const bldc_inv_frame cf = ToC(f);
    bldc_inv_command c{};
    ASSERT_EQ(bldc_inv_decode_command(&cf, node, &c), BLDC_INV_CODEC_OK);
    EXPECT_EQ(c.alive_counter, m.alive_counter);
    EXPECT_EQ(c.enable, m.enable);
    EXPECT_EQ(c.sync_request, m.sync_request);
    EXPECT_EQ(c.mode, static_cast<std::uint8_t>(m.mode));
    for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(c.u_raw[j], r[j]);
    EXPECT_EQ(c.basis_time_us, m.basis_time_us);
    bldc_inv_frame back{};  // and the library's encoder writes the drive's bytes
    ASSERT_EQ(bldc_inv_encode_command(&c, node, &back), BLDC_INV_CODEC_OK);
    ExpectSameBytes(f, back);
  }
}

TEST(FirmwareCodec, FeedbackHeartbeatAndFaultEncodeToTheSameBytesInBothCodecs) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> raw(-32000, 32000);
  std::uniform_int_distribution<int> theta(0, 65535);
  std::uniform_int_distribution<int> omega(-3'000'000, 3'000'000);
  std::uniform_int_distribution<int> bus(0, 65000);
  const auto off_step = [](int r, double scale) { return (r + 0.25) * scale; };
  for (int k = 0; k < 500; ++k) {
    InverterFeedback m;
    bldc_inv_feedback c{};
    m.alive_counter = c.alive_counter = static_cast<std::uint8_t>(k);
    m.bridge_enabled = c.bridge_on = (k & 1) != 0;
    for (std::size_t j = 0; j < 3; ++j) {
      m.i_A[j] = off_step(raw(rng), kCurrentScale_A);
      m.u_V[j] = off_step(raw(rng), kVoltScale_V);
      c.i_A[j] = static_cast<float>(m.i_A[j]);
      c.u_V[j] = static_cast<float>(m.u_V[j]);
    }
    m.theta_rad = off_step(theta(rng), kThetaScale_rad);
    m.omega_rad_s = off_step(omega(rng), kOmegaScale_rad_s);
    m.bus_V = off_step(bus(rng), kVoltScale_V);
    c.theta_rad = static_cast<float>(m.theta_rad);
    c.omega_rad_s = static_cast<float>(m.omega_rad_s);
    c.bus_V = static_cast<float>(m.bus_V);
    m.status = c.status = static_cast<std::uint32_t>(rng()) & kStatusFaultMask;
    m.sample_time_us = c.sample_time_us = static_cast<std::uint32_t>(rng());
    const auto node = static_cast<std::uint8_t>(k % 16);
    CanFrame f{};
    bldc_inv_frame cf{};
    ASSERT_EQ(Encode(m, node, f), CanCodecStatus::kOk);
    ASSERT_EQ(bldc_inv_encode_feedback(&c, node, &cf), BLDC_INV_CODEC_OK);
    ExpectSameBytes(f, cf);

    InverterHeartbeat h;
    h.alive_counter = static_cast<std::uint8_t>(k);
    h.state = static_cast<std::uint8_t>(k % 4);
    h.uptime_ms = static_cast<std::uint32_t>(rng());
    const bldc_inv_heartbeat ch{h.alive_counter, h.state, h.uptime_ms};
    ASSERT_EQ(Encode(h, node, f), CanCodecStatus::kOk);
    ASSERT_EQ(bldc_inv_encode_heartbeat(&ch, node, &cf), BLDC_INV_CODEC_OK);
    ExpectSameBytes(f, cf);

    InverterFault x;
    x.alive_counter = static_cast<std::uint8_t>(k);
    x.fault_bits = static_cast<std::uint32_t>(rng());
    const bldc_inv_fault cx{x.alive_counter, x.fault_bits};
    ASSERT_EQ(Encode(x, node, f), CanCodecStatus::kOk);
    ASSERT_EQ(bldc_inv_encode_fault(&cx, node, &cf), BLDC_INV_CODEC_OK);
    ExpectSameBytes(f, cf);
  }
}

TEST(FirmwareCodec, TheLibrarysFeedbackDecodesInTheDrivesCodecWithinAQuantum) {
  bldc_inv_feedback c{};
  c.alive_counter = 9;
  c.bridge_on = true;
  c.i_A[0] = 1.234f;
  c.i_A[1] = -300.0f;
  c.theta_rad = 7.0f;  // wraps
  c.omega_rad_s = -1234.5678f;
  c.bus_V = 48.0f;
  c.u_V[2] = -12.5f;
  c.status = kStatusOverCurrent;
  c.sample_time_us = 0xFFFF'FFFFu;
  bldc_inv_frame cf{};
  ASSERT_EQ(bldc_inv_encode_feedback(&c, 3, &cf), BLDC_INV_CODEC_OK);
  CanFrame f{};
  f.id = cf.id;
  f.fd = cf.fd;
  f.brs = cf.brs;
  f.len = cf.len;
  std::memcpy(f.data.data(), cf.data, cf.len);
  InverterFeedback m;
  ASSERT_EQ(Decode(f, 3, m), CanCodecStatus::kOk);
  EXPECT_TRUE(m.bridge_enabled);
  EXPECT_NEAR(m.i_A[0], 1.234, 0.005);
  EXPECT_NEAR(m.i_A[1], -300.0, 0.005);
  EXPECT_NEAR(m.theta_rad, 7.0 - 6.283185307179586, 1e-4);
  EXPECT_NEAR(m.omega_rad_s, -1234.5678, 0.0005);
  EXPECT_NEAR(m.bus_V, 48.0, 0.005);
  EXPECT_NEAR(m.u_V[2], -12.5, 0.005);
  EXPECT_EQ(m.status, kStatusOverCurrent);
  EXPECT_EQ(m.sample_time_us, 0xFFFF'FFFFu);
}

}  // namespace
}  // namespace bldc::wire
