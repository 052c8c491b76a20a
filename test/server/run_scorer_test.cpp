// RunScorer fed with cycle records, as the publisher thread feeds it: no LCM, no threads.
#include "bldc/server/run_scorer.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "bldc/server/fault_text.hpp"

namespace bldc::server {
namespace {

/// Captures what the scorer writes to its log.
class Log {
 public:
  Log() : file_(std::tmpfile()) {}
  ~Log() { std::fclose(file_); }
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;
  std::FILE* file() { return file_; }
  std::string Text() {
    std::fflush(file_);
    if (std::fseek(file_, 0, SEEK_SET) != 0) return "(log unreadable)";
    std::string out;
    for (int c = std::fgetc(file_); c != EOF; c = std::fgetc(file_)) out += static_cast<char>(c);
    return out;
  }

 private:
  std::FILE* file_;
};

DriveServerConfig Lockstep() {
  DriveServerConfig c;
  c.timing = Timing::kLockstep;
  c.driver_name = "emulator";
  return c;
}

/// A stepped record at sample `k` (period 100 µs) in `state`, `stage_time_s` into the stage.
CycleRecord Stepped(std::int64_t k, core::DriveState state, double stage_time_s) {
  CycleRecord r;
  r.sequence = k;
  r.state = state;
  r.stepped = true;
  r.sample_t_s = static_cast<double>(k) * 1e-4;
  r.telemetry.measurement.t_s = r.sample_t_s;
  r.telemetry.stage_time_s = stage_time_s;
  r.compute_us = 10.0F;
  return r;
}

TEST(RunScorer, CountsEveryCycleAndEveryStepAndSetsUpTheSummaryFromTheConfig) {
  DriveServerConfig cfg = Lockstep();
  core::DriveCommand start;
  start.type = core::CommandType::kStartIdentification;
  start.identification_s = 0.05;
  cfg.initial_command = start;
  const core::MotorParams truth = core::PaperMotor();
  RunScorer scorer(cfg, truth);
  for (std::int64_t k = 0; k < 30; ++k) {
    CycleRecord r = Stepped(k, core::DriveState::kIdle, 0.0);
    r.stepped = k % 3 != 0;  // every third cycle without a fresh sample
    scorer.Add(r);
  }
  scorer.Finish({7, 2, 0});
  const report::RunSummary& s = scorer.Summary();
  EXPECT_EQ(s.mode, "emulator");
  ASSERT_TRUE(s.true_params.has_value());
  EXPECT_EQ(s.true_params->Rs_Ohm, truth.Rs_Ohm);
  EXPECT_EQ(s.identification_s, 0.05);
  EXPECT_EQ(s.loop.period_us, cfg.controller.core.period_s * 1e6);
  EXPECT_EQ(s.loop.timing, "lockstep");
  EXPECT_EQ(s.loop.cycles, 30);
  EXPECT_EQ(s.loop.samples_published, 20);
  EXPECT_EQ(s.loop.overruns, 7);
  EXPECT_EQ(s.loop.missed_slots, 2);
  EXPECT_TRUE(s.faults.empty());
  EXPECT_EQ(scorer.FirstFault().code, core::FaultCode::kNone);
}

TEST(RunScorer, TakesTheEstimateOfTheFirstControlSampleAndKeepsIt) {
  RunScorer scorer(Lockstep(), std::nullopt);
  std::int64_t k = 0;
  for (; k < 10; ++k) {
    CycleRecord r = Stepped(k, core::DriveState::kIdentify, static_cast<double>(k) * 1e-4);
    r.telemetry.estimate.params.Rs_Ohm = 1.0 + static_cast<double>(k);
    scorer.Add(r);
  }
  EXPECT_EQ(scorer.Summary().estimate.params.Rs_Ohm, 10.0);  // the newest, while identifying
  for (std::int64_t c = 0; c < 10; ++c, ++k) {
    CycleRecord r = Stepped(k, core::DriveState::kControl, static_cast<double>(c) * 1e-4);
    r.telemetry.estimate.params.Rs_Ohm = 100.0 + static_cast<double>(c);
    scorer.Add(r);
  }
  EXPECT_EQ(scorer.Summary().estimate.params.Rs_Ohm, 100.0);
}

TEST(RunScorer, ScoresTrackingInControlTimeOnTheTrueSpeedWhenEverySampleHasIt) {
  RunScorer scorer(Lockstep(), std::nullopt);
  // Control time 0.15 .. 0.25 s (the paper's first window): true speed 1 rad/s above ω*, the
  // measured one 5 rad/s above it.
  for (std::int64_t c = 1500; c < 2500; ++c) {
    CycleRecord r = Stepped(c, core::DriveState::kControl, static_cast<double>(c) * 1e-4);
    r.telemetry.reference.omega_rad_s = 100.0;
    r.telemetry.measurement.omega_rad_s = 105.0;
    r.has_truth = true;
    r.truth.omega_rad_s = 101.0;
    r.truth.i_A = {2.0, -1.0, -1.0};
    r.u_V = {-50.0, 20.0, 30.0};
    scorer.Add(r);
  }
  scorer.Finish({});
  const report::RunSummary& s = scorer.Summary();
  EXPECT_TRUE(s.tracking_on_true_speed);
  ASSERT_FALSE(s.tracking.empty());
  EXPECT_NEAR(s.tracking[0].rms_rad_s, 1.0, 1e-9);
  EXPECT_NEAR(s.tracking[0].max_abs_rad_s, 1.0, 1e-9);
  EXPECT_EQ(s.peak_abs_u_V, 50.0);
  EXPECT_EQ(s.peak_abs_i_A, 2.0);
}

TEST(RunScorer, ReportsAWindowTheRunNeverReachedAsNotReachedNotAsZero) {
  RunScorer scorer(Lockstep(), std::nullopt);
  // Control ends at 0.2 s: the first window is reached (in part), the later two are not.
  for (std::int64_t c = 1500; c < 2000; ++c) {
    CycleRecord r = Stepped(c, core::DriveState::kControl, static_cast<double>(c) * 1e-4);
    r.telemetry.reference.omega_rad_s = 100.0;
    r.telemetry.measurement.omega_rad_s = 102.0;
    scorer.Add(r);
  }
  scorer.Finish({});
  const report::RunSummary& s = scorer.Summary();
  ASSERT_EQ(s.tracking.size(), 3u);
  EXPECT_TRUE(s.tracking[0].reached());
  EXPECT_FALSE(s.tracking[1].reached());
  EXPECT_FALSE(s.tracking[2].reached());

  const nlohmann::json j = report::ToJson(s);
  EXPECT_NEAR(j["tracking"][0]["rms_rad_s"].get<double>(), 2.0, 1e-9);
  EXPECT_TRUE(j["tracking"][1]["rms_rad_s"].is_null());
  EXPECT_TRUE(j["tracking"][1]["max_abs_rad_s"].is_null());
  EXPECT_EQ(j["tracking"][1]["samples"], 0);
  EXPECT_TRUE(j["tracking"][2]["rms_rad_s"].is_null());

  const std::string table = report::FormatSummaryTable(s);
  EXPECT_NE(table.find("[0.15, 0.25)              2.0000"), std::string::npos) << table;
  EXPECT_NE(table.find("[0.40, 0.50)"), std::string::npos) << table;
  EXPECT_NE(table.find("(not reached)"), std::string::npos) << table;
  EXPECT_EQ(table.find("0.0000"), std::string::npos) << table;
}

TEST(RunScorer, ScoresOnTheMeasuredSpeedOnceASampleLacksTheTruth) {
  RunScorer scorer(Lockstep(), std::nullopt);
  CycleRecord with = Stepped(0, core::DriveState::kControl, 0.0);
  with.has_truth = true;
  scorer.Add(with);
  scorer.Add(Stepped(1, core::DriveState::kControl, 1e-4));
  scorer.Finish({});
  EXPECT_FALSE(scorer.Summary().tracking_on_true_speed);
}

TEST(RunScorer, RecordsTheFirstFaultOnlyWithItsReasonAndTheNewestSampleTime) {
  Log log;
  const DriveServerConfig cfg = Lockstep();
  RunScorer scorer(cfg, std::nullopt, log.file());
  scorer.Add(Stepped(0, core::DriveState::kControl, 0.0));
  CycleRecord trip;
  trip.sequence = 1;
  trip.sample_t_s = 0.25;
  trip.state = core::DriveState::kFault;
  trip.state_changed = true;
  trip.fault = {core::FaultCode::kOverCurrent, 17.5, 1};
  scorer.Add(trip);
  CycleRecord idle = trip;  // cleared, then a second fault: not the run's first
  idle.state = core::DriveState::kIdle;
  idle.fault = {};
  scorer.Add(idle);
  CycleRecord again = trip;
  again.fault = {core::FaultCode::kOverSpeed, 1200.0, 3};
  scorer.Add(again);
  scorer.Finish({});

  const report::RunSummary& s = scorer.Summary();
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_EQ(s.faults[0].name, "over_current");
  EXPECT_EQ(s.faults[0].reason, DescribeFault(trip.fault, FaultSettingsOf(cfg)));
  EXPECT_EQ(s.faults[0].value, 17.5);
  EXPECT_EQ(s.faults[0].t_s, 0.25);
  EXPECT_EQ(scorer.FirstFault().code, core::FaultCode::kOverCurrent);
  EXPECT_EQ(log.Text(), "[drive] FAULT over_current: " + s.faults[0].reason + "\n");
}

TEST(RunScorer, RecordsLostToAFullQueueEndTheRunAsAFault) {
  RunScorer scorer(Lockstep(), std::nullopt);
  scorer.Add(Stepped(0, core::DriveState::kIdle, 0.0));
  scorer.Finish({0, 0, 12});
  const report::RunSummary& s = scorer.Summary();
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_EQ(s.faults[0].name, "telemetry_dropped");
  EXPECT_EQ(s.faults[0].reason, "12 cycle records lost: the publisher fell behind");
  EXPECT_EQ(s.faults[0].value, 12.0);
  EXPECT_EQ(s.loop.telemetry_dropped, 12);
}

TEST(RunScorer, ReportsComputeTimeAlwaysAndWakeLatencyOnlyInRealTime) {
  DriveServerConfig realtime;
  realtime.timing = Timing::kRealtime;
  RunScorer rt_scorer(realtime, std::nullopt);
  RunScorer lockstep_scorer(Lockstep(), std::nullopt);
  for (std::int64_t k = 0; k < 100; ++k) {
    CycleRecord r = Stepped(k, core::DriveState::kIdle, 0.0);
    r.compute_us = k == 99 ? 40.0F : 5.0F;
    r.wake_latency_us = k == 99 ? 30.0F : 2.0F;
    rt_scorer.Add(r);
    lockstep_scorer.Add(r);
  }
  const report::LoopTiming rt = rt_scorer.Loop({});
  EXPECT_EQ(rt.timing, "realtime");
  EXPECT_NEAR(rt.compute_us.p50, 5.0, 0.2);
  EXPECT_NEAR(rt.compute_us.max, 40.0, 1e-3);
  EXPECT_NEAR(rt.wake_latency_us.p50, 2.0, 0.2);
  EXPECT_NEAR(rt.wake_latency_us.max, 30.0, 1e-3);
  const report::LoopTiming ls = lockstep_scorer.Loop({});
  EXPECT_NEAR(ls.compute_us.max, 40.0, 1e-3);
  EXPECT_EQ(ls.wake_latency_us.max, 0.0);
  EXPECT_EQ(ls.wake_latency_us.p50, 0.0);
}

TEST(RunScorer, SummarisesTheLinkFromTheLastRecord) {
  RunScorer scorer(Lockstep(), std::nullopt);
  CycleRecord r = Stepped(0, core::DriveState::kIdle, 0.0);
  r.link.commands_sent = 5;
  scorer.Add(r);
  r.sequence = 1;
  r.link.commands_sent = 9;
  r.link.timeouts = 2;
  r.link.round_trip_max_us = 80.0;
  scorer.Add(r);
  scorer.Finish({});
  const report::LinkSummary& k = scorer.Summary().link;
  EXPECT_EQ(k.driver, "emulator");
  EXPECT_EQ(k.commands_sent, 9);
  EXPECT_EQ(k.timeouts, 2);
  EXPECT_EQ(k.round_trip_max_us, 80.0);
}

TEST(RunScorer, PrintsAProgressLineEveryTenthOfASecondOfSampleTimeWhenAsked) {
  Log log;
  DriveServerConfig cfg = Lockstep();
  cfg.progress = true;
  RunScorer scorer(cfg, std::nullopt, log.file());
  for (std::int64_t k = 0; k < 2500; ++k) {  // 0.25 s from the first sample at 1 s
    CycleRecord r = Stepped(k, core::DriveState::kIdentify, 0.0);
    r.telemetry.measurement.t_s = 1.0 + static_cast<double>(k) * 1e-4;
    scorer.Add(r);
  }
  const std::string text = log.Text();
  EXPECT_EQ(text.find("[drive] t=  1.000 s IDENTIFY"), 0u) << text;
  EXPECT_NE(text.find("[drive] t=  1.100 s"), std::string::npos) << text;
  EXPECT_NE(text.find("[drive] t=  1.200 s"), std::string::npos) << text;
  std::size_t lines = 0;
  for (const char c : text) lines += c == '\n' ? 1u : 0u;
  EXPECT_EQ(lines, 3u);

  Log quiet;
  RunScorer silent(Lockstep(), std::nullopt, quiet.file());
  silent.Add(Stepped(0, core::DriveState::kIdentify, 0.0));
  EXPECT_EQ(quiet.Text(), "");
}

}  // namespace
}  // namespace bldc::server
