// The real bldc-plant process behind EmulatorDriver: lockstep samples are bit-identical to an
// in-process MotorPlant (noise restarts included) and to RunScenario with the drive in the
// loop; the watchdog cuts the voltage; a killed plant is seen as kLinkLost; a bad flag exits 2;
// SIGTERM exits cleanly and removes the socket.

#include <gtest/gtest.h>
#include <signal.h>  // NOLINT(modernize-deprecated-headers): POSIX kill, SIGKILL, ...
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "bldc/core/control_core.hpp"
#include "bldc/drivers/emulator_driver.hpp"
#include "bldc/plant/motor_plant.hpp"
#include "bldc/rt/clock.hpp"
#include "bldc/sim/scenario.hpp"
#include "child_process.hpp"

#ifndef BLDC_PLANT_EXE
#error "BLDC_PLANT_EXE (path of bldc-plant) must be defined by the build"
#endif

namespace bldc::plant::app {
namespace {

using drivers::DriverStatus;
using drivers::EmulatorDriver;
using drivers::EmulatorDriverConfig;
using drivers::Feedback;
using rt::MonotonicNowNs;
using test::ChildProcess;
using wire::DriveModeCode;
constexpr std::int64_t kMs = 1'000'000;
using namespace std::chrono_literals;

std::string TempPath(const std::string& tag, const char* ext) {
  return "/tmp/bldc-plant-test-" + std::to_string(::getpid()) + "-" + tag + ext;
}

bool PathExists(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

/// Removes the files at the end (declared before the process, so it runs after the reaping).
struct RemoveOnExit {
  std::vector<std::string> paths;
  ~RemoveOnExit() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
};

/// A running bldc-plant on a fresh socket, with its stderr in a file.
struct Plant {
  std::string socket;
  RemoveOnExit files;  // a killed plant leaves its socket behind; the stderr file always
  ChildProcess process;
  Plant(const std::string& tag, std::vector<std::string> flags)
      : socket(TempPath(tag, ".sock")),
        files{{socket, TempPath(tag, ".err")}},
        process(Args(socket, std::move(flags)), TempPath(tag, ".err")) {}
  static std::vector<std::string> Args(const std::string& socket, std::vector<std::string> flags) {
    std::vector<std::string> a{BLDC_PLANT_EXE, "--socket", socket};
    if (std::find(flags.begin(), flags.end(), "--lcm-url") == flags.end()) a.push_back("--no-lcm");
    // The in-process references use MotorPlant's default integrator, CVODE.
    if (std::find(flags.begin(), flags.end(), "--integrator") == flags.end()) {
      a.insert(a.end(), {"--integrator", "cvode"});
    }
    // A real-time plant runs SCHED_FIFO (best effort: a warning where it is not granted). The
    // tests count its periods against the wall clock (a 20 ms watchdog, a set-point 50 periods
    // old), and on a loaded machine a SCHED_OTHER plant gets too few of them: with two busy
    // processes beside it, it once stepped under 3 periods in 2 ms, and the "stale" set-point
    // was applied as fresh.
    const auto realtime = std::find(flags.begin(), flags.end(), "realtime");
    if (realtime != flags.end() &&
        std::find(flags.begin(), flags.end(), "--priority") == flags.end()) {
      a.insert(a.end(), {"--priority", "60"});
    }
    a.insert(a.end(), flags.begin(), flags.end());
    return a;
  }
  /// Stops the plant with SIGTERM, expects a clean exit (0) and returns its stderr.
  std::string Terminate() {
    process.Signal(SIGTERM);
    EXPECT_EQ(process.Wait(5s), 0);
    return process.Stderr();
  }
  EmulatorDriverConfig Driver(bool lockstep) const {
    EmulatorDriverConfig c;
    c.socket_path = socket;
    c.connect_timeout_ns = 5000 * kMs;
    c.timing = lockstep ? core::Timing::kLockstep : core::Timing::kRealtime;
    return c;
  }
};

/// The fixed voltage sequence of the bit-identity test [V]: three phase-shifted sines.
core::PhaseArray TestVoltage(int n) {
  const double w = 2.0 * std::numbers::pi / 80.0;
  return {15.0 * std::sin(w * n), 15.0 * std::sin(w * n - 2.0944), 15.0 * std::sin(w * n + 2.0944)};
}

void ExpectSameSample(const Feedback& fb, const core::Measurement& m, const core::MotorState& x,
                      double tau_Nm, int n) {
  ASSERT_TRUE(SameBits(fb.measurement.t_s, m.t_s)) << "sample " << n;
  for (std::size_t k = 0; k < 3; ++k) {
    ASSERT_TRUE(SameBits(fb.measurement.i_A[k], m.i_A[k]))
        << "sample " << n << " phase " << k << ": " << fb.measurement.i_A[k] << " vs " << m.i_A[k];
    ASSERT_TRUE(SameBits(fb.truth.i_A[k], x.i_A[k])) << "sample " << n << " phase " << k;
  }
  ASSERT_TRUE(SameBits(fb.measurement.omega_rad_s, m.omega_rad_s)) << "sample " << n;
  ASSERT_TRUE(SameBits(fb.measurement.theta_rad, m.theta_rad)) << "sample " << n;
  ASSERT_TRUE(SameBits(fb.truth.omega_rad_s, x.omega_rad_s)) << "sample " << n;
  ASSERT_TRUE(SameBits(fb.truth.theta_rad, x.theta_rad)) << "sample " << n;
  ASSERT_TRUE(SameBits(fb.tau_load_Nm, tau_Nm)) << "sample " << n;
}

/// Real time: takes every sample queued now, in order (Read hands them over one a call), calling
/// on_sample(status) for each (kOk, or kPeerFault with the sample filled in); returns the status
/// that ended it: kNoNewSample once the queue is empty, else what went wrong.
template <typename OnSample>
DriverStatus DrainQueued(EmulatorDriver& driver, Feedback& fb, OnSample&& on_sample) {
  for (;;) {
    const DriverStatus s = driver.Read(fb, 0);
    if (s != DriverStatus::kOk && s != DriverStatus::kPeerFault) return s;
    on_sample(s);
  }
}

/// Real time: waits for a sample, then takes every one queued: fb holds the newest.
DriverStatus ReadNewest(EmulatorDriver& driver, Feedback& fb) {
  DriverStatus s = DriverStatus::kNoNewSample;
  while ((s = driver.Read(fb, MonotonicNowNs() + 100 * kMs)) == DriverStatus::kNoNewSample) {
  }
  if (s != DriverStatus::kOk) return s;
  const DriverStatus end = DrainQueued(driver, fb, [](DriverStatus) {});
  return end == DriverStatus::kNoNewSample ? DriverStatus::kOk : end;
}

TEST(PlantProcess, LockstepSamplesAreBitIdenticalToAnInProcessPlantIncludingTheNoiseRestart) {
  constexpr int kPeriods = 600;
  constexpr int kModeChange = 300;  // the first "control" command answers sample 300
  Plant plant("bits", {"--seed", "7", "--load-step", "0.0237:0.02"});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();
  EXPECT_EQ(driver.Hello().period_s, 1e-4);
  EXPECT_EQ(driver.Hello().params.L_H, core::PaperMotor().L_H);
  EXPECT_EQ(driver.Hello().seed, 7u);

  PlantConfig cfg;
  cfg.params = core::PaperMotor();
  cfg.load.constant_Nm = 0.01;
  cfg.load.steps = {LoadStep{0.0237, 0.02}};
  cfg.noise.mode = NoiseMode::kSnr;
  cfg.noise.snr_db = 20.0;
  cfg.noise.seed = 7;
  cfg.noise.encoder_counts_per_rev = core::kDefaultEncoderCountsPerRev;  // bldc-plant's default
  MotorPlant reference(cfg);
  MotorPlant no_restart(cfg);  // proves the comparison would catch a missing restart
  bool restart_matters = false;

  ASSERT_EQ(driver.Enable(), DriverStatus::kOk);
  for (int n = 0; n < kPeriods; ++n) {
    Feedback fb;
    ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk) << "sample " << n;
    const core::Measurement m = reference.Sample();
    const core::Measurement m_no_restart = no_restart.Sample();
    if (!SameBits(m.i_A[0], m_no_restart.i_A[0])) restart_matters = true;
    ASSERT_EQ(fb.sequence, n);
    ExpectSameSample(fb, m, reference.TrueState(), reference.LoadTorque_Nm(), n);
    if (HasFatalFailure()) return;
    // Command n is computed from sample n in the drive's mode: kIdentify (a change from the
    // plant's initial kIdle) from sample 0, kControl from sample kModeChange. The plant restarts
    // its SNR window before answering each change.
    const DriveModeCode mode = n < kModeChange ? DriveModeCode::kIdentify : DriveModeCode::kControl;
    if (n == 0 || n == kModeChange) reference.RestartNoiseStatistics();
    const core::PhaseArray u = TestVoltage(n);
    ASSERT_EQ(driver.Write(u, mode), DriverStatus::kOk);
    ASSERT_EQ(reference.Step(u, 1e-4), Status::kOk);
    ASSERT_EQ(no_restart.Step(u, 1e-4), Status::kOk);
  }
  EXPECT_TRUE(restart_matters);
  EXPECT_EQ(driver.Stats().last_sample.status, 0u);
  ASSERT_EQ(driver.RequestShutdown(MonotonicNowNs() + 1000 * kMs), DriverStatus::kOk);
  EXPECT_EQ(plant.process.Wait(5s), 0) << plant.process.Stderr();
  EXPECT_FALSE(PathExists(plant.socket));
}

TEST(PlantProcess, TheControlCoreThroughTheProcessSeesExactlyTheSamplesOfRunScenario) {
  sim::ScenarioConfig cfg = sim::PaperScenario();
  cfg.plant.noise.mode = NoiseMode::kSnr;
  cfg.plant.noise.snr_db = 20.0;
  cfg.plant.noise.seed = 11;
  cfg.control_s = 0.01;
  cfg.record_trace = true;
  const sim::ScenarioResult expected = sim::RunScenario(cfg);
  ASSERT_EQ(expected.control_status, core::PlausibilityStatus::kOk);
  const int n_identify =
      static_cast<int>(std::lround(cfg.identification_s / cfg.drive.core.period_s));
  ASSERT_EQ(expected.trace.size(), static_cast<std::size_t>(n_identify + 100));

  Plant plant("scenario", {"--seed", "11"});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();
  core::ControlCore drive(cfg.drive.core);
  drive.StartIdentification(cfg.identification_s);
  driver.Enable();
  for (std::size_t n = 0; n < expected.trace.size(); ++n) {
    Feedback fb;
    ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk) << n;
    const sim::TraceSample& want = expected.trace[n];
    ExpectSameSample(fb, want.telemetry.measurement, want.truth, want.tau_load_Nm,
                     static_cast<int>(n));
    if (HasFatalFailure()) return;
    const core::PhaseArray u = drive.Step(fb.measurement);
    for (std::size_t k = 0; k < 3; ++k) ASSERT_TRUE(SameBits(u[k], want.telemetry.u_V[k])) << n;
    const DriveModeCode mode = drive.stage() == core::DriveState::kControl
                                   ? DriveModeCode::kControl
                                   : DriveModeCode::kIdentify;
    ASSERT_EQ(driver.Write(u, mode), DriverStatus::kOk);
    if (static_cast<int>(n) + 1 == n_identify) {
      ASSERT_EQ(drive.StartControl(), core::PlausibilityStatus::kOk);
      // As the drive's state machine does while the refined estimate, due after this run's
      // 10 ms of control (refine_after_s), is on its way.
      drive.HoldUntilRefined(true);
    }
  }
  driver.RequestShutdown(MonotonicNowNs() + 1000 * kMs);
  EXPECT_EQ(plant.process.Wait(5s), 0) << plant.process.Stderr();
}

TEST(PlantProcess, InRealTimeTheWatchdogZeroesTheVoltageAndFlagsTheSamplesWhenCommandsStop) {
  // A huge inertia and no load keep the rotor still: the phases are plain R-L circuits, so the
  // currents rise towards u/R while the command is held and decay with L/R after the trip.
  // --hold-periods 0: the set-point lifetime (tested below) would open the bridge first.
  // --stall-absorb-periods 0: the silence is the point, not a host stall to hold time over.
  Plant plant("watchdog", {"--timing", "realtime", "--watchdog-ms", "20", "--hold-periods", "0",
                           "--load-Nm", "0", "--J-kgm2", "1000", "--stall-absorb-periods", "0"});
  EmulatorDriver driver(plant.Driver(false));
  driver.Open();
  driver.Enable();
  const core::PhaseArray u{2.0, -1.0, -1.0};
  ASSERT_EQ(driver.Write(u, DriveModeCode::kIdentify), DriverStatus::kOk);
  const std::int64_t written_ns = MonotonicNowNs();

  std::int64_t tripped_after_ns = -1;
  double i_before_trip_A = 0.0;  // the largest current while the command was held
  double i_last_A = 0.0;
  bool saw_applied_voltage = false;
  bool zero_after_trip = true;
  Feedback fb;
  while (MonotonicNowNs() - written_ns < 80 * kMs) {
    const DriverStatus s = DrainQueued(driver, fb, [&](DriverStatus) {
      const wire::SampleFrame& f = driver.Stats().last_sample;
      const double i = std::abs(fb.truth.i_A[0]);
      if ((fb.peer_status & wire::kStatusWatchdogTripped) != 0) {
        if (tripped_after_ns < 0) tripped_after_ns = MonotonicNowNs() - written_ns;
        if (f.u_V[0] != 0.0 || (f.flags & wire::kSampleBridgeEnabled) != 0) {
          zero_after_trip = false;
        }
      } else {
        ASSERT_LT(tripped_after_ns, 0) << "the bit must stay set once tripped";
        if (f.command_sequence == 1 && f.u_V[0] == u[0]) saw_applied_voltage = true;
        i_before_trip_A = std::max(i_before_trip_A, i);
      }
      i_last_A = i;
    });
    ASSERT_EQ(s, DriverStatus::kNoNewSample);
    std::this_thread::sleep_for(200us);
  }
  EXPECT_TRUE(saw_applied_voltage);
  ASSERT_GT(tripped_after_ns, 0) << "no watchdog bit within 80 ms";
  std::printf("watchdog bit seen %.2f ms after the last command\n",
              static_cast<double>(tripped_after_ns) * 1e-6);
  EXPECT_GE(tripped_after_ns, 19 * kMs);
  EXPECT_LE(tripped_after_ns, 20 * kMs + 15 * kMs) << "20 ms watchdog + 15 ms margin";
  EXPECT_TRUE(zero_after_trip) << "after the trip the samples must show zero voltage, bridge off";
  EXPECT_GT(i_before_trip_A, 0.8 * 2.0 / 0.7) << "the current rises towards u/R = 2.86 A";
  EXPECT_LT(i_last_A, 0.05 * i_before_trip_A) << "decays with L/R = 4.1 ms once the bridge is off";
  const std::string err = plant.Terminate();
  EXPECT_NE(err.find("1 watchdog trips"), std::string::npos) << err;
}

TEST(PlantProcess, InRealTimeASetPointOutlivingItsLifetimeCoastsTheBridgeUntilTheNext) {
  // The default lifetime, 3 periods: one command, then none. The bridge must be open from the
  // 4th period on (zero volts, no current, no watchdog bit: not a fault) and a new command
  // closes it again at once.
  // --stall-absorb-periods 0: else the silence after the command holds the time instead.
  Plant plant("coast", {"--timing", "realtime", "--load-Nm", "0", "--J-kgm2", "1000",
                        "--stall-absorb-periods", "0"});
  EmulatorDriver driver(plant.Driver(false));
  driver.Open();
  driver.Enable();
  const core::PhaseArray u{2.0, -1.0, -1.0};
  Feedback fb;
  // What the samples show after a set-point, over a while: the periods seen driven by it and
  // the samples seen coasting after them.
  struct Watch {
    std::int64_t first_driven = -1, last_driven = -1, coasted = 0;
    bool driven_after_coast = false;
  };
  const auto watch = [&](std::int64_t duration_ns) {
    Watch w;
    const std::int64_t t0 = MonotonicNowNs();
    while (MonotonicNowNs() - t0 < duration_ns) {
      const DriverStatus end = DrainQueued(driver, fb, [&](DriverStatus s) {
        EXPECT_NE(s, DriverStatus::kPeerFault) << "a late set-point is no fault";
        const wire::SampleFrame& f = driver.Stats().last_sample;
        const auto period = static_cast<std::int64_t>(f.sequence);
        if ((f.flags & wire::kSampleBridgeEnabled) != 0 && f.u_V[0] == u[0]) {
          if (w.first_driven < 0) w.first_driven = period;
          w.last_driven = period;
          if (w.coasted > 0) w.driven_after_coast = true;
        } else if (w.first_driven >= 0) {
          EXPECT_EQ(f.u_V[0], 0.0);
          EXPECT_EQ(fb.truth.i_A[0], 0.0) << "an open bridge carries no current";
          ++w.coasted;
        }
      });
      EXPECT_EQ(end, DriverStatus::kNoNewSample);
      std::this_thread::sleep_for(50us);
    }
    return w;
  };
  // A set-point answers the newest sample the driver returned: read up to it just before
  // writing. On a loaded machine (the TSan build, two busy processes beside it) the test may
  // be descheduled for 3 periods between that Read and the Write, and the plant then rightly
  // refuses the set-point as stale. So fresh set-points are written one at a time, each
  // watched for 20 ms, until one is seen driving.
  const auto drive_and_watch = [&] {
    Watch w;
    for (int attempt = 0; attempt < 20 && w.first_driven < 0; ++attempt) {
      EXPECT_EQ(ReadNewest(driver, fb), DriverStatus::kOk);
      EXPECT_EQ(driver.Write(u, DriveModeCode::kIdentify), DriverStatus::kOk);
      w = watch(20 * kMs);
    }
    return w;
  };
  const Watch first = drive_and_watch();
  ASSERT_GE(first.first_driven, 0) << "no set-point drove the bridge in 20 tries";
  // Every period is seen: the ones driven lie within the 3-period lifetime.
  EXPECT_LE(first.last_driven - first.first_driven + 1, 3) << "driven beyond the lifetime";
  EXPECT_GT(first.coasted, 10);
  EXPECT_FALSE(first.driven_after_coast) << "driven again after coasting, with no new command";
  // A new set-point drives the bridge again.
  const Watch second = drive_and_watch();
  EXPECT_GT(second.first_driven, first.last_driven) << "a new set-point did not drive it";
  const std::string err = plant.Terminate();
  EXPECT_NE(err.find("0 watchdog trips"), std::string::npos) << err;
  EXPECT_NE(err.find("late set-points coasted"), std::string::npos) << err;
  EXPECT_EQ(err.find(" 0 late set-points coasted"), std::string::npos) << err;
}

TEST(PlantProcess, InRealTimeASetPointComputedFromAnOldSampleIsRefused) {
  // A drive that stalls between its read and its write: the set-point names a sample 50
  // periods old, far beyond the 3-period lifetime, and must never reach the bridge.
  // --stall-absorb-periods 0: else the "stall" holds the time and the set-point stays fresh.
  Plant plant("stale", {"--timing", "realtime", "--load-Nm", "0", "--J-kgm2", "1000",
                        "--stall-absorb-periods", "0"});
  EmulatorDriver driver(plant.Driver(false));
  driver.Open();
  driver.Enable();
  Feedback fb;
  while (driver.Read(fb, 0) != DriverStatus::kOk) std::this_thread::sleep_for(10us);
  std::this_thread::sleep_for(5ms);  // the "stall": 50 periods
  const core::PhaseArray u{2.0, -1.0, -1.0};
  ASSERT_EQ(driver.Write(u, DriveModeCode::kIdentify), DriverStatus::kOk);
  const std::int64_t start_ns = MonotonicNowNs();
  while (MonotonicNowNs() - start_ns < 10 * kMs) {
    DrainQueued(driver, fb, [&](DriverStatus) {
      const wire::SampleFrame& f = driver.Stats().last_sample;
      ASSERT_EQ(f.flags & wire::kSampleBridgeEnabled, 0) << "a stale set-point drove it";
      ASSERT_EQ(f.u_V[0], 0.0);
    });
    std::this_thread::sleep_for(50us);
  }
  const std::string err = plant.Terminate();
  EXPECT_NE(err.find("1 stale set-points refused"), std::string::npos) << err;
}

TEST(PlantProcess, InLockstepACommandAfterAStallIsAnsweredWithTheWatchdogBit) {
  // 25 ms, not less: a "timely" command must stay timely on a loaded machine under TSan (at
  // 5 ms it was late there about one run in six).
  Plant plant("lockwd", {"--watchdog-ms", "25", "--no-noise"});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();
  driver.Enable();
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk);
  ASSERT_EQ(driver.Write({1, 1, 1}, DriveModeCode::kIdentify), DriverStatus::kOk);
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk);
  std::this_thread::sleep_for(100ms);  // the drive stalls past the watchdog
  ASSERT_EQ(driver.Write({1, 1, 1}, DriveModeCode::kIdentify), DriverStatus::kOk);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kPeerFault);
  EXPECT_NE(fb.peer_status & wire::kStatusWatchdogTripped, 0u);
  ASSERT_EQ(driver.Write({1, 1, 1}, DriveModeCode::kIdentify), DriverStatus::kOk);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk)
      << "a timely command re-arms the watchdog and clears the bit";
  driver.RequestShutdown(MonotonicNowNs() + 1000 * kMs);
  EXPECT_EQ(plant.process.Wait(5s), 0);
}

TEST(PlantProcess, KillingThePlantMakesReadReturnLinkLostWithinAFewPeriods) {
  Plant plant("kill", {"--timing", "realtime"});
  EmulatorDriver driver(plant.Driver(false));
  driver.Open();
  Feedback fb;
  int samples = 0;
  const std::int64_t start = MonotonicNowNs();
  while (samples < 20 && MonotonicNowNs() - start < 2000 * kMs) {
    DrainQueued(driver, fb, [&](DriverStatus) { ++samples; });
    std::this_thread::sleep_for(50us);
  }
  ASSERT_GE(samples, 20);
  const std::int64_t killed_ns = MonotonicNowNs();
  plant.process.Signal(SIGKILL);
  DriverStatus s = DriverStatus::kOk;
  while (s != DriverStatus::kLinkLost && MonotonicNowNs() - killed_ns < 1000 * kMs) {
    s = DrainQueued(driver, fb, [](DriverStatus) {});  // the samples sent before it died
    std::this_thread::sleep_for(20us);
  }
  const double detected_ms = static_cast<double>(MonotonicNowNs() - killed_ns) * 1e-6;
  EXPECT_EQ(s, DriverStatus::kLinkLost);
  EXPECT_LT(detected_ms, 20.0);
  RecordProperty("link_lost_after_kill_ms", std::to_string(detected_ms));
  std::printf("link lost %.3f ms after SIGKILL\n", detected_ms);
  EXPECT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kLinkLost);
  EXPECT_FALSE(driver.Health().connected);
}

TEST(PlantProcess, KillingThePlantDuringALockstepWaitEndsTheWaitWithLinkLost) {
  Plant plant("killstep", {});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();
  Feedback fb;
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk);
  plant.process.Signal(SIGSTOP);  // it cannot answer now
  ASSERT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kOk);
  std::thread killer([&] {
    std::this_thread::sleep_for(10ms);
    plant.process.Signal(SIGKILL);
  });
  const std::int64_t start = MonotonicNowNs();
  EXPECT_EQ(driver.Read(fb, start + 2000 * kMs), DriverStatus::kLinkLost);
  EXPECT_LT(MonotonicNowNs() - start, 500 * kMs) << "well before the deadline";
  killer.join();
}

TEST(PlantProcess, WithTelemetryOnThePlantPublishesFromItsOwnThreadAndDropsNothing) {
  Plant plant("lcm", {"--lcm-url", "memq://"});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();
  driver.Enable();
  Feedback fb;
  for (int n = 0; n < 200; ++n) {
    ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk) << n;
    ASSERT_EQ(driver.Write(TestVoltage(n), DriveModeCode::kIdentify), DriverStatus::kOk);
  }
  driver.RequestShutdown(MonotonicNowNs() + 1000 * kMs);
  EXPECT_EQ(plant.process.Wait(5s), 0);
  const std::string err = plant.process.Stderr();
  EXPECT_NE(err.find("LCM memq://"), std::string::npos) << err;
  EXPECT_NE(err.find("200 periods"), std::string::npos) << err;
  EXPECT_NE(err.find(" 0 telemetry drops"), std::string::npos) << err;
}

TEST(PlantProcess, ABadFlagValueExitsTwoWithAMessageNamingTheFlag) {
  Plant plant("badflag", {"--period-us", "-5"});
  EXPECT_EQ(plant.process.Wait(5s), 2);
  const std::string err = plant.process.Stderr();
  EXPECT_NE(err.find("--period-us"), std::string::npos) << err;
  EXPECT_NE(err.find("-5"), std::string::npos) << err;
  EXPECT_FALSE(PathExists(plant.socket));
}

TEST(PlantProcess, SigtermStopsThePlantCleanlyRemovingTheSocketAndPrintingASummary) {
  Plant plant("sigterm", {});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();  // the socket exists once this returns
  EXPECT_TRUE(PathExists(plant.socket));
  const std::string err = plant.Terminate();
  EXPECT_FALSE(PathExists(plant.socket));
  EXPECT_NE(err.find("bldc-plant: lockstep"), std::string::npos) << "start banner: " << err;
  EXPECT_NE(err.find("exit (stop signal)"), std::string::npos) << err;
}

TEST(PlantProcess, MaxPeriodsEndsTheRunAfterThatManyCommands) {
  Plant plant("maxp", {"--max-periods", "5", "--no-noise"});
  EmulatorDriver driver(plant.Driver(true));
  driver.Open();
  Feedback fb;
  for (int n = 0; n < 5; ++n) {
    ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk) << n;
    ASSERT_EQ(driver.Write({0, 0, 0}, DriveModeCode::kIdle), DriverStatus::kOk);
  }
  ASSERT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kOk);
  EXPECT_EQ(fb.sequence, 5);
  EXPECT_EQ(plant.process.Wait(5s), 0);
  // Through the shared-memory ring a Write does not see the close; the Read after it does.
  const DriverStatus written = driver.Write({0, 0, 0}, DriveModeCode::kIdle);
  EXPECT_TRUE(written == DriverStatus::kOk || written == DriverStatus::kLinkLost);
  EXPECT_EQ(driver.Read(fb, MonotonicNowNs() + 2000 * kMs), DriverStatus::kLinkLost);
  EXPECT_NE(plant.process.Stderr().find("5 periods"), std::string::npos) << plant.process.Stderr();
}

}  // namespace
}  // namespace bldc::plant::app
