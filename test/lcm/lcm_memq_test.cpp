// Publish/subscribe round trips of the bldc_lcm types through an in-process LCM ("memq://"):
// no sockets, so the test needs no network and cannot see other processes' traffic.

#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/motor_true_state_t.hpp"

namespace bldc::lcm_types {
namespace {

constexpr int kHandleTimeout_ms = 1000;

TEST(LcmMemq, AMotorTrueStatePublishedInProcessIsReceivedUnchanged) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());

  bldc_lcm::motor_true_state_t sent{};
  sent.utime = 1'734'000'000'000'001;
  sent.t_s = 0.5;
  sent.i_A[0] = 1.5;
  sent.i_A[1] = -0.5;
  sent.i_A[2] = -1.0;
  sent.omega_rad_s = 52.3;
  sent.theta_rad = -3.75;
  sent.u_V[0] = 24.0;
  sent.u_V[1] = -12.0;
  sent.u_V[2] = -12.0;
  sent.tau_load_Nm = 0.1;

  int received_count = 0;
  bldc_lcm::motor_true_state_t received{};
  std::string received_channel;
  lcm.subscribe<bldc_lcm::motor_true_state_t>(
      "BLDC_TRUE_STATE", [&](const lcm::ReceiveBuffer*, const std::string& channel,
                             const bldc_lcm::motor_true_state_t* msg) {
        ++received_count;
        received_channel = channel;
        received = *msg;
      });

  ASSERT_EQ(lcm.publish("BLDC_TRUE_STATE", &sent), 0);
  ASSERT_GT(lcm.handleTimeout(kHandleTimeout_ms), 0);

  EXPECT_EQ(received_count, 1);
  EXPECT_EQ(received_channel, "BLDC_TRUE_STATE");
  EXPECT_EQ(received.utime, sent.utime);
  EXPECT_EQ(received.t_s, sent.t_s);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(received.i_A[k], sent.i_A[k]) << "phase " << k;
    EXPECT_EQ(received.u_V[k], sent.u_V[k]) << "phase " << k;
  }
  EXPECT_EQ(received.omega_rad_s, sent.omega_rad_s);
  EXPECT_EQ(received.theta_rad, sent.theta_rad);
  EXPECT_EQ(received.tau_load_Nm, sent.tau_load_Nm);
}

TEST(LcmMemq, IdentifiedParamsPublishedInProcessAreReceivedUnchanged) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());

  bldc_lcm::identified_params_t sent{};
  sent.utime = 1'734'000'000'000'002;
  sent.sample_utime = 1'734'000'000'000'000;
  sent.Rs_Ohm = 0.69;
  sent.L_H = 2.9e-3;
  sent.ep_Nm_A = 0.51;
  sent.J_kgm2 = 1.98e-4;
  sent.ep_over_J = 2575.757575757576;
  sent.electrical_conditioned = 1;
  sent.mechanical_conditioned = 1;
  sent.gram_rcond = 0.0123;

  int received_count = 0;
  bldc_lcm::identified_params_t received{};
  lcm.subscribe<bldc_lcm::identified_params_t>(
      "BLDC_IDENTIFIED_PARAMS",
      [&](const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::identified_params_t* msg) {
        ++received_count;
        received = *msg;
      });

  ASSERT_EQ(lcm.publish("BLDC_IDENTIFIED_PARAMS", &sent), 0);
  ASSERT_GT(lcm.handleTimeout(kHandleTimeout_ms), 0);

  EXPECT_EQ(received_count, 1);
  EXPECT_EQ(received.utime, sent.utime);
  EXPECT_EQ(received.sample_utime, sent.sample_utime);
  EXPECT_EQ(received.Rs_Ohm, sent.Rs_Ohm);
  EXPECT_EQ(received.L_H, sent.L_H);
  EXPECT_EQ(received.ep_Nm_A, sent.ep_Nm_A);
  EXPECT_EQ(received.J_kgm2, sent.J_kgm2);
  EXPECT_EQ(received.ep_over_J, sent.ep_over_J);
  EXPECT_EQ(received.electrical_conditioned, sent.electrical_conditioned);
  EXPECT_EQ(received.mechanical_conditioned, sent.mechanical_conditioned);
  EXPECT_EQ(received.gram_rcond, sent.gram_rcond);
}

TEST(LcmMemq, AHandlerSeesOnlyItsOwnChannel) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());

  std::vector<std::string> channels_seen;
  lcm.subscribe<bldc_lcm::motor_true_state_t>(
      "BLDC_TRUE_STATE",
      [&](const lcm::ReceiveBuffer*, const std::string& channel,
          const bldc_lcm::motor_true_state_t*) { channels_seen.push_back(channel); });

  const bldc_lcm::identified_params_t other{};
  const bldc_lcm::motor_true_state_t mine{};
  ASSERT_EQ(lcm.publish("BLDC_IDENTIFIED_PARAMS", &other), 0);
  ASSERT_EQ(lcm.publish("BLDC_TRUE_STATE", &mine), 0);
  // Drain whatever memq queued (it may drop the unsubscribed message at once), bounded.
  for (int i = 0; i < 4 && lcm.handleTimeout(50) > 0; ++i) {
  }

  EXPECT_EQ(channels_seen, std::vector<std::string>{"BLDC_TRUE_STATE"});
}

}  // namespace
}  // namespace bldc::lcm_types
