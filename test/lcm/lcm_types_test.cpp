// Encode/decode round trips of the bldc_lcm types through the lcm-gen C++ code, with no
// transport: every field must come back bit for bit, and the wire size must stay fixed.

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/motor_true_state_t.hpp"

namespace bldc::lcm_types {
namespace {

/// Encodes `in` into a buffer of exactly its encoded size and decodes a fresh message from it.
template <typename Message>
Message EncodeThenDecode(const Message& in) {
  const int size = in.getEncodedSize();
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(size));
  EXPECT_EQ(in.encode(buffer.data(), 0, size), size);
  Message out{};
  EXPECT_EQ(out.decode(buffer.data(), 0, size), size);
  return out;
}

bldc_lcm::identified_params_t SampleIdentifiedParams() {
  bldc_lcm::identified_params_t m{};
  m.utime = 1'734'000'000'123'457;  // beyond 2^53: must not pass through a double
  m.sample_utime = 1'734'000'000'120'001;
  m.sample_t_s = 12.3456;
  m.Rs_Ohm = 0.7031;
  m.L_H = 2.87e-3;
  m.ep_Nm_A = 0.5128;
  m.J_kgm2 = 2.03e-4;
  m.ep_over_J = 2526.1083743842365;
  m.electrical_conditioned = 1;
  m.mechanical_conditioned = 0;
  m.gram_rcond = 3.25e-7;
  return m;
}

bldc_lcm::motor_true_state_t SampleMotorTrueState() {
  bldc_lcm::motor_true_state_t m{};
  m.utime = 1'734'000'000'654'321;
  m.t_s = 1.2345;
  m.i_A[0] = 3.5;
  m.i_A[1] = -1.25;
  m.i_A[2] = -2.25;
  m.omega_rad_s = -104.71975511965977;
  m.theta_rad = 1234.5678;
  m.u_V[0] = 199.5;
  m.u_V[1] = -0.001;
  m.u_V[2] = -199.499;
  m.tau_load_Nm = 0.25;
  return m;
}

TEST(IdentifiedParamsT, EncodeThenDecodeGivesBackEveryField) {
  const auto in = SampleIdentifiedParams();
  const auto out = EncodeThenDecode(in);
  EXPECT_EQ(out.utime, in.utime);
  EXPECT_EQ(out.sample_utime, in.sample_utime);
  EXPECT_EQ(out.sample_t_s, in.sample_t_s);
  EXPECT_EQ(out.Rs_Ohm, in.Rs_Ohm);
  EXPECT_EQ(out.L_H, in.L_H);
  EXPECT_EQ(out.ep_Nm_A, in.ep_Nm_A);
  EXPECT_EQ(out.J_kgm2, in.J_kgm2);
  EXPECT_EQ(out.ep_over_J, in.ep_over_J);
  EXPECT_EQ(out.electrical_conditioned, in.electrical_conditioned);
  EXPECT_EQ(out.mechanical_conditioned, in.mechanical_conditioned);
  EXPECT_EQ(out.gram_rcond, in.gram_rcond);
}

TEST(IdentifiedParamsT, EncodedSizeIsFixedAtFingerprintPlusFields) {
  // 8-byte fingerprint + 2 int64 + 14 double + 2 boolean + 2 int8 (1 byte each) + 1 int32
  // + int8[5].
  EXPECT_EQ(SampleIdentifiedParams().getEncodedSize(), 8 + 2 * 8 + 14 * 8 + 2 * 1 + 2 * 1 + 4 + 5);
  EXPECT_EQ(bldc_lcm::identified_params_t{}.getEncodedSize(),
            SampleIdentifiedParams().getEncodedSize());
}

TEST(MotorTrueStateT, EncodeThenDecodeGivesBackEveryField) {
  const auto in = SampleMotorTrueState();
  const auto out = EncodeThenDecode(in);
  EXPECT_EQ(out.utime, in.utime);
  EXPECT_EQ(out.t_s, in.t_s);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(out.i_A[k], in.i_A[k]) << "phase " << k;
    EXPECT_EQ(out.u_V[k], in.u_V[k]) << "phase " << k;
  }
  EXPECT_EQ(out.omega_rad_s, in.omega_rad_s);
  EXPECT_EQ(out.theta_rad, in.theta_rad);
  EXPECT_EQ(out.tau_load_Nm, in.tau_load_Nm);
}

TEST(MotorTrueStateT, EncodedSizeIsFixedSoDecodingNeverAllocates) {
  // 8-byte fingerprint + 1 int64 + 10 double; fixed-size arrays only, no length fields.
  EXPECT_EQ(SampleMotorTrueState().getEncodedSize(), 8 + 8 + 10 * 8);
  EXPECT_EQ(bldc_lcm::motor_true_state_t{}.getEncodedSize(),
            SampleMotorTrueState().getEncodedSize());
}

TEST(MotorTrueStateT, DecodingATruncatedBufferFails) {
  const auto in = SampleMotorTrueState();
  const int size = in.getEncodedSize();
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(size));
  ASSERT_EQ(in.encode(buffer.data(), 0, size), size);
  bldc_lcm::motor_true_state_t out{};
  EXPECT_LT(out.decode(buffer.data(), 0, size - 1), 0);
}

TEST(MotorTrueStateT, DecodingAnotherTypesBytesFailsOnTheFingerprint) {
  const auto in = SampleIdentifiedParams();
  const int size = in.getEncodedSize();
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(size));
  ASSERT_EQ(in.encode(buffer.data(), 0, size), size);
  bldc_lcm::motor_true_state_t out{};
  EXPECT_LT(out.decode(buffer.data(), 0, size), 0);
}

}  // namespace
}  // namespace bldc::lcm_types
