// CanInverterServer (bldc-plant --can-if) in-process over FakeCanLink: the inverter's side of
// the protocol (probe, lockstep stepping, E2E rejection, watchdog and over-current Fault
// frames, the fault reset, heartbeats), and the paper's scenario through CanDriver against it,
// scored against the in-process simulation (the emulator link gives the same numbers as that
// simulation bit for bit: test/server/processes_test.cpp).

#include "can_inverter_server.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "../support/alloc_counter.hpp"
#include "../support/fake_can_bus.hpp"
#include "bldc/core/drive_state_machine.hpp"
#include "bldc/drivers/can_driver.hpp"
#include "bldc/report/run_summary.hpp"
#include "bldc/rt/clock.hpp"
#include "bldc/sim/scenario.hpp"

namespace bldc::plant::app {
namespace {

using drivers::DriverStatus;
using transport::CanStatus;
using wire::CanFrame;
using wire::DriveModeCode;
constexpr std::uint8_t kNode = 5;

PlantAppOptions Options() {
  PlantAppOptions o;
  o.can_interface = "fake";
  o.node_id = kNode;
  o.lcm = false;
  o.quiet = true;
  o.noise = false;
  return o;
}

/// The drive's end of the link, by hand: sends Commands, collects the inverter's frames.
struct Drive {
  explicit Drive(test::FakeCanBus& b) : bus(b) {}
  /// basis_age_us: how much older than the newest Feedback collected the set-point claims to
  /// be (0: computed from it, as CanDriver does).
  void Command(const core::PhaseArray& u, bool enable, bool sync = false,
               DriveModeCode mode = DriveModeCode::kIdentify, std::uint32_t basis_age_us = 0) {
    wire::InverterCommand c;
    c.alive_counter = counter++;
    c.basis_time_us = feedback.sample_time_us - basis_age_us;
    c.enable = enable;
    c.sync_request = sync;
    c.mode = mode;
    c.u_V = {u[0], u[1], u[2]};
    CanFrame f{};
    ASSERT_EQ(wire::Encode(c, kNode, f), wire::CanCodecStatus::kOk);
    ASSERT_EQ(bus.Send(f, 0), CanStatus::kOk);
  }
  /// Takes every queued frame; counts and keeps the newest of each kind.
  void Collect() {
    CanFrame f{};
    while (bus.Receive(f, 0) == CanStatus::kOk) {
      if (wire::Decode(f, kNode, feedback) == wire::CanCodecStatus::kOk) {
        ++feedbacks;
      } else if (wire::Decode(f, kNode, fault) == wire::CanCodecStatus::kOk) {
        ++faults;
      } else if (wire::Decode(f, kNode, heartbeat) == wire::CanCodecStatus::kOk) {
        ++heartbeats;
      }
    }
  }
  test::FakeCanBus& bus;
  std::uint8_t counter = 0;
  wire::InverterFeedback feedback{};
  wire::InverterFault fault{};
  wire::InverterHeartbeat heartbeat{};
  int feedbacks = 0, faults = 0, heartbeats = 0;
};

TEST(CanInverterServer, AProbeIsAnsweredWithoutSteppingAndEachSetPointStepsOnePeriod) {
  test::FakeCanLink link;
  CanInverterServer inverter(Options(), link.B(), nullptr);
  Drive drive(link.A());
  drive.Command({0.0, 0.0, 0.0}, false, /*sync=*/true);
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(drive.feedbacks, 1);
  EXPECT_EQ(drive.feedback.sample_time_us, 0u);
  EXPECT_EQ(inverter.Stage().Latest().period, 0);
  EXPECT_GE(drive.heartbeats, 1);       // the first one at start
  EXPECT_EQ(drive.heartbeat.state, 1);  // ready

  drive.Command({10.0, -10.0, 0.0}, true);
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(drive.feedbacks, 2);
  EXPECT_EQ(drive.feedback.sample_time_us, 100u);
  EXPECT_TRUE(drive.feedback.bridge_enabled);
  EXPECT_NEAR(drive.feedback.u_V[0], 10.0, 0.005);
  EXPECT_NEAR(drive.feedback.u_V[1], -10.0, 0.005);
  EXPECT_GT(drive.feedback.i_A[0], 0.0);
  EXPECT_EQ(drive.feedback.status, 0u);
  EXPECT_EQ(inverter.Stage().Latest().period, 1);
  EXPECT_EQ(inverter.Summary().sync_requests, 1u);
  EXPECT_EQ(inverter.Summary().commands, 2u);
}

TEST(CanInverterServer, ASetPointOlderThanItsLifetimeIsRefusedAndADisableNever) {
  test::FakeCanLink link;
  CanInverterServer inverter(Options(), link.B(), nullptr);  // lifetime: 3 periods
  Drive drive(link.A());
  drive.Command({0.0, 0.0, 0.0}, false, /*sync=*/true);
  inverter.Poll();
  drive.Collect();
  drive.Command({1.0, 0.0, -1.0}, true, false, DriveModeCode::kIdentify, 200);  // 2 old: fine
  inverter.Poll();
  drive.Collect();
  EXPECT_NEAR(drive.feedback.u_V[0], 1.0, 0.005);
  drive.Command({50.0, 0.0, -50.0}, true, false, DriveModeCode::kIdentify, 300);  // 3: stale
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(inverter.Summary().stale_setpoints, 1u);
  // The stale 50 V never reached the bridge, and the 1 V set-point, 3 periods old by now,
  // has outlived its lifetime: the bridge coasted over the period.
  EXPECT_EQ(drive.feedback.u_V[0], 0.0);
  EXPECT_FALSE(drive.feedback.bridge_enabled);
  EXPECT_EQ(inverter.Summary().coast_events, 1u);
  drive.Command({0.0, 0.0, 0.0}, false, false, DriveModeCode::kIdle, 100'000);  // a disable
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(inverter.Summary().stale_setpoints, 1u) << "switching off is always timely";
  EXPECT_FALSE(drive.feedback.bridge_enabled);
}

TEST(CanInverterServer, CorruptedRepeatedAndMisaddressedCommandsAreNeverActedOn) {
  test::FakeCanLink link;
  CanInverterServer inverter(Options(), link.B(), nullptr);
  Drive drive(link.A());
  drive.Command({1.0, 0.0, -1.0}, true);
  inverter.Poll();
  ASSERT_EQ(inverter.Stage().Latest().period, 1);

  link.A().Faults().corrupt_next = 1;
  link.A().Faults().corrupt_byte = 7;
  drive.Command({50.0, 0.0, -50.0}, true);
  inverter.Poll();
  link.A().Faults().duplicate_next = 1;
  drive.Command({2.0, 0.0, -2.0}, true);  // the first copy steps, the second is a repeat
  inverter.Poll();
  {  // encoded for node 6, sent on node 5's ID: the data ID in the CRC does not match
    wire::InverterCommand c;
    c.alive_counter = drive.counter++;
    c.enable = true;
    c.u_V = {100.0, 0.0, -100.0};
    CanFrame f{};
    ASSERT_EQ(wire::Encode(c, 6, f), wire::CanCodecStatus::kOk);
    f.id = wire::InverterCanId(wire::InverterMessage::kCommand, kNode);
    ASSERT_EQ(link.A().Send(f, 0), CanStatus::kOk);
  }
  inverter.Poll();
  EXPECT_EQ(inverter.Stage().Latest().period, 2);
  EXPECT_EQ(inverter.Summary().e2e_rejected, 3u);
  EXPECT_NEAR(inverter.Stage().Latest().u_V[0], 2.0, 1e-12);
}

TEST(CanInverterServer, TheWatchdogZeroesTheVoltageAndSendsOneFaultFrame) {
  test::FakeCanLink link;
  PlantAppOptions o = Options();
  o.watchdog_ms = 5.0;
  CanInverterServer inverter(o, link.B(), nullptr);
  Drive drive(link.A());
  drive.Command({20.0, -20.0, 0.0}, true);
  inverter.Poll();
  drive.Collect();
  ASSERT_TRUE(inverter.Stage().Latest().bridge_on);
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  inverter.Poll();
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(drive.faults, 1);
  EXPECT_EQ(drive.fault.fault_bits & wire::kStatusWatchdogTripped, wire::kStatusWatchdogTripped);
  EXPECT_EQ(inverter.Summary().fault_frames_sent, 1u);
  // The next set-point re-arms it; its Feedback still carries the bit so the drive learns.
  drive.Command({20.0, -20.0, 0.0}, true);
  inverter.Poll();
  drive.Collect();
  EXPECT_NE(drive.feedback.status & wire::kStatusWatchdogTripped, 0u);
  drive.Command({20.0, -20.0, 0.0}, true);
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(drive.feedback.status, 0u);
}

TEST(CanInverterServer, AnOverCurrentTripLatchesUntilADisabledCommand) {
  test::FakeCanLink link;
  PlantAppOptions o = Options();
  o.trip_current_A = 2.0;
  CanInverterServer inverter(o, link.B(), nullptr);
  Drive drive(link.A());
  for (int k = 0; k < 200 && drive.faults == 0; ++k) {
    drive.Command({100.0, -100.0, 0.0}, true);
    inverter.Poll();
    drive.Collect();
  }
  ASSERT_EQ(drive.faults, 1) << "no over-current trip";
  EXPECT_NE(drive.fault.fault_bits & wire::kStatusOverCurrent, 0u);
  EXPECT_FALSE(drive.feedback.bridge_enabled);
  drive.Command({100.0, -100.0, 0.0}, true);  // still latched
  inverter.Poll();
  drive.Collect();
  EXPECT_FALSE(drive.feedback.bridge_enabled);
  EXPECT_NE(drive.feedback.status & wire::kStatusOverCurrent, 0u);
  EXPECT_EQ(drive.faults, 1);             // a Fault frame per new condition, not per period
  drive.Command({0.0, 0.0, 0.0}, false);  // the fault reset
  inverter.Poll();
  drive.Collect();
  EXPECT_EQ(drive.feedback.status & wire::kStatusOverCurrent, 0u);
}

/// The paper's scenario through CanDriver against the virtual inverter, both in this thread:
/// the inverter answers from inside the driver's Send (FakeCanBus::SetOnFrameQueued), so the
/// loop is the drive server's lockstep cycle (Read, Cycle, Write) with a CAN link in between.
struct CanRun {
  core::IdentifiedParams estimate{};
  report::RunSummary summary{};
  drivers::LinkHealth link{};
  int cycles = 0;
  std::size_t allocations_in_control = 0;
};

CanRun RunPaperOverCan(const sim::ScenarioConfig& sc, const PlantAppOptions& o) {
  test::FakeCanLink link;
  CanInverterServer inverter(o, link.B(), nullptr);
  link.B().SetOnFrameQueued([](void* self) { static_cast<CanInverterServer*>(self)->Poll(); },
                            &inverter);
  drivers::CanDriverConfig dc;
  dc.node_id = kNode;
  dc.timing = core::Timing::kLockstep;
  dc.reply_timeout_ns = 0;  // the answer is queued before Send returns
  dc.watchdog_ns = 0;
  drivers::CanDriver driver(link.A(), dc);
  driver.Open();

  core::DriveStateMachineConfig cc;
  cc = sc.drive;
  cc.max_missed_samples = 0;
  core::DriveStateMachine controller(cc);
  core::DriveCommand start;
  start.type = core::CommandType::kStartIdentification;
  start.seq = 0;
  start.identification_s = sc.identification_s;
  start.control_s = sc.control_s;

  CanRun run;
  report::SummaryAccumulator acc;
  drivers::Feedback fb;
  core::StepTelemetry telemetry;
  bool enabled = false;
  bool first = true;
  test::AllocationScope scope;
  for (int k = 0; k < 200'000; ++k) {
    const DriverStatus status = driver.Read(fb, rt::MonotonicNowNs());
    core::CycleInput in;
    in.status =
        status == DriverStatus::kOk ? core::SampleStatus::kFresh : core::SampleStatus::kLinkLost;
    in.measurement = fb.measurement;
    in.peer_status = fb.peer_status;
    const core::CycleOutput out = controller.Cycle(in, first ? &start : nullptr, &telemetry);
    first = false;
    if (out.power_enabled != enabled) {
      enabled = out.power_enabled;
      if (enabled) {
        driver.Enable();
      } else {
        driver.Disable();
      }
    }
    if (out.stepped) {
      const core::MotorState truth = inverter.Stage().Latest().truth;
      acc.Add(out.state == core::DriveState::kControl, telemetry.stage_time_s, truth.omega_rad_s,
              telemetry.reference.omega_rad_s, out.u_V, truth.i_A);
      if (out.state == core::DriveState::kIdentify) run.estimate = telemetry.estimate;
    }
    ++run.cycles;
    if (out.sequence_done || out.state == core::DriveState::kFault) break;
    driver.Write(out.u_V, out.state == core::DriveState::kIdentify  ? DriveModeCode::kIdentify
                          : out.state == core::DriveState::kControl ? DriveModeCode::kControl
                                                                    : DriveModeCode::kIdle);
  }
  run.allocations_in_control = scope.allocations();
  run.summary.tracking = acc.Windows();
  run.summary.peak_abs_u_V = acc.peak_abs_u_V();
  run.summary.peak_abs_i_A = acc.peak_abs_i_A();
  run.link = driver.Health();
  EXPECT_EQ(controller.state(), core::DriveState::kIdle) << "the run ended in a fault";
  return run;
}

void ExpectSameRun(const sim::ScenarioResult& ref, const CanRun& can, double estimate_tol,
                   double rms_tol_rad_s) {
  const core::MotorParams& a = ref.estimate.params;
  const core::MotorParams& b = can.estimate.params;
  const auto ea = report::RelativeErrors(a, ref.true_params);
  const auto eb = report::RelativeErrors(b, ref.true_params);
  std::printf(
      "estimate errors [%%] Rs L ep J: simulation %+.4f %+.4f %+.4f %+.4f, CAN %+.4f "
      "%+.4f %+.4f %+.4f\n",
      100 * ea[0], 100 * ea[1], 100 * ea[2], 100 * ea[3], 100 * eb[0], 100 * eb[1], 100 * eb[2],
      100 * eb[3]);
  for (std::size_t w = 0; w < can.summary.tracking.size() && w < ref.summary.tracking.size(); ++w) {
    std::printf("window %zu RMS speed error: simulation %.4f rad/s, CAN %.4f rad/s\n", w,
                ref.summary.tracking[w].rms_rad_s, can.summary.tracking[w].rms_rad_s);
  }
  std::printf("peak |i|: simulation %.3f A, CAN %.3f A; %d cycles\n", ref.summary.peak_abs_i_A,
              can.summary.peak_abs_i_A, can.cycles);
  EXPECT_NEAR(b.Rs_Ohm / a.Rs_Ohm, 1.0, estimate_tol);
  EXPECT_NEAR(b.L_H / a.L_H, 1.0, estimate_tol);
  EXPECT_NEAR(b.ep_Nm_A / a.ep_Nm_A, 1.0, estimate_tol);
  EXPECT_NEAR(b.J_kgm2 / a.J_kgm2, 1.0, estimate_tol);
  ASSERT_EQ(ref.summary.tracking.size(), can.summary.tracking.size());
  for (std::size_t w = 0; w < can.summary.tracking.size(); ++w) {
    EXPECT_NEAR(can.summary.tracking[w].rms_rad_s, ref.summary.tracking[w].rms_rad_s, rms_tol_rad_s)
        << "window " << w;
  }
  EXPECT_NEAR(can.summary.peak_abs_i_A, ref.summary.peak_abs_i_A, 0.05);
}

TEST(CanInverterServer, ThePaperScenarioOverCanMatchesTheSimulationNoiseFree) {
  sim::ScenarioConfig sc = sim::PaperScenario();
  // The link is under test, not the estimator: the loop below runs no refiner, so neither does
  // the reference.
  sc.drive.core.estimator = core::Estimator::kAlgebraic;
  // Nor the excitation's current loop: fed back, the frames' quantisation moves its trajectory
  // (the sample at which it sees the rotor turn back), and the runs part by more than the link.
  sc.drive.core.excitation.commutation_fraction = 0.0;
  sc.plant.noise.mode = NoiseMode::kNone;
  // And the exact angle on both sides: what the estimate misses is then the link's.
  sim::SetEncoder(sc, 0);
  PlantAppOptions exact = Options();
  exact.encoder_counts_per_rev = 0;
  const sim::ScenarioResult ref = sim::RunScenario(sc);
  const CanRun can = RunPaperOverCan(sc, exact);
  // The frames quantise currents to 10 mV / 10 mA, θ to 2π/65536, ω to 1 mrad/s: the
  // estimates stay within 0.1 % of the float64 link's, tracking within 0.05 rad/s.
  ExpectSameRun(ref, can, 1e-3, 0.05);
  for (const double e : report::RelativeErrors(can.estimate.params, ref.true_params)) {
    EXPECT_LT(std::abs(e), 2e-3);
  }
  EXPECT_EQ(can.link.e2e_failures, 0u);
  EXPECT_EQ(can.link.frames_lost, 0u);
  EXPECT_EQ(can.link.samples_received, static_cast<std::uint64_t>(can.cycles));
  EXPECT_EQ(can.allocations_in_control, 0u) << "the CAN loop allocated";
}

TEST(CanInverterServer, ThePaperScenarioOverCanMatchesTheSimulationAt20dB) {
  sim::ScenarioConfig sc = sim::PaperScenario();
  // The link is under test, not the estimator: the loop below runs no refiner, so neither does
  // the reference.
  sc.drive.core.estimator = core::Estimator::kAlgebraic;
  // As above, and the (38) part reversed half-way: the run these tolerances were measured on
  // (the algebraic estimate's control amplifies the frames' quantisation differently for each
  // input).
  sc.drive.core.excitation.commutation_fraction = 0.0;
  sc.drive.core.excitation.reversal_fraction = 0.5;
  sc.plant.noise.mode = NoiseMode::kSnr;
  sc.plant.noise.snr_db = 20.0;
  sc.plant.noise.seed = 1;
  const sim::ScenarioResult ref = sim::RunScenario(sc);
  PlantAppOptions o = Options();
  o.noise = true;
  o.snr_db = 20.0;
  o.seed = 1;
  const CanRun can = RunPaperOverCan(sc, o);
  // Same seed, same noise draws: only the quantisation differs.
  ExpectSameRun(ref, can, 2e-3, 0.1);
}

}  // namespace
}  // namespace bldc::plant::app
