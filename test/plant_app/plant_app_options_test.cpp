// bldc-plant's command line: defaults are the paper's set-up, every bad value exits 2 with a
// message naming the flag and the value, and the options build the intended PlantConfig.

#include "plant_app_options.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace bldc::plant::app {
namespace {

ParseOutcome Parse(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"bldc-plant"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  return ParsePlantAppOptions(static_cast<int>(argv.size()), argv.data());
}

void ExpectRejected(const std::vector<std::string>& args, const std::string& flag,
                    const std::string& value) {
  const ParseOutcome r = Parse(args);
  EXPECT_EQ(r.exit_code, 2) << args[0];
  EXPECT_NE(r.message.find(flag), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(value), std::string::npos) << r.message;
}

TEST(PlantAppOptions, TheDefaultsAreThePapersMotorLoadNoiseAndPeriodInLockstep) {
  const ParseOutcome r = Parse({});
  ASSERT_LT(r.exit_code, 0) << r.message;
  const PlantAppOptions& o = r.options;
  EXPECT_EQ(o.socket_path, "/tmp/bldc-plant.sock");
  EXPECT_EQ(o.timing, core::Timing::kLockstep);
  EXPECT_EQ(o.Period_s(), 1e-4) << "must be exactly the in-process scenario's period";
  EXPECT_EQ(o.Period_ns(), 100'000);
  EXPECT_TRUE(o.noise);
  EXPECT_EQ(o.snr_db, 20.0);
  EXPECT_EQ(o.load_Nm, 0.01);
  EXPECT_EQ(o.params.Rs_Ohm, core::PaperMotor().Rs_Ohm);
  EXPECT_EQ(o.params.J_kgm2, core::PaperMotor().J_kgm2);
  EXPECT_EQ(o.Watchdog_ns(), 500'000'000) << "lockstep: only a drive that is gone trips it";
  EXPECT_EQ(o.trip_current_A, 20.0);
  EXPECT_EQ(o.integrator, plant::IntegratorKind::kArkodeErk);
  EXPECT_TRUE(o.lcm);
  EXPECT_EQ(o.lcm_url, "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(o.max_periods, 0);
}

TEST(PlantAppOptions, TheWatchdogDefaultsToFiftyMillisecondsInRealTimeUnlessGiven) {
  EXPECT_EQ(Parse({"--timing", "realtime"}).options.Watchdog_ns(), 50'000'000);
  EXPECT_EQ(Parse({"--timing", "realtime", "--watchdog-ms", "2"}).options.Watchdog_ns(), 2'000'000);
  EXPECT_EQ(Parse({"--watchdog-ms", "20"}).options.Watchdog_ns(), 20'000'000);
}

TEST(PlantAppOptions, ASetPointLivesThreePeriodsUnlessGiven) {
  EXPECT_EQ(Parse({"--timing", "realtime"}).options.hold_periods, 3);
  EXPECT_EQ(Parse({"--hold-periods", "0"}).options.hold_periods, 0);
  const auto r = Parse({"--hold-periods", "-1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.message.find("--hold-periods"), std::string::npos) << r.message;
}

TEST(PlantAppOptions, EveryFlagIsParsedIntoItsField) {
  const ParseOutcome r =
      Parse({"--socket",   "/tmp/x.sock", "--timing",     "realtime",      "--period-us",
             "50",         "--snr-db",    "30",           "--seed",        "99",
             "--load-Nm",  "0.02",        "--load-step",  "0.2:0.05",      "--load-step",
             "0.1:-0.01",  "--Rs-Ohm",    "1.1",          "--L-H",         "0.004",
             "--ep-Nm-A",  "0.4",         "--J-kgm2",     "0.001",         "--watchdog-ms",
             "5",          "--lcm-url",   "memq://",      "--cpu",         "0",
             "--priority", "80",          "--require-rt", "--max-periods", "10",
             "--quiet"});
  ASSERT_LT(r.exit_code, 0) << r.message;
  const PlantAppOptions& o = r.options;
  EXPECT_EQ(o.socket_path, "/tmp/x.sock");
  EXPECT_EQ(o.timing, core::Timing::kRealtime);
  EXPECT_EQ(o.period_us, 50.0);
  EXPECT_EQ(o.snr_db, 30.0);
  EXPECT_EQ(o.seed, 99u);
  EXPECT_EQ(o.load_Nm, 0.02);
  ASSERT_EQ(o.load_steps.size(), 2u);
  EXPECT_EQ(o.load_steps[0].t_s, 0.1) << "sorted by time";
  EXPECT_EQ(o.load_steps[0].tau_Nm, -0.01);
  EXPECT_EQ(o.load_steps[1].t_s, 0.2);
  EXPECT_EQ(o.params.Rs_Ohm, 1.1);
  EXPECT_EQ(o.params.L_H, 0.004);
  EXPECT_EQ(o.params.ep_Nm_A, 0.4);
  EXPECT_EQ(o.params.J_kgm2, 0.001);
  EXPECT_EQ(o.watchdog_ms, 5.0);
  EXPECT_EQ(o.lcm_url, "memq://");
  EXPECT_EQ(o.cpu, 0);
  EXPECT_EQ(o.priority, 80);
  EXPECT_TRUE(o.require_rt);
  EXPECT_EQ(o.max_periods, 10);
  EXPECT_TRUE(o.quiet);
}

TEST(PlantAppOptions, NoNoiseAndNoLcmSwitchThemOff) {
  const ParseOutcome r = Parse({"--no-noise", "--no-lcm"});
  ASSERT_LT(r.exit_code, 0);
  EXPECT_FALSE(r.options.noise);
  EXPECT_FALSE(r.options.lcm);
  EXPECT_EQ(MakePlantConfig(r.options).noise.mode, NoiseMode::kNone);
}

TEST(PlantAppOptions, TheEncoderResolutionReachesThePlantsSensorModel) {
  EXPECT_EQ(MakePlantConfig(Parse({}).options).noise.encoder_counts_per_rev, 4096)
      << "the drive's 12-bit encoder unless asked";
  const ParseOutcome r = Parse({"--encoder-counts", "1024"});
  ASSERT_LT(r.exit_code, 0) << r.message;
  EXPECT_EQ(MakePlantConfig(r.options).noise.encoder_counts_per_rev, 1024);
  const ParseOutcome exact = Parse({"--encoder-counts", "0"});
  ASSERT_LT(exact.exit_code, 0) << exact.message;
  EXPECT_EQ(MakePlantConfig(exact.options).noise.encoder_counts_per_rev, 0);
  ExpectRejected({"--encoder-counts", "-1"}, "--encoder-counts", "-1");
}

TEST(PlantAppOptions, ThePlantConfigCarriesMotorLoadNoiseAndSeed) {
  const ParseOutcome r = Parse({"--seed", "5", "--snr-db", "15", "--load-step", "0.3:0.02"});
  ASSERT_LT(r.exit_code, 0);
  const PlantConfig c = MakePlantConfig(r.options);
  EXPECT_EQ(c.noise.mode, NoiseMode::kSnr);
  EXPECT_EQ(c.noise.snr_db, 15.0);
  EXPECT_EQ(c.noise.seed, 5u);
  EXPECT_EQ(c.load.constant_Nm, 0.01);
  ASSERT_EQ(c.load.steps.size(), 1u);
  EXPECT_EQ(c.load.steps[0].tau_Nm, 0.02);
  EXPECT_EQ(c.params.L_H, core::PaperMotor().L_H);
  EXPECT_TRUE(ValidatePlantConfig(c).empty());
}

TEST(PlantAppOptions, BadValuesExitTwoNamingTheFlagAndTheValue) {
  ExpectRejected({"--period-us", "-5"}, "--period-us", "-5");
  ExpectRejected({"--period-us=0"}, "--period-us", "0");
  ExpectRejected({"--timing", "sometimes"}, "--timing", "sometimes");
  ExpectRejected({"--Rs-Ohm", "0"}, "--Rs-Ohm", "0");
  ExpectRejected({"--L-H", "-1e-3"}, "--L-H", "-1e-3");
  ExpectRejected({"--J-kgm2", "nan"}, "--J-kgm2", "nan");
  ExpectRejected({"--watchdog-ms", "-1"}, "--watchdog-ms", "-1");
  ExpectRejected({"--load-step", "0.1"}, "--load-step", "0.1");
  ExpectRejected({"--load-step", "x:1"}, "--load-step", "x:1");
  ExpectRejected({"--load-step", "-1:0.1"}, "--load-step", "-1:0.1");
  ExpectRejected({"--priority", "200"}, "--priority", "200");
  ExpectRejected({"--priority", "10"}, "--priority", "10");  // lockstep: no SCHED_FIFO
  ExpectRejected({"--cpu", "4000"}, "cpu", "4000");
  ExpectRejected({"--seed", "abc"}, "--seed", "abc");
  ExpectRejected({"--max-periods", "0"}, "--max-periods", "0");
  ExpectRejected({"--frobnicate"}, "--frobnicate", "frobnicate");
}

TEST(PlantAppOptions, HelpExitsZeroWithTheFlags) {
  const ParseOutcome r = Parse({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.message.find("--watchdog-ms"), std::string::npos);
}

TEST(PlantAppOptions, TheBannerNamesTimingPeriodNoiseAndSocket) {
  const ParseOutcome r = Parse({"--timing", "realtime", "--socket", "/tmp/s.sock"});
  ASSERT_LT(r.exit_code, 0);
  const std::string d = DescribeOptions(r.options);
  EXPECT_NE(d.find("realtime"), std::string::npos) << d;
  EXPECT_NE(d.find("100 us"), std::string::npos) << d;
  EXPECT_NE(d.find("20 dB"), std::string::npos) << d;
  EXPECT_NE(d.find("/tmp/s.sock"), std::string::npos) << d;
}

}  // namespace
}  // namespace bldc::plant::app
