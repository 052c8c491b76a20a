// The bench configuration file: the shipped example is the programs' defaults, every class of
// error names the key and the file (and line), --print-config's TOML reads back to the same
// values, and flags override the file.

#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "bldc/config/cli_overrides.hpp"
#include "bldc/config/config_file.hpp"
#include "plant_app_options.hpp"

namespace bldc::config {
namespace {

/// EXPECT_PRED2(Contains, text, part): prints both on failure.
bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

constexpr const char* kPaper = BLDC_CONFIG_DIR "/paper.toml";
constexpr const char* kBenchCan = BLDC_CONFIG_DIR "/bench-can.toml";

/// The ConfigError message of parsing `text` as "bench.toml" (and validating it), or "".
std::string ErrorOf(const std::string& text) {
  try {
    ValidateBench(ParseConfigText(text, "bench.toml", {}));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return {};
}

TEST(BenchConfig, TheShippedPaperFileGivesExactlyTheDefaults) {
  const LoadedConfig loaded = LoadConfigFile(kPaper, {});
  EXPECT_NO_THROW(ValidateBench(loaded));
  EXPECT_TRUE(SameValues(loaded.config, BenchConfig{})) << ToToml(loaded.config);
  EXPECT_FALSE(loaded.config.loop.timing.has_value()) << "each program keeps its own default";
  EXPECT_FALSE(loaded.config.plant.watchdog_ms.has_value());
  EXPECT_EQ(loaded.origins.where.count("motor.Rs_Ohm"), 1u) << "the file sets every other key";
}

TEST(BenchConfig, ThePaperFileGivesTheDrivesControllerDefaults) {
  const core::DriveStateMachineConfig c =
      MakeDriveStateMachineConfig(LoadConfigFile(kPaper, {}).config);
  const core::DriveStateMachineConfig d{};
  EXPECT_EQ(c.core.period_s, 1e-4) << "exactly the in-process scenario's period";
  EXPECT_EQ(c.core.limits.phase_voltage_limit_V, d.core.limits.phase_voltage_limit_V);
  EXPECT_EQ(c.core.limits.current_limit_A, d.core.limits.current_limit_A);
  EXPECT_EQ(c.core.excitation.mode, d.core.excitation.mode);
  EXPECT_EQ(c.core.excitation.amplitude_V, d.core.excitation.amplitude_V);
  EXPECT_EQ(c.core.excitation.initial_gain, d.core.excitation.initial_gain);
  EXPECT_EQ(c.core.excitation.reversal_fraction, d.core.excitation.reversal_fraction);
  EXPECT_EQ(c.core.excitation.commutation_fraction, d.core.excitation.commutation_fraction);
  EXPECT_EQ(c.core.excitation.current_loop_gain, d.core.excitation.current_loop_gain);
  EXPECT_EQ(c.core.electrical.use_phase, d.core.electrical.use_phase);
  EXPECT_EQ(c.core.electrical.min_rcond, d.core.electrical.min_rcond);
  EXPECT_EQ(c.core.mechanical.min_time_s, d.core.mechanical.min_time_s);
  EXPECT_EQ(c.core.velocity.zeta, 1.0);
  EXPECT_EQ(c.core.velocity.omega_n_rad_s, 100.0);
  EXPECT_EQ(c.core.current.zeta, 4.0);
  EXPECT_EQ(c.core.current.omega_n_rad_s, 300.0);
  EXPECT_EQ(c.core.emf_advance_periods, d.core.emf_advance_periods);
  EXPECT_EQ(c.core.reference.kind, core::ReferenceKind::kPaper);
  EXPECT_EQ(c.core.reference.paper.t2_s, d.core.reference.paper.t2_s);
  EXPECT_EQ(c.over_current_trip_A, d.over_current_trip_A);
  EXPECT_EQ(c.over_speed_trip_rad_s, d.over_speed_trip_rad_s);
  EXPECT_EQ(c.max_missed_samples, 500) << "bldc-drive's real-time default: 50 ms";
}

TEST(BenchConfig, ThePaperFileGivesThePlantsDefaults) {
  const plant::app::PlantAppOptions o =
      plant::app::MakePlantAppOptions(LoadConfigFile(kPaper, plant::app::PlantDefaults()).config);
  const plant::app::PlantAppOptions d{};
  EXPECT_EQ(o.socket_path, d.socket_path);
  EXPECT_EQ(o.can_interface, "");
  EXPECT_EQ(o.timing, core::Timing::kLockstep);
  EXPECT_EQ(o.period_us, d.period_us);
  EXPECT_EQ(o.noise, d.noise);
  EXPECT_EQ(o.snr_db, d.snr_db);
  EXPECT_EQ(o.seed, d.seed);
  EXPECT_EQ(o.load_Nm, d.load_Nm);
  EXPECT_TRUE(o.load_steps.empty());
  EXPECT_EQ(o.load_active, plant::LoadActive::kWhileDriven);
  EXPECT_FALSE(o.friction.enabled());
  EXPECT_EQ(o.params.L_H, d.params.L_H);
  EXPECT_EQ(o.params.ep_Nm_A, d.params.ep_Nm_A);
  EXPECT_EQ(o.watchdog_ms, 500.0);
  EXPECT_EQ(o.trip_current_A, d.trip_current_A);
  EXPECT_EQ(o.heartbeat_ms, d.heartbeat_ms);
  EXPECT_EQ(o.bus_V, d.bus_V);
  EXPECT_EQ(o.lcm_url, d.lcm_url);
  EXPECT_EQ(o.cpu, d.cpu);
  EXPECT_EQ(o.priority, d.priority);
  EXPECT_EQ(o.spin_us, d.spin_us);
  EXPECT_EQ(o.integrator, d.integrator);
}

TEST(BenchConfig, TheCanBenchFileSelectsTheCanDriverAndKeepsTheRestAtDefaults) {
  const LoadedConfig loaded = LoadConfigFile(kBenchCan, {});
  EXPECT_NO_THROW(ValidateBench(loaded));
  EXPECT_EQ(loaded.config.driver.kind, "can");
  EXPECT_EQ(loaded.config.driver.can.interface, "can0");
  EXPECT_EQ(loaded.config.driver.can.node_id, 3);
  EXPECT_EQ(loaded.config.loop.period_us, 250.0);
  EXPECT_EQ(loaded.config.gains.current.zeta, 4.0);
  const auto o = plant::app::MakePlantAppOptions(loaded.config);
  EXPECT_EQ(o.can_interface, "can0") << "the plant is that node's virtual inverter";
}

TEST(BenchConfig, PrintedTomlReadsBackToTheSameValues) {
  BenchConfig c;
  c.motor.Rs_Ohm = 0.123456789012345;
  c.motor.J_kgm2 = 3.3e-7;
  c.limits.over_speed_trip_rad_s = 0.0;
  c.identification.excitation = "paper";
  c.identification.phases = {1, 3};
  c.identification.min_rcond = 1e-12;
  c.gains.velocity = {0.7, 150.0};
  c.loop.period_us = 50.0;
  c.loop.timing = "lockstep";
  c.loop.drive.cpu = 1;
  c.driver.socket = "/tmp/a \"quoted\" \\ path";
  c.plant.watchdog_ms = 12.5;
  c.scenario.load_steps = {{0.6, 0.02}, {0.8, -0.005}};
  c.scenario.noise = false;
  c.scenario.seed = 1234567890123;
  c.scenario.reference.kind = "constant";
  c.scenario.reference.constant_rad_s = -42.0;
  const std::string text = ToToml(c, "a header\nof two lines");
  const LoadedConfig back = ParseConfigText(text, "printed.toml", {});
  EXPECT_TRUE(SameValues(back.config, c)) << text;
  EXPECT_EQ(back.config.motor.Rs_Ohm, c.motor.Rs_Ohm) << "doubles round-trip exactly";
  EXPECT_EQ(back.config.scenario.load_steps.size(), 2u);
  EXPECT_EQ(back.config.driver.socket, c.driver.socket);
  EXPECT_EQ(back.config.plant.watchdog_ms, 12.5);
  BenchConfig expected;  // the printed defaults set every key but the unset optional ones
  expected.loop.timing = c.loop.timing;
  expected.plant.watchdog_ms = c.plant.watchdog_ms;
  EXPECT_TRUE(SameValues(ParseConfigText(ToToml(BenchConfig{}), "d.toml", c).config, expected));
}

TEST(BenchConfig, AnUnknownKeyIsAnErrorNamingTheKeyTheFileAndTheLine) {
  EXPECT_PRED2(Contains, ErrorOf("[motor]\nRs_Ohm = 0.7\nRs = 0.7\n"),
               "bench.toml:3:6: unknown key 'motor.Rs' (known in [motor]: ");
  EXPECT_PRED2(Contains, ErrorOf("[motr]\nRs_Ohm = 0.7\n"), "bench.toml:1:1: unknown key 'motr'");
  EXPECT_PRED2(Contains, ErrorOf("period_us = 100\n"), "unknown key 'period_us' (sections:");
  EXPECT_PRED2(Contains, ErrorOf("[scenario]\nload_steps = [{ t_s = 0.6, tau = 0.02 }]\n"),
               "bench.toml:2:");
  EXPECT_PRED2(Contains, ErrorOf("[scenario]\nload_steps = [{ t_s = 0.6, tau = 0.02 }]\n"),
               "scenario.load_steps[0]: unknown key 'tau'");
}

TEST(BenchConfig, AWrongTypeIsAnErrorNamingTheKeyTheFileAndTheLine) {
  EXPECT_PRED2(Contains, ErrorOf("[motor]\nRs_Ohm = \"0.7\"\n"),
               "bench.toml:2:10: motor.Rs_Ohm: expected a number, got a string");
  EXPECT_PRED2(Contains, ErrorOf("[loop.drive]\n\ncpu = 1.0\n"),
               "bench.toml:3:7: loop.drive.cpu: expected an integer, got a float");
  EXPECT_PRED2(Contains, ErrorOf("[scenario]\nnoise = 1\n"),
               "scenario.noise: expected true or false, got an integer");
  EXPECT_PRED2(Contains, ErrorOf("gains = 3\n"), "bench.toml:1:9: gains: expected a table");
  EXPECT_PRED2(Contains, ErrorOf("[motor.Rs_Ohm]\n"),
               "motor.Rs_Ohm: expected a number, got a table");
  EXPECT_PRED2(Contains, ErrorOf("[driver]\nkind = \"cna\"\n"),
               "bench.toml:2:8: driver.kind: must be \"emulator\" or \"can\", got \"cna\"");
  EXPECT_PRED2(Contains, ErrorOf("[identification]\nphases = [1, \"2\"]\n"),
               "identification.phases: expected an array of integers");
}

TEST(BenchConfig, AnOutOfRangeValueIsAnErrorNamingTheKeyTheFileAndTheLine) {
  EXPECT_PRED2(Contains, ErrorOf("[motor]\nRs_Ohm = -0.7\n"),
               "bench.toml:2:10: motor.Rs_Ohm: must be finite and > 0, got -0.7");
  EXPECT_PRED2(Contains, ErrorOf("[gains.current]\nomega_n_rad_s = 0\n"),
               "bench.toml:2:17: gains.current.omega_n_rad_s: must be > 0, got 0");
  EXPECT_PRED2(Contains, ErrorOf("[identification]\nfoldback_fraction = 1.5\n"),
               "bench.toml:2:21: identification.foldback_fraction: must be in (0, 1]");
  EXPECT_PRED2(Contains, ErrorOf("[identification]\nphases = [1, 4]\n"),
               "bench.toml:2:10: identification.phases: ");
  EXPECT_PRED2(Contains, ErrorOf("[identification]\nphases = []\n"),
               "identification.phases: at least one phase must be used");
  EXPECT_PRED2(Contains, ErrorOf("[loop]\nperiod_us = 0.0\n"), "bench.toml:2:13: loop.period_us:");
  EXPECT_PRED2(Contains, ErrorOf("[scenario.reference]\nt1_s = 0.6\n"),
               "scenario.reference.t2_s: need 0 < t1_s < t2_s");
  EXPECT_PRED2(Contains, ErrorOf("[scenario]\nseed = -1\n"), "bench.toml:2:8: scenario.seed: ");
  EXPECT_PRED2(Contains, ErrorOf("[scenario]\nload_active = \"sometimes\"\n"),
               "bench.toml:2:15: scenario.load_active: ");
  EXPECT_PRED2(Contains, ErrorOf("[scenario.friction]\ncoulomb_Nm = 0.02\nstiction_Nm = 0.01\n"),
               "bench.toml:3:15: scenario.friction.stiction_Nm: the breakaway torque 0.01 N*m is "
               "below the Coulomb friction");
  EXPECT_PRED2(Contains, ErrorOf("[scenario.friction]\nsmoothing_rad_s = 0.0\n"),
               "bench.toml:2:19: scenario.friction.smoothing_rad_s: ");
  // A value left at its default can be the bad one against the file's: the file is named too.
  EXPECT_PRED2(Contains, ErrorOf("[limits]\ncurrent_limit_A = 20.0\n"),
               "bench.toml (default value): limits.over_current_trip_A: must be 0 (off) "
               "or >= limits.current_limit_A");
}

TEST(BenchConfig, TheActuationDelayFollowsThePowerStagesUnlessSetAndOutOfRangeNamesTheKey) {
  EXPECT_PRED2(Contains, ErrorOf("[gains]\nactuation_delay_periods = 9.0\n"),
               "bench.toml:2:27: gains.actuation_delay_periods: ");
  EXPECT_PRED2(Contains, ErrorOf("[plant]\nsetpoint_delay_periods = -1\n"),
               "bench.toml:2:26: plant.setpoint_delay_periods: ");
  BenchConfig c;
  EXPECT_EQ(MakeDriveStateMachineConfig(c).core.actuation_delay_periods, 0.0);
  c.plant.setpoint_delay_periods = 1;
  EXPECT_EQ(MakeDriveStateMachineConfig(c).core.actuation_delay_periods, 1.0);
  c.gains.actuation_delay_periods = 0.0;  // told: no prediction over the stage's delay
  EXPECT_EQ(MakeDriveStateMachineConfig(c).core.actuation_delay_periods, 0.0);
  c.gains.actuation_delay_periods = 2.5;
  EXPECT_EQ(MakeDriveStateMachineConfig(c).core.actuation_delay_periods, 2.5);
}

TEST(BenchConfig, EveryProblemOfAFileIsListedInFileOrder) {
  const std::string e = ErrorOf("[motor]\nRs = 1\n[loop.drive]\ncpu = \"a\"\n[bogus]\n");
  EXPECT_PRED2(Contains, e, "bench.toml:2:6: unknown key 'motor.Rs'");
  EXPECT_PRED2(Contains, e, "\nbench.toml:4:7: loop.drive.cpu: expected an integer");
  EXPECT_PRED2(Contains, e, "\nbench.toml:5:1: unknown key 'bogus'");
}

TEST(BenchConfig, ASyntaxErrorOrAMissingFileNamesTheFile) {
  EXPECT_PRED2(Contains, ErrorOf("[motor\nRs_Ohm = 1\n"), "bench.toml:1:");
  EXPECT_PRED2(Contains, ErrorOf("[motor]\nRs_Ohm = 1\nRs_Ohm = 2\n"), "bench.toml:3:");
  try {
    LoadConfigFile("/nonexistent/bench.toml", {});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_PRED2(Contains, e.what(), "/nonexistent/bench.toml: cannot open");
  }
}

/// bldc-drive's command line over a file: the schema's flags of the drive's keys.
struct Cli {
  explicit Cli(const std::string& text) : loaded(ParseConfigText(text, "bench.toml", {})) {}
  /// "" when parsing and Finish succeed, otherwise the error.
  std::string Run(const std::vector<std::string>& args) {
    CLI::App app;
    CliOverrides flags(app, loaded);
    flags.AddConfigFlags();
    flags.DeclareFlags(kDrive);
    std::vector<const char*> argv{"prog"};
    for (const std::string& a : args) argv.push_back(a.c_str());
    try {
      app.parse(static_cast<int>(argv.size()), argv.data());
      flags.Finish();
      ValidateBench(loaded);
      print_config = flags.print_config();
    } catch (const std::exception& e) {
      return e.what();
    }
    return {};
  }
  LoadedConfig loaded;
  bool print_config = false;
};

TEST(CliOverrides, AFlagOverridesTheFilesValueAndBecomesItsOrigin) {
  Cli cli("[loop]\nperiod_us = 200.0\n[loop.drive]\npriority = 10\n");
  ASSERT_EQ(cli.Run({"--period-us", "250", "--all-phases", "--print-config"}), "");
  EXPECT_EQ(cli.loaded.config.loop.period_us, 250.0);
  EXPECT_EQ(cli.loaded.config.loop.drive.priority, 10) << "the file's value where no flag";
  EXPECT_EQ(cli.loaded.config.identification.phases, (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(cli.loaded.origins.Describe("loop.period_us"), "--period-us");
  EXPECT_EQ(cli.loaded.origins.Describe("loop.drive.priority"), "bench.toml:4:12");
  EXPECT_EQ(cli.loaded.origins.Describe("identification.phases"), "--all-phases");
  EXPECT_TRUE(cli.print_config);
}

TEST(CliOverrides, TheEmulatorSocketFollowsTheNameUnlessSetAndTheDefaultNameKeepsItsPath) {
  Cli unnamed("");
  ASSERT_EQ(unnamed.Run({}), "");
  EXPECT_EQ(unnamed.loaded.config.driver.socket, "/tmp/bldc-plant.sock");
  EXPECT_EQ(BenchConfig{}.driver.socket, "/tmp/bldc-plant.sock");
  Cli named("");
  ASSERT_EQ(named.Run({"--name", "A"}), "");
  EXPECT_EQ(named.loaded.config.driver.socket, "/tmp/bldc-plant-A.sock");
  Cli named_in_file("[lcm]\nname = \"B\"\n");
  ASSERT_EQ(named_in_file.Run({}), "");
  EXPECT_EQ(named_in_file.loaded.config.driver.socket, "/tmp/bldc-plant-B.sock");
  Cli flag("");
  ASSERT_EQ(flag.Run({"--name", "A", "--socket", "/run/a.sock"}), "");
  EXPECT_EQ(flag.loaded.config.driver.socket, "/run/a.sock") << "a flag wins over the rule";
  Cli file("[driver]\nsocket = \"/run/f.sock\"\n");
  ASSERT_EQ(file.Run({"--name", "A"}), "");
  EXPECT_EQ(file.loaded.config.driver.socket, "/run/f.sock") << "the file wins over the rule";
}

TEST(CliOverrides, TheFlagsRangeAppliesToTheFilesValueNamingKeyFileAndLine) {
  EXPECT_PRED2(Contains, Cli("[loop]\nperiod_us = 5.0\n").Run({}),
               "bench.toml:2:13: loop.period_us: Value 5 not in range 10");
  EXPECT_PRED2(Contains, Cli("[loop]\nperiod_us = 5.0\n").Run({}), "(the range of --period-us)");
  EXPECT_EQ(Cli("[loop]\nperiod_us = 5.0\n").Run({"--period-us", "100"}), "")
      << "a flag that overrides a bad file value makes the file's value irrelevant";
  EXPECT_PRED2(Contains, Cli("").Run({"--priority", "200"}), "--priority");
}

TEST(CliOverrides, AnErrorInAFlagsValueNamesTheFlag) {
  EXPECT_PRED2(Contains, Cli("[limits]\ncurrent_limit_A = 10.0\n").Run({"--period-us", "200000"}),
               "--period-us");
}

TEST(CliOverrides, TheConfigPathIsFoundInEitherSpelling) {
  const char* a[] = {"p", "--seed", "3", "--config", "x.toml"};
  EXPECT_EQ(FindConfigPath(5, a), "x.toml");
  const char* b[] = {"p", "--config=y.toml"};
  EXPECT_EQ(FindConfigPath(2, b), "y.toml");
  const char* c[] = {"p", "--seed", "3"};
  EXPECT_FALSE(FindConfigPath(3, c).has_value());
}

plant::app::ParseOutcome ParsePlant(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"bldc-plant"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  return plant::app::ParsePlantAppOptions(static_cast<int>(argv.size()), argv.data());
}

TEST(PlantConfig, ThePlantReadsTheFileAndItsFlagsOverrideIt) {
  const auto r = ParsePlant({"--config", kBenchCan, "--node-id", "5", "--seed", "9"});
  ASSERT_LT(r.exit_code, 0) << r.message;
  EXPECT_EQ(r.options.can_interface, "can0");
  EXPECT_EQ(r.options.node_id, 5);
  EXPECT_EQ(r.options.seed, 9u);
  EXPECT_EQ(r.options.period_us, 250.0);
  EXPECT_EQ(r.options.timing, core::Timing::kRealtime);
  EXPECT_EQ(r.options.watchdog_ms, 50.0) << "the real-time default, the file setting no watchdog";
}

TEST(PlantConfig, PrintConfigExitsZeroWithTomlThatReadsBackToTheSameOptions) {
  const auto r = ParsePlant(
      {"--config", kPaper, "--load-step", "0.6:0.02", "--timing", "realtime", "--print-config"});
  ASSERT_EQ(r.exit_code, 0) << r.message;
  const LoadedConfig back = ParseConfigText(r.message, "printed.toml", plant::app::PlantDefaults());
  EXPECT_EQ(back.config.loop.timing, "realtime");
  EXPECT_EQ(back.config.plant.watchdog_ms, 50.0);
  ASSERT_EQ(back.config.scenario.load_steps.size(), 1u);
  EXPECT_EQ(back.config.scenario.load_steps[0].tau_Nm, 0.02);
}

TEST(PlantConfig, ABadFileValueExitsTwoNamingKeyAndFile) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/bad_plant.toml";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("[scenario]\nsnr_db = 500.0\n", f);
    std::fclose(f);
  }
  const auto r = ParsePlant({"--config", path});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_PRED2(Contains, r.message, path + ":2:10: scenario.snr_db: ");
  EXPECT_PRED2(Contains, r.message, "--snr-db");
}

}  // namespace
}  // namespace bldc::config

namespace bldc::config {
namespace {

constexpr const char* kSchedule = R"([scenario]
load_Nm = 0.01

[[scenario.schedule]]
param = "Rs_Ohm"
kind = "ramp"
start_s = 0.3
end_s = 1.3
to = 1.3

[[scenario.schedule]]
param = "J_kgm2"
kind = "step"
start_s = 0.5
to = 1.5
)";

TEST(ParameterScheduleConfig, ArraysOfTablesReadIntoTheScheduleAndPrintBackToTheSame) {
  const LoadedConfig loaded = ParseConfigText(kSchedule, "bench.toml", {});
  EXPECT_NO_THROW(ValidateBench(loaded));
  const auto& s = loaded.config.scenario.schedule;
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].param, core::ScheduledParam::kRs);
  EXPECT_EQ(s[0].kind, core::ChangeKind::kRamp);
  EXPECT_EQ(s[0].end_s, 1.3);
  EXPECT_EQ(s[1].param, core::ScheduledParam::kJ);
  EXPECT_EQ(s[1].end_s, 0.5) << "a step ends where it starts";
  const LoadedConfig back = ParseConfigText(ToToml(loaded.config), "printed.toml", {});
  EXPECT_TRUE(SameValues(back.config, loaded.config)) << ToToml(loaded.config);
  // The plant gets it as it is.
  EXPECT_EQ(plant::app::MakePlantAppOptions(loaded.config).schedule.changes.size(), 2u);
}

TEST(ParameterScheduleConfig, ABadChangeIsAnErrorNamingTheKeyTheEntryAndTheRule) {
  const std::string head = "[[scenario.schedule]]\n";
  EXPECT_PRED2(Contains, ErrorOf(head + "param = \"Rs\"\nkind = \"step\"\nstart_s = 1\nto = 2\n"),
               "bench.toml:2:9: scenario.schedule[0].param: must be \"Rs_Ohm\", \"L_H\", "
               "\"ep_Nm_A\", \"J_kgm2\" or \"tau_load_Nm\", got \"Rs\"");
  EXPECT_PRED2(Contains, ErrorOf(head + "param = \"L_H\"\nkind = \"ramp\"\nstart_s = 1\nto = 2\n"),
               "scenario.schedule[0]: missing end_s (a ramp ends there)");
  EXPECT_PRED2(Contains, ErrorOf(head + "param = \"L_H\"\nkind = \"step\"\nto = 2\nat = 3\n"),
               "scenario.schedule[0]: unknown key 'at' (known: param, kind, start_s, end_s, to)");
  EXPECT_PRED2(Contains, ErrorOf(head + "param = \"L_H\"\nkind = \"step\"\nto = 2\nat = 3\n"),
               "scenario.schedule[0]: missing start_s");
  EXPECT_PRED2(Contains,
               ErrorOf(head + "param = \"ep_Nm_A\"\nkind = \"step\"\nstart_s = 1\nto = -2\n"),
               "bench.toml:1:1: scenario.schedule: scenario.schedule[0].to must be finite and > 0 "
               "(a factor of the nominal ep_Nm_A), got -2");
  EXPECT_PRED2(Contains,
               ErrorOf(std::string(kSchedule) + head +
                       "param = \"Rs_Ohm\"\nkind = \"step\"\nstart_s = 1.0\nto = 1.0\n"),
               "scenario.schedule[2].start_s = 1 is before the end of changes[0] of Rs_Ohm");
}

TEST(ParameterScheduleConfig, TheScheduleFlagReplacesTheFilesListAndABadOneNamesTheFlag) {
  const auto r = plant::app::ParsePlantAppOptions(
      6, std::array<const char*, 7>{"bldc-plant", "--schedule", "Rs_Ohm:ramp:0.3:1.3:1.3",
                                    "--schedule", "tau_load_Nm:step:0.8:0.02", "--print-config",
                                    nullptr}
             .data());
  ASSERT_EQ(r.exit_code, 0) << r.message;
  const LoadedConfig back = ParseConfigText(r.message, "printed.toml", plant::app::PlantDefaults());
  ASSERT_EQ(back.config.scenario.schedule.size(), 2u);
  EXPECT_EQ(back.config.scenario.schedule[1].param, core::ScheduledParam::kLoad);
  EXPECT_EQ(back.config.scenario.schedule[1].to, 0.02);
  const auto bad = plant::app::ParsePlantAppOptions(
      3, std::array<const char*, 4>{"bldc-plant", "--schedule", "Rs_Ohm:ramp:0.3:1.3", nullptr}
             .data());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_PRED2(Contains, bad.message, "--schedule");
  EXPECT_PRED2(Contains, bad.message, "PARAM:ramp:START_S:END_S:TO");
}

TEST(ParameterScheduleConfig, TheReferenceRepeatsAfterT2AndANonsenseRepeatNamesTheKey) {
  EXPECT_PRED2(Contains, ErrorOf("[scenario.reference]\nrepeat_s = 0.3\n"),
               "scenario.reference.repeat_s: must be 0 (once) or after t2_s = 0.5, got 0.3");
  EXPECT_PRED2(Contains, ErrorOf("[thermal]\nfoldback_C = 120.0\n"),
               "thermal.foldback_C: needs trip_C");
}

}  // namespace
}  // namespace bldc::config
