// bldc-plant and bldc-drive as processes, through the real socket boundary.

#include <gtest/gtest.h>
#include <signal.h>  // NOLINT(modernize-deprecated-headers): POSIX kill, SIGKILL, ...

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "../support/child_process.hpp"
#include "bldc/report/run_summary.hpp"
#include "bldc/sim/scenario.hpp"

namespace bldc {
namespace {

using test::ChildProcess;

struct PairRun {  // NOLINT(bugprone-exception-escape): from the json member, noexcept in fact
  std::optional<int> drive_exit;
  nlohmann::json summary;
  std::string drive_log;
  double wall_s = 0.0;
};

class Processes : public ::testing::Test {
 protected:
  std::string Socket() const { return dir_.path() + "/plant.sock"; }
  std::string SummaryPath() const { return dir_.path() + "/summary.json"; }
  std::string PlantLog() const { return dir_.path() + "/plant.log"; }
  std::string DriveLog() const { return dir_.path() + "/drive.log"; }

  std::unique_ptr<ChildProcess> StartPlant(std::vector<std::string> extra) {
    std::vector<std::string> argv = {BLDC_PLANT_BIN, "--socket", Socket(), "--no-lcm", "--quiet"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto plant = std::make_unique<ChildProcess>(argv, PlantLog());
    EXPECT_TRUE(test::WaitForPath(Socket(), 10.0)) << test::ReadFile(PlantLog());
    return plant;
  }

  /// A plant for a run that must repeat bit for bit: its lockstep watchdog is long enough that
  /// the drive can wait for the output-error fit in one cycle even in a sanitizer build on a
  /// loaded machine (TSan: ~0.6 s; the default 500 ms watchdog allows a 300 ms wait, after
  /// which the switch to the fit slips by a cycle and the numbers differ in the last digits).
  std::unique_ptr<ChildProcess> StartRepeatablePlant(std::vector<std::string> extra) {
    extra.insert(extra.end(), {"--watchdog-ms", "20000"});
    return StartPlant(std::move(extra));
  }

  std::unique_ptr<ChildProcess> StartDrive(std::vector<std::string> extra) {
    // --exit-on-fault: a faulted run ends (and fails the test) instead of hanging in FAULT.
    std::vector<std::string> argv = {BLDC_DRIVE_BIN,    "--socket",  Socket(),     "--no-lcm",
                                     "--exit-on-fault", "--summary", SummaryPath()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<ChildProcess>(argv, DriveLog());
  }

  PairRun Finish(ChildProcess& drive, double timeout_s) {
    PairRun r;
    const auto t0 = std::chrono::steady_clock::now();
    r.drive_exit = drive.WaitExit(timeout_s);
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.drive_log = test::ReadFile(DriveLog());
    const std::string text = test::ReadFile(SummaryPath());
    if (!text.empty()) r.summary = nlohmann::json::parse(text);
    return r;
  }

  test::TempDir dir_;
};

double Param(const nlohmann::json& s, const char* which, const char* name) {
  return s.at("identification").at(which).at(name).get<double>();
}

TEST_F(Processes, LockstepPaperRunGivesExactlyTheNumbersOfTheInProcessSimulation) {
  sim::ScenarioConfig cfg = sim::PaperScenario();
  cfg.plant.noise.mode = plant::NoiseMode::kSnr;
  cfg.plant.noise.snr_db = 20.0;
  cfg.plant.noise.seed = 3;
  const sim::ScenarioResult ref = sim::RunScenario(cfg);
  ASSERT_EQ(ref.control_status, core::PlausibilityStatus::kOk);

  auto plant = StartRepeatablePlant(
      {"--timing", "lockstep", "--seed", "3", "--snr-db", "20", "--integrator", "cvode"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done"});
  const PairRun run = Finish(*drive, 120.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  const nlohmann::json& s = run.summary;
  EXPECT_EQ(Param(s, "estimated", "Rs_Ohm"), ref.estimate.params.Rs_Ohm);
  EXPECT_EQ(Param(s, "estimated", "L_H"), ref.estimate.params.L_H);
  EXPECT_EQ(Param(s, "estimated", "ep_Nm_A"), ref.estimate.params.ep_Nm_A);
  EXPECT_EQ(Param(s, "estimated", "J_kgm2"), ref.estimate.params.J_kgm2);
  EXPECT_EQ(Param(s, "true", "Rs_Ohm"), 0.7);
  ASSERT_EQ(s.at("tracking").size(), 3u);
  for (std::size_t w = 0; w < 3; ++w) {
    EXPECT_EQ(s["tracking"][w]["rms_rad_s"].get<double>(), ref.summary.tracking[w].rms_rad_s) << w;
    EXPECT_EQ(s["tracking"][w]["max_abs_rad_s"].get<double>(),
              ref.summary.tracking[w].max_abs_rad_s);
  }
  EXPECT_EQ(s["peaks"]["abs_u_V"].get<double>(), ref.summary.peak_abs_u_V);
  EXPECT_EQ(s["peaks"]["abs_i_A"].get<double>(), ref.summary.peak_abs_i_A);
  EXPECT_TRUE(s["faults"].empty()) << s.dump(2);
  EXPECT_EQ(s["loop"]["timing"], "lockstep");
  EXPECT_EQ(s["loop"]["cycles"].get<std::int64_t>(), 10501);  // 500 + 10000 + the stop cycle
}

TEST_F(Processes, BldcSimAndTheTwoProcessesRunTheSameExperimentFromTheSameFlags) {
  // No integrator, timing or sequence given: each program's defaults must agree, so that
  // scripts/hil --in-process is scripts/hil --timing lockstep in one process.
  const std::string sim_summary = dir_.path() + "/sim.json";
  ChildProcess sim({BLDC_SIM_BIN, "--seed", "5", "--snr-db", "25", "--summary", sim_summary},
                   dir_.path() + "/sim.log");
  ASSERT_EQ(sim.WaitExit(120.0), 0) << test::ReadFile(dir_.path() + "/sim.log");
  const nlohmann::json in_process = nlohmann::json::parse(test::ReadFile(sim_summary));

  auto plant = StartRepeatablePlant({"--seed", "5", "--snr-db", "25"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done"});
  const PairRun run = Finish(*drive, 120.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  for (const char* name : {"Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"}) {
    EXPECT_EQ(Param(run.summary, "estimated", name), Param(in_process, "estimated", name)) << name;
  }
  ASSERT_EQ(run.summary.at("tracking").size(), in_process.at("tracking").size());
  for (std::size_t w = 0; w < in_process["tracking"].size(); ++w) {
    EXPECT_EQ(run.summary["tracking"][w]["rms_rad_s"], in_process["tracking"][w]["rms_rad_s"]);
  }
  EXPECT_EQ(run.summary["peaks"]["abs_i_A"], in_process["peaks"]["abs_i_A"]);
}

TEST_F(Processes, DelayedLockstepRunGivesExactlyTheNumbersOfTheInProcessSimulation) {
  // The emulator applies each set-point a period late and the drive predicts over it (its
  // default for --setpoint-delay-periods 1 in lockstep); bldc-sim delays the same way.
  const std::string sim_summary = dir_.path() + "/sim.json";
  ChildProcess sim({BLDC_SIM_BIN, "--seed", "4", "--snr-db", "20", "--setpoint-delay-periods", "1",
                    "--summary", sim_summary},
                   dir_.path() + "/sim.log");
  ASSERT_EQ(sim.WaitExit(120.0), 0) << test::ReadFile(dir_.path() + "/sim.log");
  const nlohmann::json in_process = nlohmann::json::parse(test::ReadFile(sim_summary));

  auto plant =
      StartRepeatablePlant({"--seed", "4", "--snr-db", "20", "--setpoint-delay-periods", "1"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done",
                           "--setpoint-delay-periods", "1"});
  const PairRun run = Finish(*drive, 120.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  for (const char* name : {"Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"}) {
    EXPECT_EQ(Param(run.summary, "estimated", name), Param(in_process, "estimated", name)) << name;
  }
  ASSERT_EQ(run.summary.at("tracking").size(), 3u);
  for (std::size_t w = 0; w < 3; ++w) {
    EXPECT_EQ(run.summary["tracking"][w]["rms_rad_s"], in_process["tracking"][w]["rms_rad_s"]);
    EXPECT_EQ(run.summary["tracking"][w]["max_abs_rad_s"],
              in_process["tracking"][w]["max_abs_rad_s"]);
  }
  EXPECT_EQ(run.summary["peaks"]["abs_i_A"], in_process["peaks"]["abs_i_A"]);
  EXPECT_EQ(run.summary["peaks"]["abs_u_V"], in_process["peaks"]["abs_u_V"]);
}

/// A plant that changes while the drive controls it: an Rs ramp (+30 % over 0.6 s), a J step
/// (+50 %) and a load ramp, over 1.5 s of control on the paper's reference repeated every
/// second (README, "A plant that changes").
constexpr const char* kChangingMotor = R"([scenario]
control_s = 1.5

[scenario.reference]
repeat_s = 1.0

[[scenario.schedule]]
param = "Rs_Ohm"
kind = "ramp"
start_s = 0.2
end_s = 0.8
to = 1.3

[[scenario.schedule]]
param = "J_kgm2"
kind = "step"
start_s = 0.61234
to = 1.5

[[scenario.schedule]]
param = "tau_load_Nm"
kind = "ramp"
start_s = 1.1
end_s = 1.2
to = 0.02
)";

TEST_F(Processes, AScheduledPlantInLockstepGivesExactlyTheNumbersOfTheInProcessSimulation) {
  const std::string config = dir_.path() + "/changing.toml";
  std::ofstream(config) << kChangingMotor;
  const std::string sim_summary = dir_.path() + "/sim.json";
  ChildProcess sim({BLDC_SIM_BIN, "--config", config, "--seed", "6", "--summary", sim_summary},
                   dir_.path() + "/sim.log");
  ASSERT_EQ(sim.WaitExit(180.0), 0) << test::ReadFile(dir_.path() + "/sim.log");
  const nlohmann::json in_process = nlohmann::json::parse(test::ReadFile(sim_summary));
  // The schedule acted: the same run on the constant motor tracks otherwise.
  const std::string still_summary = dir_.path() + "/still.json";
  ChildProcess still({BLDC_SIM_BIN, "--seed", "6", "--control-s", "1.5", "--reference-repeat-s",
                      "1.0", "--summary", still_summary},
                     dir_.path() + "/still.log");
  ASSERT_EQ(still.WaitExit(180.0), 0) << test::ReadFile(dir_.path() + "/still.log");
  const nlohmann::json constant = nlohmann::json::parse(test::ReadFile(still_summary));
  EXPECT_NE(in_process["tracking"][2]["rms_rad_s"], constant["tracking"][2]["rms_rad_s"]);

  auto plant = StartRepeatablePlant({"--config", config, "--seed", "6"});
  auto drive = StartDrive(
      {"--config", config, "--timing", "lockstep", "--run", "paper", "--exit-when-done"});
  const PairRun run = Finish(*drive, 180.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  for (const char* name : {"Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"}) {
    EXPECT_EQ(Param(run.summary, "estimated", name), Param(in_process, "estimated", name)) << name;
  }
  ASSERT_EQ(run.summary.at("tracking").size(), in_process.at("tracking").size());
  for (std::size_t w = 0; w < in_process["tracking"].size(); ++w) {
    EXPECT_EQ(run.summary["tracking"][w]["rms_rad_s"], in_process["tracking"][w]["rms_rad_s"]);
    EXPECT_EQ(run.summary["tracking"][w]["max_abs_rad_s"],
              in_process["tracking"][w]["max_abs_rad_s"]);
  }
  EXPECT_EQ(run.summary["peaks"]["abs_i_A"], in_process["peaks"]["abs_i_A"]);
  EXPECT_EQ(run.summary["peaks"]["abs_u_V"], in_process["peaks"]["abs_u_V"]);
  EXPECT_EQ(run.summary["loop"]["cycles"].get<std::int64_t>(), 15501);  // 500 + 15000 + stop
  EXPECT_EQ(run.summary["winding"], in_process["winding"]);
}

TEST_F(Processes, AWindingIdentifiedHotFaultsOverTemperatureWithTheReasonAndItsKeys) {
  // Rs0 = 0.45 Ohm at 25 C: the identified 0.7 Ohm reads as ~166 C, beyond the 150 C trip.
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done",
                           "--reference-Rs-Ohm", "0.45", "--foldback-C", "120", "--trip-C", "150"});
  const PairRun run = Finish(*drive, 60.0);
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  ASSERT_FALSE(run.summary["faults"].empty()) << run.summary.dump(2);
  const nlohmann::json& f = run.summary["faults"][0];
  EXPECT_EQ(f["name"], "over_temperature") << f.dump();
  EXPECT_NE(f["reason"].get<std::string>().find("winding temperature"), std::string::npos);
  EXPECT_NEAR(f["value"].get<double>(), 25.0 + (0.7 / 0.45 - 1.0) / 0.00393, 5.0);
  EXPECT_LT(f["t_s"].get<double>(), 0.06) << "at the start of control";
  EXPECT_TRUE(run.summary["winding"]["over_temperature"].get<bool>());
  EXPECT_NEAR(run.summary["winding"]["current_limit_factor"].get<double>(), 0.2, 1e-12);
}

TEST_F(Processes, NoiseFreeLockstepRunIdentifiesWithinAFractionOfAPercentAndRespectsTheLimits) {
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done"});
  const PairRun run = Finish(*drive, 120.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  for (const char* name : {"Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"}) {
    EXPECT_LT(
        std::abs(Param(run.summary, "estimated", name) / Param(run.summary, "true", name) - 1.0),
        1.5e-3)
        << name;
  }
  EXPECT_LE(run.summary["peaks"]["abs_u_V"].get<double>(), 200.0);
  EXPECT_LT(run.summary["peaks"]["abs_i_A"].get<double>(), 10.0);
}

TEST_F(Processes, KillingTheEmulatorFaultsTheDriveWithLinkLostAndAReason) {
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--control-s", "1000"});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  plant->Signal(SIGKILL);
  const PairRun run = Finish(*drive, 10.0);
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  EXPECT_LT(run.wall_s, 1.0);
  ASSERT_FALSE(run.summary["faults"].empty());
  EXPECT_EQ(run.summary["faults"][0]["name"], "link_lost");
  EXPECT_NE(run.drive_log.find("FAULT link_lost"), std::string::npos) << run.drive_log;
}

TEST_F(Processes, AStalledEmulatorFaultsTheDriveWithinTheLockstepTimeout) {
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--control-s", "1000",
                           "--lockstep-timeout-ms", "50"});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  plant->Signal(SIGSTOP);
  const PairRun run = Finish(*drive, 10.0);
  plant->Signal(SIGCONT);
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  EXPECT_LT(run.wall_s, 1.0);
  ASSERT_FALSE(run.summary["faults"].empty());
  EXPECT_EQ(run.summary["faults"][0]["name"], "feedback_timeout");
}

TEST_F(Processes, TheInvertersOverCurrentTripOpensTheBridgeAndFaultsTheDrive) {
  // A trip level below the 10 A the control stage reaches at the first reference step.
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise", "--trip-current-A", "8"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done"});
  const PairRun run = Finish(*drive, 30.0);
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  ASSERT_FALSE(run.summary["faults"].empty());
  EXPECT_EQ(run.summary["faults"][0]["name"], "peer_fault");
  EXPECT_NE(run.summary["faults"][0]["reason"].get<std::string>().find("0x8"), std::string::npos);
  EXPECT_LT(run.summary["peaks"]["abs_i_A"].get<double>(), 10.0);
}

TEST_F(Processes, ALoadStepBeyondTheMotorsCapabilityEndsInAFaultWithinFiftyMilliseconds) {
  // 20 N*m at t = 0.3 s: about twice what 10 A gives (2 ep Ip = 10.3 N*m). The rotor is
  // braked, reversed and driven backwards; the back-EMF then adds to the clamped voltage and
  // the current runs past its trip (measured: over_current 11.4 ms after the step). Either
  // trip is the safe state; the limits hold up to it.
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise", "--load-step", "0.3:20"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "paper", "--exit-when-done"});
  const PairRun run = Finish(*drive, 30.0);
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  ASSERT_FALSE(run.summary["faults"].empty()) << run.summary.dump(2);
  const nlohmann::json& f = run.summary["faults"][0];
  const std::string name = f["name"].get<std::string>();
  EXPECT_TRUE(name == "over_current" || name == "over_speed") << f.dump();
  EXPECT_GT(f["t_s"].get<double>(), 0.3);
  EXPECT_LT(f["t_s"].get<double>(), 0.3 + 0.05) << "within 50 ms of the step";
  EXPECT_LE(run.summary["peaks"]["abs_u_V"].get<double>(), 200.0 + 1e-9);
  EXPECT_LT(run.summary["peaks"]["abs_i_A"].get<double>(), 15.0) << "every sample before the trip";
}

TEST_F(Processes, AShortRealTimeRunCompletesWithoutFaults) {
  // This VM's vCPUs stall for milliseconds, at times tens of ms, whatever runs on them (see the
  // README). A stall while voltages are held on a spinning motor can run the current away, and
  // the safety nets then end the run on a fault, as they should. That is tested in lockstep,
  // where it is deterministic; here the nets are widened so the test measures real-time
  // operation itself: the timed sequence, the loop statistics and the identification. The
  // set-point lifetime too (20 periods, not 3): on a loaded machine (ctest -j2 beside it)
  // the drive is late by 3 periods a few times in a 50 ms identification, each coast restarts
  // it, and a 4th ends it (identification_interrupted: about one run in eight when measured
  // beside two compile jobs). scripts/soak measures the defaults.
  auto plant =
      StartPlant({"--timing", "realtime", "--no-noise", "--cpu", "0", "--priority", "70",
                  "--watchdog-ms", "500", "--trip-current-A", "0", "--hold-periods", "20"});
  auto drive = StartDrive({"--timing", "realtime", "--run", "paper", "--control-s", "0.1",
                           "--exit-when-done", "--max-missed", "5000", "--max-late-per-block", "0",
                           "--over-current-trip-A", "0", "--cpu", "1", "--priority", "80"});
  const PairRun run = Finish(*drive, 30.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  const nlohmann::json& s = run.summary;
  EXPECT_TRUE(s["faults"].empty()) << s.dump(2);
  EXPECT_EQ(s["loop"]["timing"], "realtime");
  EXPECT_GE(s["loop"]["cycles"].get<std::int64_t>(), 1500);
  EXPECT_GT(s["loop"]["wake_latency_us"]["max"].get<double>(), 0.0);
  // Real time adds the transport's sample-to-command delay to the zero-order hold, and the two
  // clocks are not synchronised: the estimates are looser than in lockstep (0.06 %), here
  // typically 0.2–1 %.
  for (const char* name : {"Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"}) {
    EXPECT_LT(std::abs(Param(s, "estimated", name) / Param(s, "true", name) - 1.0), 0.05) << name;
  }
}

/// The rotor's true speed and angle on bldc-plant's exit line (NaN when it has none).
std::pair<double, double> ExitRotor(const std::string& plant_log) {
  const std::pair<double, double> none{std::nan(""), std::nan("")};
  const auto number_after = [&plant_log](std::string_view label, double& value) {
    const std::size_t at = plant_log.find(label);
    if (at == std::string::npos) return false;
    const char* first = plant_log.c_str() + at + label.size();
    char* last = nullptr;
    value = std::strtod(first, &last);
    return last != first;
  };
  double w = 0.0, theta = 0.0;
  if (!number_after("rotor at w = ", w) || !number_after(" rad/s theta = ", theta)) return none;
  return {w, theta};
}

TEST_F(Processes, AnIdleDriveAndEmulatorRunAMinuteOfMotorTimeWithoutAFaultAndTheRotorAtRest) {
  // The paper's load as configured (0.01 N*m, active while driven) and the emulator's default
  // noise; nothing energises the motor. With the load acting always this faulted over_speed
  // at -1000 rad/s after 20 s (the next test).
  std::vector<std::string> plant_argv = {BLDC_PLANT_BIN, "--socket", Socket(),
                                         "--no-lcm",     "--timing", "lockstep"};
  auto plant = std::make_unique<ChildProcess>(plant_argv, PlantLog());
  ASSERT_TRUE(test::WaitForPath(Socket(), 10.0)) << test::ReadFile(PlantLog());
  auto drive = StartDrive({"--timing", "lockstep", "--run", "none", "--max-run-s", "60"});
  const PairRun run = Finish(*drive, 240.0);
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  EXPECT_TRUE(run.summary["faults"].empty()) << run.summary["faults"].dump();
  EXPECT_GE(run.summary["loop"]["cycles"].get<std::int64_t>(), 600'000);
  EXPECT_EQ(run.summary["peaks"]["abs_i_A"].get<double>(), 0.0);
  plant->Signal(SIGTERM);
  ASSERT_EQ(plant->WaitExit(10.0), 0);
  const auto [w, theta] = ExitRotor(test::ReadFile(PlantLog()));
  EXPECT_EQ(w, 0.0) << test::ReadFile(PlantLog());
  EXPECT_EQ(theta, 0.0) << test::ReadFile(PlantLog());
}

TEST_F(Processes, ThePapersConstantLoadActingAlwaysSpinsAnIdleRotorIntoOverSpeed) {
  auto plant = StartPlant({"--timing", "lockstep", "--no-noise", "--load-active", "always"});
  auto drive = StartDrive({"--timing", "lockstep", "--run", "none", "--max-run-s", "60"});
  const PairRun run = Finish(*drive, 240.0);
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  ASSERT_FALSE(run.summary["faults"].empty());
  EXPECT_EQ(run.summary["faults"][0]["name"], "over_speed");
  // −τL/J·t reaches −1000 rad/s at t = 1000·J/τL = 20 s.
  EXPECT_NEAR(run.summary["faults"][0]["t_s"].get<double>(), 20.0, 0.01);
}

/// Real-time paper runs at the default safety nets (the emulator's 50 ms watchdog, the
/// drive's 50 ms feedback timeout) in which `stalled` ("drive" or "plant") is stopped for
/// stall_ms once the drive is in CONTROL: a host stall, made on purpose. plant_extra: e.g.
/// stall absorbing off.
class RealTimeStalls : public Processes {
 protected:
  PairRun Run(const std::string& stalled, int stall_ms, std::vector<std::string> plant_extra) {
    std::vector<std::string> pa = {"--timing", "realtime",   "--no-noise", "--cpu",
                                   "0",        "--priority", "70"};
    pa.insert(pa.end(), plant_extra.begin(), plant_extra.end());
    auto plant = StartPlant(pa);
    // The link's stall handling is under test, not the drive's overrun net (its own tests):
    // a loaded host makes a real-time drive late now and then, so lateness does not end it.
    auto drive = StartDrive({"--timing", "realtime", "--run", "paper", "--control-s", "0.6",
                             "--exit-when-done", "--progress", "--cpu", "1", "--priority", "80",
                             "--max-late-per-block", "1000000"});
    // Stop once control runs (the progress line), so the stall falls inside the run.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (test::ReadFile(DriveLog()).find("CONTROL") == std::string::npos &&
           std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ChildProcess& victim = stalled == "drive" ? *drive : *plant;
    victim.Signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms));
    victim.Signal(SIGCONT);
    PairRun run = Finish(*drive, 30.0);
    plant->Signal(SIGTERM);
    plant->WaitExit(10.0);
    run.drive_log += test::ReadFile(PlantLog());
    return run;
  }
};

TEST_F(RealTimeStalls, TheEmulatorAbsorbsADrivesStallOfAHundredMillisecondsAndReportsIt) {
  const PairRun run = Run("drive", 100, {});
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  EXPECT_TRUE(run.summary["faults"].empty()) << run.summary["faults"].dump();
  EXPECT_GE(run.summary["link"]["stalls_absorbed"].get<std::int64_t>(), 1) << run.drive_log;
  EXPECT_GE(run.summary["link"]["stall_held_max_ms"].get<double>(), 80.0) << run.drive_log;
  EXPECT_NE(run.drive_log.find("host stalls absorbed by the emulator"), std::string::npos);
}

TEST_F(RealTimeStalls, WithoutAbsorbingADrivesStallTripsTheEmulatorsWatchdog) {
  const PairRun run = Run("drive", 100, {"--stall-absorb-periods", "0"});
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  ASSERT_FALSE(run.summary["faults"].empty());
  EXPECT_EQ(run.summary["faults"][0]["name"], "peer_fault") << run.summary["faults"].dump();
  EXPECT_EQ(run.summary["link"]["stalls_absorbed"].get<std::int64_t>(), 0);
}

TEST_F(RealTimeStalls, TheEmulatorsOwnStallIsHeldAndTheDriveWaitsForItsVerdict) {
  const PairRun run = Run("plant", 80, {});
  ASSERT_EQ(run.drive_exit, 0) << run.drive_log;
  EXPECT_TRUE(run.summary["faults"].empty()) << run.summary["faults"].dump();
  EXPECT_GE(run.summary["link"]["stalls_absorbed"].get<std::int64_t>(), 1) << run.drive_log;
  EXPECT_GE(run.summary["link"]["stall_held_max_ms"].get<double>(), 60.0) << run.drive_log;
}

TEST_F(RealTimeStalls, WithoutAbsorbingTheEmulatorsStallIsAFeedbackTimeout) {
  const PairRun run = Run("plant", 80, {"--stall-absorb-periods", "0"});
  ASSERT_EQ(run.drive_exit, 1) << run.drive_log;
  ASSERT_FALSE(run.summary["faults"].empty());
  EXPECT_EQ(run.summary["faults"][0]["name"], "feedback_timeout") << run.summary["faults"].dump();
}

TEST_F(RealTimeStalls, ADriveKilledDuringAnAbsorbedStallIsStillADisconnectAtOnce) {
  auto plant = std::make_unique<ChildProcess>(
      std::vector<std::string>{BLDC_PLANT_BIN, "--socket", Socket(), "--no-lcm", "--timing",
                               "realtime", "--no-noise"},
      PlantLog());  // not --quiet: its exit line is the evidence
  ASSERT_TRUE(test::WaitForPath(Socket(), 10.0)) << test::ReadFile(PlantLog());
  auto drive = StartDrive({"--timing", "realtime", "--run", "none"});
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (test::ReadFile(DriveLog()).find("bldc-drive:") == std::string::npos &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  drive->Signal(SIGSTOP);  // the emulator holds its time (its 50 ms watchdog would trip) ...
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  drive->Signal(SIGKILL);  // ... until the socket closes
  drive->WaitExit(5.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  plant->Signal(SIGTERM);
  ASSERT_EQ(plant->WaitExit(10.0), 0);
  const std::string log = test::ReadFile(PlantLog());
  // Held (a stall of the drive), then the close ends the hold: no watchdog trip, no stall
  // counted as absorbed (the drive never came back), none beyond the limit.
  EXPECT_NE(log.find(", 0 watchdog trips"), std::string::npos) << log;
  EXPECT_NE(log.find("; 0 beyond the limit"), std::string::npos) << log;
  EXPECT_NE(log.find("1 connections"), std::string::npos) << log;
}

TEST_F(Processes, ABadFlagOrAPeriodMismatchIsRefusedWithAMessageAndExitCodeTwo) {
  {
    ChildProcess bad({BLDC_DRIVE_BIN, "--period-us", "-5"}, DriveLog());
    EXPECT_EQ(bad.WaitExit(10.0), 2);
    EXPECT_NE(test::ReadFile(DriveLog()).find("--period-us"), std::string::npos);
  }
  auto plant = StartPlant({"--timing", "lockstep", "--period-us", "100"});
  auto drive = StartDrive({"--timing", "lockstep", "--period-us", "50"});
  const PairRun run = Finish(*drive, 10.0);
  EXPECT_EQ(run.drive_exit, 2);
  EXPECT_NE(run.drive_log.find("does not match"), std::string::npos) << run.drive_log;
}

}  // namespace
}  // namespace bldc
