// The emulator's telemetry thread over an in-process LCM (memq://): records leave the queue in
// batches of 20 consecutive periods, a gap starts a new batch, the rest is flushed at Stop(),
// and the parameters are published at start.

#include "truth_publisher.hpp"

#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <stdexcept>
#include <vector>

#include "bldc_lcm/plant_params_t.hpp"
#include "bldc_lcm/plant_samples_t.hpp"

namespace bldc::plant::app {
namespace {

TruthRecord Record(std::int64_t n) {
  TruthRecord r;
  r.sequence = n;
  r.t_s = 1e-4 * static_cast<double>(n);
  r.i_A = {0.1 * static_cast<double>(n), -0.05, 0.0};
  r.omega_rad_s = static_cast<double>(n);
  r.u_V = {1.0, 2.0, static_cast<double>(n)};
  r.tau_load_Nm = 0.01;
  return r;
}

TEST(TruthPublisher, RecordsArePublishedInBatchesOfTwentyConsecutivePeriods) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  std::vector<bldc_lcm::plant_samples_t> batches;
  std::vector<bldc_lcm::plant_params_t> params;
  lcm.subscribe<bldc_lcm::plant_samples_t>(
      bldc::server::DriveChannels().plant_truth,
      [&](const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::plant_samples_t* m) {
        batches.push_back(*m);
      });
  lcm.subscribe<bldc_lcm::plant_params_t>(
      bldc::server::DriveChannels().plant_params,
      [&](const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::plant_params_t* m) {
        params.push_back(*m);
      });

  auto queue = std::make_unique<TruthQueue>();
  PlantParamsInfo info;
  info.params.Rs_Ohm = 0.9;
  info.timing = "realtime";
  info.seed = 3;
  for (std::int64_t n = 0; n < 45; ++n) ASSERT_TRUE(queue->TryPush(Record(n)));
  ASSERT_TRUE(queue->TryPush(Record(100)));  // a gap (drops): starts its own batch
  {
    TruthPublisher publisher(lcm, info, *queue);
    publisher.Start();
    publisher.Stop();
    EXPECT_EQ(publisher.BatchesPublished(), 4u);
    EXPECT_EQ(publisher.PublishFailures(), 0u);
  }
  while (lcm.handleTimeout(10) > 0) {
  }
  ASSERT_EQ(batches.size(), 4u);
  EXPECT_EQ(batches[0].first_sequence, 0);
  EXPECT_EQ(batches[0].count, 20);
  EXPECT_EQ(batches[1].first_sequence, 20);
  EXPECT_EQ(batches[2].first_sequence, 40);
  EXPECT_EQ(batches[2].count, 5);
  EXPECT_EQ(batches[3].first_sequence, 100);
  EXPECT_EQ(batches[3].count, 1);
  EXPECT_EQ(batches[1].u_V[3][2], 23.0) << "entry 3 of the second batch is period 23";
  EXPECT_EQ(batches[1].i_A[3][0], 0.1 * 23.0);
  EXPECT_EQ(batches[1].t_s[3], 1e-4 * 23.0);
  EXPECT_GT(batches[0].utime, 0);
  ASSERT_GE(params.size(), 1u) << "parameters are published at start";
  EXPECT_EQ(params[0].Rs_Ohm, 0.9);
  EXPECT_EQ(params[0].timing, "realtime");
  EXPECT_EQ(params[0].seed, 3);
  EXPECT_EQ(queue->SizeApprox(), 0u);
}

TEST(TruthPublisher, ScheduledParametersAreInEverySampleAndPublishedWhenTheyChange) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  std::vector<bldc_lcm::plant_samples_t> batches;
  std::vector<bldc_lcm::plant_params_t> params;
  lcm.subscribe<bldc_lcm::plant_samples_t>(
      bldc::server::DriveChannels().plant_truth,
      [&](const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::plant_samples_t* m) {
        batches.push_back(*m);
      });
  lcm.subscribe<bldc_lcm::plant_params_t>(
      bldc::server::DriveChannels().plant_params,
      [&](const lcm::ReceiveBuffer*, const std::string&, const bldc_lcm::plant_params_t* m) {
        params.push_back(*m);
      });
  auto queue = std::make_unique<TruthQueue>();
  PlantParamsInfo info;  // the paper's motor at start
  for (std::int64_t n = 0; n < 40; ++n) {
    TruthRecord r = Record(n);
    if (n >= 30) r.params.Rs_Ohm = 0.91;  // a step in Rs at period 30
    ASSERT_TRUE(queue->TryPush(r));
  }
  {
    TruthPublisher publisher(lcm, info, *queue);
    publisher.Start();
    publisher.Stop();
  }
  while (lcm.handleTimeout(10) > 0) {
  }
  ASSERT_EQ(batches.size(), 2u);
  EXPECT_EQ(batches[1].Rs_Ohm[9], 0.7) << "period 29";
  EXPECT_EQ(batches[1].Rs_Ohm[10], 0.91) << "period 30";
  EXPECT_EQ(batches[1].J_kgm2[10], info.params.J_kgm2);
  ASSERT_GE(params.size(), 2u);
  EXPECT_EQ(params.front().Rs_Ohm, 0.7);
  EXPECT_EQ(params.back().Rs_Ohm, 0.91) << "the change is published";
  EXPECT_EQ(params.back().periods, 40);
}

TEST(TruthPublisher, AnUnusableLcmUrlIsRefusedNamingTheFlag) {
  auto queue = std::make_unique<TruthQueue>();
  try {
    TruthPublisher publisher("bogus://nowhere", PlantParamsInfo{}, *queue);
    FAIL() << "accepted a bogus provider";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--lcm-url"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace bldc::plant::app
