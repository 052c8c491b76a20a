// Every bldc_lcm type survives a publish/subscribe round trip through an in-process LCM
// (memq://) unchanged: the received message re-encodes to the very bytes that were sent.

#include <gtest/gtest.h>

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <string>
#include <vector>

#include "bldc_lcm/command_reply_t.hpp"
#include "bldc_lcm/drive_command_t.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/drive_state_t.hpp"
#include "bldc_lcm/drive_status_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/link_stats_t.hpp"
#include "bldc_lcm/loop_stats_t.hpp"
#include "bldc_lcm/motor_true_state_t.hpp"
#include "bldc_lcm/plant_params_t.hpp"
#include "bldc_lcm/plant_samples_t.hpp"
#include "bldc_lcm/winding_temperature_t.hpp"

namespace bldc::lcm_types {
namespace {

/// The tests' one generator, seeded for repeatable runs.
std::mt19937_64& Rng() {
  static std::mt19937_64 rng(20261213);
  return rng;
}
double R() { return std::uniform_real_distribution<double>(-500.0, 500.0)(Rng()); }

template <typename A>
void FillArray(A& a) {
  if constexpr (std::is_array_v<A>) {
    for (auto& x : a) FillArray(x);
  } else if constexpr (std::is_floating_point_v<A>) {
    a = static_cast<A>(R());
  } else {
    a = static_cast<A>(Rng()() % 100);
  }
}

void Fill(bldc_lcm::drive_samples_t& m) {
  m.count = 20;
  m.first_sequence = 123456;
  FillArray(m.mode);
  FillArray(m.t_s);
  FillArray(m.i_A);
  FillArray(m.u_V);
  FillArray(m.i_ref_A);
  FillArray(m.current_integral_As);
  FillArray(m.wake_latency_us);
  FillArray(m.J_kgm2);
}
void Fill(bldc_lcm::drive_state_t& m) {
  m.mode = 2;
  m.omega_rad_s = R();
  FillArray(m.i_A);
  FillArray(m.u_V);
  m.electrical_conditioned = true;
}
void Fill(bldc_lcm::drive_status_t& m) {
  m.mode = 3;
  m.fault_code = 102;
  m.fault_name = "feedback_timeout";
  m.fault_reason = "no fresh sample for 21 periods (limit 20)";
  m.driver = "emulator";
  m.last_applied_command_seq = 7;
}
void Fill(bldc_lcm::loop_stats_t& m) {
  m.timing = "realtime";
  m.cycles = 10000;
  m.wake_latency_p99_us = R();
  m.memory_locked = true;
}
void Fill(bldc_lcm::drive_command_t& m) {
  m.seq = 9;
  m.command = bldc_lcm::drive_command_t::START_IDENTIFICATION;
  m.identification_s = 0.05;
  m.reference_kind = bldc_lcm::drive_command_t::REFERENCE_CONSTANT;
  m.omega_ref_rad_s = R();
}
void Fill(bldc_lcm::command_reply_t& m) {
  m.seq = 9;
  m.accepted = false;
  m.reason = "seq 9 is not after the last accepted seq 9";
}
void Fill(bldc_lcm::plant_samples_t& m) {
  m.count = 13;
  FillArray(m.t_s);
  FillArray(m.i_A);
  FillArray(m.tau_load_Nm);
  FillArray(m.Rs_Ohm);
  FillArray(m.J_kgm2);
}
void Fill(bldc_lcm::plant_params_t& m) {
  m.Rs_Ohm = 0.7;
  m.timing = "lockstep";
  m.noise_mode = "snr";
  m.seed = 42;
}
void Fill(bldc_lcm::link_stats_t& m) {
  m.driver = "can";
  m.connected = true;
  m.round_trip_max_us = R();
  m.round_trip_mean_us = R();
  m.e2e_failures = 3;
  m.bus_state = 2;
  m.tx_error_count = 130;
}
void Fill(bldc_lcm::identified_params_t& m) {
  m.Rs_Ohm = R();
  m.mechanical_conditioned = true;
}
void Fill(bldc_lcm::motor_true_state_t& m) { FillArray(m.i_A); }
void Fill(bldc_lcm::winding_temperature_t& m) {
  m.valid = true;
  m.Rs_Ohm = R();
  m.temperature_C = R();
  m.over_temperature = true;
}

template <typename T>
std::vector<std::uint8_t> Encode(const T& m) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

template <typename T>
class LcmAllTypes : public ::testing::Test {};

using AllTypes =
    ::testing::Types<bldc_lcm::drive_samples_t, bldc_lcm::drive_state_t, bldc_lcm::drive_status_t,
                     bldc_lcm::loop_stats_t, bldc_lcm::drive_command_t, bldc_lcm::command_reply_t,
                     bldc_lcm::plant_samples_t, bldc_lcm::plant_params_t, bldc_lcm::link_stats_t,
                     bldc_lcm::identified_params_t, bldc_lcm::motor_true_state_t,
                     bldc_lcm::winding_temperature_t>;
TYPED_TEST_SUITE(LcmAllTypes, AllTypes);

TYPED_TEST(LcmAllTypes, ARoundTripThroughMemqGivesBackTheSameBytes) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  TypeParam sent{};
  sent.utime = 1'765'000'000'000'000 + static_cast<std::int64_t>(Rng()() % 1000);
  Fill(sent);
  int received = 0;
  TypeParam got{};
  lcm.subscribe<TypeParam>(
      "CH", [&](const lcm::ReceiveBuffer*, const std::string&, const TypeParam* msg) {
        ++received;
        got = *msg;
      });
  ASSERT_EQ(lcm.publish("CH", &sent), 0);
  ASSERT_GT(lcm.handleTimeout(1000), 0);
  ASSERT_EQ(received, 1);
  EXPECT_EQ(Encode(got), Encode(sent));
  EXPECT_EQ(got.utime, sent.utime);
}

TEST(LcmTypes, PerCycleMessagesHaveAFixedSizeSoDecodingThemNeverAllocates) {
  bldc_lcm::drive_samples_t a{}, b{};
  b.count = 20;
  FillArray(b.t_s);
  EXPECT_EQ(a.getEncodedSize(), b.getEncodedSize());
  bldc_lcm::plant_samples_t c{}, d{};
  d.count = 5;
  EXPECT_EQ(c.getEncodedSize(), d.getEncodedSize());
}

}  // namespace
}  // namespace bldc::lcm_types
