#include "bldc/core/drive_state_machine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>

#include "../support/alloc_counter.hpp"
#include "../support/rk4_drive_motor.hpp"
#include "bldc/core/excitation.hpp"

namespace bldc::core {
namespace {

using Motor = test::Rk4DriveMotor;

DriveCommand Identify(double identification_s, double control_s, std::int64_t seq = 1) {
  DriveCommand c;
  c.type = CommandType::kStartIdentification;
  c.seq = seq;
  c.identification_s = identification_s;
  c.control_s = control_s;
  return c;
}

DriveCommand Simple(CommandType type, std::int64_t seq) {
  DriveCommand c;
  c.type = type;
  c.seq = seq;
  return c;
}

TEST(DriveStateMachine, RunsTheTimedSequenceIdentifyThenControlThenIdleOnExactSamples) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  Motor motor;
  const DriveCommand start = Identify(0.05, 0.02);
  int identify = 0, control = 0, done_at = -1;
  for (int n = 0; n < 800; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    if (n == 0) {
      EXPECT_EQ(out.command_result, CommandResult::kApplied);
    }
    if (out.stepped && out.state == DriveState::kIdentify) ++identify;
    if (out.stepped && out.state == DriveState::kControl) ++control;
    if (out.sequence_done) done_at = n;
    motor.Advance(out.u_V, out.power_enabled);
  }
  EXPECT_EQ(identify, 500);
  EXPECT_EQ(control, 200);
  EXPECT_EQ(done_at, 700);
  EXPECT_EQ(dc.state(), DriveState::kIdle);
  EXPECT_EQ(dc.last_applied_command_seq(), 1);
}

TEST(DriveStateMachine, AnOpenBridgeDuringIdentificationRestartsItAndAFourthIsAFault) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  Motor motor;
  const DriveCommand start = Identify(0.05, 0.02);
  CycleInput in = motor.Fresh();
  in.bridge_open = true;  // the bridge before the drive enabled it: no interruption
  CycleOutput out = dc.Cycle(in, &start, nullptr);
  motor.Advance(out.u_V, out.power_enabled);
  int n = 1;
  const auto run_to = [&](int until, bool open_at_until) {
    for (; n <= until; ++n) {
      in = motor.Fresh();
      in.bridge_open = open_at_until && n == until;
      out = dc.Cycle(in, nullptr, nullptr);
      motor.Advance(out.u_V, out.power_enabled && !in.bridge_open);
    }
  };
  run_to(300, true);  // coasted at 30 ms of 50: restarted there, 50 ms to go
  EXPECT_EQ(dc.identification_restarts(), 1);
  EXPECT_EQ(dc.state(), DriveState::kIdentify);
  run_to(700, false);
  EXPECT_EQ(dc.state(), DriveState::kIdentify) << "the restart runs the full 50 ms";
  run_to(801, false);
  EXPECT_EQ(dc.state(), DriveState::kControl) << "identified after the restart";
  EXPECT_EQ(dc.identification_restarts(), 1);

  DriveStateMachine again{DriveStateMachineConfig{}};
  Motor m2;
  for (int k = 0; k < 200; ++k) {
    CycleInput c = m2.Fresh();
    c.bridge_open = k > 0 && k % 40 == 0;  // interrupted every 4 ms
    const CycleOutput o = again.Cycle(c, k == 0 ? &start : nullptr, nullptr);
    m2.Advance(o.u_V, o.power_enabled && !c.bridge_open);
  }
  EXPECT_EQ(again.state(), DriveState::kFault);
  EXPECT_EQ(again.fault().code, FaultCode::kIdentificationInterrupted);
  EXPECT_EQ(again.fault().value, 4.0);
}

TEST(DriveStateMachine, TurnsTheExcitationBackAtItsFractionOfAPlannedIdentification) {
  DriveStateMachine timed{DriveStateMachineConfig{}}, manual{DriveStateMachineConfig{}};
  Motor a, b;
  const DriveCommand planned = Identify(0.05, 0.0), open_ended = Identify(0.0, 0.0);
  int first_difference = -1;
  for (int n = 0; n < 500; ++n) {
    const CycleOutput x = timed.Cycle(a.Fresh(), n == 0 ? &planned : nullptr, nullptr);
    const CycleOutput y = manual.Cycle(b.Fresh(), n == 0 ? &open_ended : nullptr, nullptr);
    if (first_difference < 0 && x.u_V != y.u_V) first_difference = n;
    a.Advance(x.u_V, x.power_enabled);
    b.Advance(y.u_V, y.power_enabled);
  }
  // The turning point itself is the same angle either way, to the round-off of the sample
  // times: the first difference is there or one sample later.
  const auto turn = static_cast<int>(std::lround(ExcitationConfig{}.reversal_fraction * 500.0));
  EXPECT_GE(first_difference, turn) << "the field turns back at its fraction of the planned 50 ms";
  EXPECT_LE(first_difference, turn + 1)
      << "the field turns back at its fraction of the planned 50 ms";
  EXPECT_EQ(timed.state(), DriveState::kIdentify);
}

TEST(DriveStateMachine, GivesTheSameVoltagesAsControlCoreSequencedByHand) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  ControlCore reference{ControlCoreConfig{}};
  Motor a, b;
  const DriveCommand start = Identify(0.05, 0.0);
  reference.StartIdentification(0.05);
  for (int n = 0; n < 2000; ++n) {
    if (n == 500) {
      ASSERT_EQ(reference.StartControl(), PlausibilityStatus::kOk);
    }
    const CycleOutput out = dc.Cycle(a.Fresh(), n == 0 ? &start : nullptr, nullptr);
    const CycleInput in = b.Fresh();
    const PhaseArray u = reference.Step(in.measurement);
    ASSERT_EQ(out.u_V, u) << "sample " << n;
    a.Advance(out.u_V);
    b.Advance(u);
  }
  EXPECT_EQ(dc.state(), DriveState::kControl);
}

TEST(DriveStateMachine, LatchesALostLinkAsAFaultWithZeroVoltageUntilCleared) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  Motor motor;
  const DriveCommand start = Identify(0.0, 0.0);
  dc.Cycle(motor.Fresh(), &start, nullptr);
  CycleInput lost;
  lost.status = SampleStatus::kLinkLost;
  CycleOutput out = dc.Cycle(lost, nullptr, nullptr);
  EXPECT_EQ(out.state, DriveState::kFault);
  EXPECT_TRUE(out.state_changed);
  EXPECT_FALSE(out.power_enabled);
  EXPECT_EQ(out.u_V, (PhaseArray{0.0, 0.0, 0.0}));
  EXPECT_EQ(dc.fault().code, FaultCode::kLinkLost);
  // Latched: fresh samples and other commands do not leave FAULT.
  const DriveCommand again = Identify(0.0, 0.0, 2);
  out = dc.Cycle(motor.Fresh(), &again, nullptr);
  EXPECT_EQ(out.command_result, CommandResult::kRefusedInFault);
  EXPECT_EQ(out.state, DriveState::kFault);
  const DriveCommand clear = Simple(CommandType::kClearFault, 3);
  out = dc.Cycle(motor.Fresh(), &clear, nullptr);
  EXPECT_EQ(out.state, DriveState::kIdle);
  EXPECT_EQ(dc.fault().code, FaultCode::kNone);
}

TEST(DriveStateMachine, FaultsAfterMoreThanTheAllowedMissedSamples) {
  DriveStateMachineConfig cfg;
  cfg.max_missed_samples = 3;
  DriveStateMachine dc(cfg);
  Motor motor;
  const DriveCommand start = Identify(0.0, 0.0);
  dc.Cycle(motor.Fresh(), &start, nullptr);
  CycleInput none;
  none.status = SampleStatus::kNoNew;
  for (int n = 0; n < 3; ++n)
    EXPECT_EQ(dc.Cycle(none, nullptr, nullptr).state, DriveState::kIdentify);
  EXPECT_EQ(dc.Cycle(none, nullptr, nullptr).state, DriveState::kFault);
  EXPECT_EQ(dc.fault().code, FaultCode::kFeedbackTimeout);
  EXPECT_EQ(dc.fault().value, 4.0);
}

TEST(DriveStateMachine, AHeldSilenceIsExcusedOnlyByASampleThatSaysThePowerStageHeldItsTime) {
  for (const bool absorbed : {true, false}) {
    DriveStateMachineConfig cfg;
    cfg.max_missed_samples = 3;
    DriveStateMachine dc(cfg);
    Motor motor;
    const DriveCommand start = Identify(0.0, 0.0);
    dc.Cycle(motor.Fresh(), &start, nullptr);
    CycleInput held;
    held.status = SampleStatus::kHeld;
    // Far beyond max_missed_samples: no verdict while the power stage may be holding.
    for (int n = 0; n < 50; ++n) {
      ASSERT_EQ(dc.Cycle(held, nullptr, nullptr).state, DriveState::kIdentify) << n;
    }
    CycleInput next = motor.Fresh();
    next.after_absorbed_stall = absorbed;
    const DriveState after = dc.Cycle(next, nullptr, nullptr).state;
    if (absorbed) {
      EXPECT_EQ(after, DriveState::kIdentify);
      EXPECT_EQ(dc.fault().code, FaultCode::kNone);
    } else {  // the power stage ran on through the silence: the timeout, late but the same
      EXPECT_EQ(after, DriveState::kFault);
      EXPECT_EQ(dc.fault().code, FaultCode::kFeedbackTimeout);
      EXPECT_EQ(dc.fault().value, 50.0);
    }
  }
}

TEST(DriveStateMachine, FaultsOnANonFiniteMeasurementAndOnOverCurrentWithTheValue) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  Motor motor;
  CycleInput in = motor.Fresh();
  in.measurement.omega_rad_s = NAN;
  dc.Cycle(in, nullptr, nullptr);
  EXPECT_EQ(dc.fault().code, FaultCode::kNonFiniteMeasurement);

  DriveStateMachine dc2{DriveStateMachineConfig{}};
  in = motor.Fresh();
  in.measurement.i_A[1] = -16.0;
  dc2.Cycle(in, nullptr, nullptr);
  EXPECT_EQ(dc2.fault().code, FaultCode::kOverCurrent);
  EXPECT_EQ(dc2.fault().value, -16.0);
}

TEST(DriveStateMachine, AFrozenMeasurementWhileDrivingIsAStuckFault) {
  DriveStateMachine dc{DriveStateMachineConfig{}};  // 10 samples, > 1 V
  Motor motor;
  const DriveCommand start = Identify(0.0, 0.0);
  CycleOutput out = dc.Cycle(motor.Fresh(), &start, nullptr);
  for (int n = 0; n < 20; ++n) {
    motor.Advance(out.u_V);
    out = dc.Cycle(motor.Fresh(), nullptr, nullptr);
  }
  ASSERT_EQ(out.state, DriveState::kIdentify);
  const CycleInput frozen = motor.Fresh();  // the ADC / encoder / link stops updating
  int cycles = 0;
  while (out.state != DriveState::kFault && cycles < 100) {
    out = dc.Cycle(frozen, nullptr, nullptr);
    ++cycles;
  }
  EXPECT_EQ(dc.fault().code, FaultCode::kStuckMeasurement);
  EXPECT_EQ(cycles, 10);  // frozen at the last fresh sample: each of the 10 is a repeat
  EXPECT_EQ(dc.fault().value, 10.0);
  EXPECT_FALSE(out.power_enabled);
  EXPECT_EQ(out.u_V, (PhaseArray{0.0, 0.0, 0.0}));
}

TEST(DriveStateMachine, AConstantMeasurementWhileIdleIsNoFault) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  const CycleInput still = Motor{}.Fresh();  // a motor at rest, nothing applied
  for (int n = 0; n < 500; ++n)
    EXPECT_EQ(dc.Cycle(still, nullptr, nullptr).state, DriveState::kIdle);
}

TEST(DriveStateMachine, LateCyclesBeyondTheBlockLimitAreAnOverrunBurst) {
  DriveStateMachineConfig cfg;  // more than 50 late cycles in a block of 1000
  DriveStateMachine dc(cfg);
  CycleInput in = Motor{}.Fresh();
  in.missed_slots = 500;  // one long stall: one late cycle
  EXPECT_EQ(dc.Cycle(in, nullptr, nullptr).state, DriveState::kIdle);
  for (int n = 1; n < 50; ++n) {  // 50 late cycles in this block: at the limit
    in.missed_slots = 1;
    EXPECT_EQ(dc.Cycle(in, nullptr, nullptr).state, DriveState::kIdle);
  }
  in.missed_slots = 0;
  for (int n = 50; n < 1000; ++n) dc.Cycle(in, nullptr, nullptr);  // the block ends
  in.missed_slots = 1;
  for (int n = 0; n < 50; ++n) {
    EXPECT_EQ(dc.Cycle(in, nullptr, nullptr).state, DriveState::kIdle);  // a new block
  }
  EXPECT_EQ(dc.Cycle(in, nullptr, nullptr).state, DriveState::kFault);  // the 51st
  EXPECT_EQ(dc.fault().code, FaultCode::kOverrunBurst);
  EXPECT_EQ(dc.fault().value, 51.0);
}

TEST(DriveStateMachine, BusOffAndE2eFailuresHaveTheirOwnFaults) {
  DriveStateMachine a{DriveStateMachineConfig{}};
  CycleInput in;
  in.status = SampleStatus::kBusOff;
  EXPECT_EQ(a.Cycle(in, nullptr, nullptr).state, DriveState::kFault);
  EXPECT_EQ(a.fault().code, FaultCode::kBusOff);
  DriveStateMachine b{DriveStateMachineConfig{}};
  in.status = SampleStatus::kE2eFailure;
  b.Cycle(in, nullptr, nullptr);
  EXPECT_EQ(b.fault().code, FaultCode::kE2eFailure);
}

TEST(FaultTable, EveryFaultHasOneNamedRowInCodeOrder) {
  const FaultCode all[] = {FaultCode::kLinkLost,
                           FaultCode::kFeedbackTimeout,
                           FaultCode::kProtocolError,
                           FaultCode::kPeerFault,
                           FaultCode::kBusOff,
                           FaultCode::kE2eFailure,
                           FaultCode::kNonFiniteMeasurement,
                           FaultCode::kOverCurrent,
                           FaultCode::kOverSpeed,
                           FaultCode::kStuckMeasurement,
                           FaultCode::kVoltageCommandOutOfRange,
                           FaultCode::kOverTemperature,
                           FaultCode::kIdentificationImplausible,
                           FaultCode::kIdentificationInterrupted,
                           FaultCode::kOnlineEstimateImplausible,
                           FaultCode::kOverrunBurst};
  const auto table = FaultTable();
  ASSERT_EQ(table.size(), std::size(all));
  for (std::size_t k = 0; k < table.size(); ++k) {
    EXPECT_EQ(table[k].code, all[k]);
    EXPECT_EQ(ToString(all[k]), table[k].name);
    EXPECT_FALSE(table[k].detection.empty());
    EXPECT_FALSE(table[k].bound.empty());
    if (k > 0) {
      EXPECT_LT(static_cast<int>(table[k - 1].code), static_cast<int>(table[k].code));
    }
  }
}

TEST(DriveStateMachine, RefusesControlWithoutAPlausibleEstimateAndStaysIdle) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  Motor motor;
  const DriveCommand control = Simple(CommandType::kStartControl, 1);
  const CycleOutput out = dc.Cycle(motor.Fresh(), &control, nullptr);
  EXPECT_EQ(out.command_result, CommandResult::kRefusedImplausible);
  EXPECT_EQ(out.plausibility, PlausibilityStatus::kNotConditioned);
  EXPECT_EQ(out.state, DriveState::kIdle);
  EXPECT_EQ(dc.last_applied_command_seq(), -1);
}

TEST(DriveStateMachine, ATimedIdentificationThatCannotConditionEndsInFault) {
  DriveStateMachineConfig cfg;
  cfg.stuck_samples = 0;  // the constant fake measurement would be a stuck fault first
  DriveStateMachine dc{cfg};
  const DriveCommand start = Identify(0.001, 0.0);  // 10 samples at rest: nothing to identify
  CycleInput in{SampleStatus::kFresh, Measurement{}, 0};
  for (int n = 0; n < 20; ++n) {
    in.measurement.t_s = n * 1e-4;
    dc.Cycle(in, n == 0 ? &start : nullptr, nullptr);
  }
  EXPECT_EQ(dc.state(), DriveState::kFault);
  EXPECT_EQ(dc.fault().code, FaultCode::kIdentificationImplausible);
}

/// A refiner whose fit is ready at once, with a chosen relative σ on J.
class ScriptedRefiner final : public Refiner {
 public:
  explicit ScriptedRefiner(double j_relative_sigma) : j_relative_sigma_(j_relative_sigma) {}
  void Submit(std::span<const WindowSample> window, const MotorParams& start) noexcept override {
    submitted_window = static_cast<int>(window.size());
    outcome_.fit.status = FitStatus::kConverged;
    outcome_.fit.params = PaperMotor();
    const MotorParams& p = outcome_.fit.params;
    outcome_.fit.sigma = {p.Rs_Ohm * 0.003, p.L_H * 0.003, p.ep_Nm_A * 0.001,
                          p.J_kgm2 * j_relative_sigma_};
    (void)start;
    ready_ = true;
  }
  bool TryTake(RefineOutcome& outcome) noexcept override {
    if (!ready_) return false;
    ready_ = false;
    outcome = outcome_;
    return true;
  }
  void Cancel() noexcept override { ready_ = false; }
  int submitted_window = 0;

 private:
  double j_relative_sigma_;
  RefineOutcome outcome_{};
  bool ready_ = false;
};

/// Identifies for 50 ms, controls; returns the state machine after `cycles`.
struct RefineRun {
  CycleOutput refine_cycle{};
  bool refined = false;
  DriveState final_state = DriveState::kIdle;
  Fault fault{};
};

RefineRun RunWithRefiner(ScriptedRefiner& refiner, int cycles) {
  DriveStateMachineConfig cfg;
  cfg.core.estimator = Estimator::kOutputError;
  DriveStateMachine dc{cfg, &refiner};
  Motor motor;
  const DriveCommand start = Identify(0.05, 1.0);
  RefineRun run;
  for (int n = 0; n < cycles; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    if (out.refined) {
      run.refined = true;
      run.refine_cycle = out;
    }
    motor.Advance(out.u_V, out.power_enabled);
  }
  run.final_state = dc.state();
  run.fault = dc.fault();
  return run;
}

TEST(DriveStateMachine, ARefinedEstimateWithinTheSigmaBoundIsTakenAndControlGoesOn) {
  ScriptedRefiner refiner(0.01);
  const RefineRun run = RunWithRefiner(refiner, 1200);
  EXPECT_GT(refiner.submitted_window, 400);  // the identification window, handed over
  ASSERT_TRUE(run.refined);
  EXPECT_EQ(run.refine_cycle.refine_status, PlausibilityStatus::kOk);
  EXPECT_EQ(run.final_state, DriveState::kControl);
  EXPECT_EQ(run.fault.code, FaultCode::kNone);
}

TEST(DriveStateMachine, ARefinedEstimateTooUncertainStopsControlNamingTheParameter) {
  ScriptedRefiner refiner(0.08);  // σ(J) / J = 8 % > max_relative_sigma (5 %)
  const RefineRun run = RunWithRefiner(refiner, 1200);
  ASSERT_TRUE(run.refined);
  EXPECT_EQ(run.refine_cycle.refine_status, PlausibilityStatus::kTooUncertain);
  EXPECT_FALSE(run.refine_cycle.power_enabled);
  EXPECT_EQ(run.final_state, DriveState::kFault);
  EXPECT_EQ(run.fault.code, FaultCode::kIdentificationImplausible);
  EXPECT_EQ(DescribePlausibilityFault(run.fault.value), "identified value too uncertain (J_kgm2)");
}

TEST(DriveStateMachine, OnTheAlgebraicEstimateTheRotorIsHeldAtRestUntilTheRefinedOneIsApplied) {
  ScriptedRefiner refiner(0.01);
  DriveStateMachineConfig cfg;
  cfg.core.estimator = Estimator::kOutputError;
  DriveStateMachine dc{cfg, &refiner};
  Motor motor;
  const DriveCommand start = Identify(0.05, 1.0);
  StepTelemetry tel;
  bool refined = false;
  int held = 0;
  for (int n = 0; n < 1200; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, &tel);
    refined = refined || out.refined;
    if (out.state == DriveState::kControl && out.stepped) {
      EXPECT_TRUE(out.power_enabled);
      if (!refined) {
        EXPECT_EQ(tel.reference.omega_rad_s, 0.0) << "cycle " << n;
        ++held;
      } else {
        EXPECT_EQ(tel.reference.omega_rad_s, cfg.core.reference.paper.step1_rad_s);
      }
    }
    motor.Advance(out.u_V, out.power_enabled);
  }
  EXPECT_TRUE(refined);
  EXPECT_EQ(held, 400);  // refine_after_s = 40 ms of 100 µs samples
  EXPECT_EQ(dc.state(), DriveState::kControl);
}

/// A timed identification at rest (nothing to identify) with the output-error estimator.
RefineRun RunAtRestWithRefiner(ScriptedRefiner& refiner, int cycles, int& open_cycles) {
  DriveStateMachineConfig cfg;
  cfg.stuck_samples = 0;  // the constant fake measurement would be a stuck fault first
  cfg.core.estimator = Estimator::kOutputError;
  DriveStateMachine dc{cfg, &refiner};
  const DriveCommand start = Identify(0.005, 1.0);
  CycleInput in{SampleStatus::kFresh, Measurement{}, 0};
  RefineRun run;
  open_cycles = 0;
  for (int n = 0; n < cycles; ++n) {
    in.measurement.t_s = n * 1e-4;
    const CycleOutput out = dc.Cycle(in, n == 0 ? &start : nullptr, nullptr);
    if (out.state == DriveState::kControl && !out.power_enabled) {
      ++open_cycles;
      EXPECT_EQ(out.u_V, (PhaseArray{0.0, 0.0, 0.0}));
    }
    if (out.refined) {
      run.refined = true;
      run.refine_cycle = out;
    }
  }
  run.final_state = dc.state();
  run.fault = dc.fault();
  return run;
}

TEST(DriveStateMachine, AnImplausibleAlgebraicEstimateWaitsWithTheBridgeOpenForTheRefinedOne) {
  ScriptedRefiner refiner(0.01);
  int open_cycles = 0;
  const RefineRun run = RunAtRestWithRefiner(refiner, 600, open_cycles);
  EXPECT_EQ(refiner.submitted_window, 50);
  EXPECT_EQ(open_cycles, 400);  // coasting until refine_after_s
  ASSERT_TRUE(run.refined);
  EXPECT_EQ(run.refine_cycle.refine_status, PlausibilityStatus::kOk);
  EXPECT_TRUE(run.refine_cycle.power_enabled);  // control starts on the refined estimate
  EXPECT_EQ(run.final_state, DriveState::kControl);
  EXPECT_EQ(run.fault.code, FaultCode::kNone);

  ScriptedRefiner uncertain(0.08);
  const RefineRun refused = RunAtRestWithRefiner(uncertain, 600, open_cycles);
  EXPECT_EQ(refused.final_state, DriveState::kFault);
  EXPECT_EQ(refused.fault.code, FaultCode::kIdentificationImplausible);
  EXPECT_EQ(DescribePlausibilityFault(refused.fault.value),
            "identified value too uncertain (J_kgm2)");
}

TEST(DriveStateMachine, GivenControlParametersAreUsedFromTheFirstControlSampleWithoutARefit) {
  ScriptedRefiner refiner(0.01);
  DriveStateMachineConfig cfg;
  cfg.core.estimator = Estimator::kOutputError;
  MotorParams given = PaperMotor();
  given.J_kgm2 *= 1.1;  // not what the identification would find
  cfg.control_params = given;
  DriveStateMachine dc{cfg, &refiner};
  Motor motor;
  const DriveCommand start = Identify(0.05, 1.0);
  bool refined = false;
  for (int n = 0; n < 1200; ++n) {
    const DriveState before = dc.state();
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    refined = refined || out.refined;
    if (before == DriveState::kIdentify && out.state == DriveState::kControl) {
      EXPECT_EQ(dc.core().estimate().params.J_kgm2, given.J_kgm2);
      EXPECT_EQ(dc.core().estimate().params.Rs_Ohm, given.Rs_Ohm);
    }
    motor.Advance(out.u_V, out.power_enabled);
  }
  EXPECT_EQ(dc.state(), DriveState::kControl);
  EXPECT_EQ(dc.core().estimate().params.J_kgm2, given.J_kgm2);
  EXPECT_EQ(refiner.submitted_window, 0);  // nothing handed to the fit
  EXPECT_FALSE(refined);
}

TEST(ValidateDriveStateMachineConfig, NamesABadGivenControlParameter) {
  DriveStateMachineConfig cfg;
  cfg.control_params = PaperMotor();
  cfg.control_params->L_H = -1.0;
  EXPECT_NE(ValidateDriveStateMachineConfig(cfg).Message().find("control_params.L_H"),
            std::string::npos)
      << ValidateDriveStateMachineConfig(cfg).Message();
}

TEST(DriveStateMachine, APlausibilityFaultValueKeepsTheCodeAndNamesTheField) {
  for (std::size_t k = 0; k < kPlausibilityFields.size(); ++k) {
    const double v =
        PlausibilityFaultValue(PlausibilityStatus::kOutOfBounds, kPlausibilityFields[k]);
    EXPECT_EQ(static_cast<int>(v), static_cast<int>(PlausibilityStatus::kOutOfBounds));
    EXPECT_EQ(DescribePlausibilityFault(v),
              "identified value out of bounds (" + std::string(kPlausibilityFields[k]) + ")");
  }
  EXPECT_EQ(DescribePlausibilityFault(PlausibilityFaultValue(PlausibilityStatus::kNotFinite, "")),
            "identified value not finite");
}

TEST(DriveStateMachine, CycleDoesNotAllocate) {
  DriveStateMachine dc{DriveStateMachineConfig{}};
  Motor motor;
  StepTelemetry tel;
  const DriveCommand start = Identify(0.05, 0.1);
  test::AllocationScope scope;
  for (int n = 0; n < 2000; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, &tel);
    motor.Advance(out.u_V);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(ValidateDriveStateMachineConfig, RejectsATripLevelBelowTheCurrentLimit) {
  DriveStateMachineConfig c;
  c.over_current_trip_A = 5.0;
  EXPECT_NE(ValidateDriveStateMachineConfig(c).Message().find("over_current_trip_A"),
            std::string::npos);
  c.over_current_trip_A = 0.0;
  EXPECT_TRUE(ValidateDriveStateMachineConfig(c).empty());
}

}  // namespace
}  // namespace bldc::core

namespace bldc::core {
namespace {

TEST(DriveStateMachine, AnOnlineEstimateOutOfItsRangeFaultsNamingTheParameter) {
  DriveStateMachineConfig config;
  config.core.online = true;
  config.core.estimator = Estimator::kAlgebraic;
  Motor motor;
  DriveStateMachine dc{config};
  const DriveCommand start = Identify(0.05, 2.0);
  for (int n = 0; n < 12000 && dc.state() != DriveState::kFault; ++n) {
    if (n == 3000) motor.params.Rs_Ohm = 2.0 * 0.7;  // 0.25 s into control
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    motor.Advance(out.u_V, out.power_enabled);
  }
  ASSERT_EQ(dc.state(), DriveState::kFault);
  EXPECT_EQ(dc.fault().code, FaultCode::kOnlineEstimateImplausible);
  EXPECT_EQ(DescribePlausibilityFault(dc.fault().value), "identified value out of bounds (Rs_Ohm)");
  EXPECT_GT(dc.fault().sequence, 3000);
  EXPECT_LT(dc.fault().sequence, 4000);  // within 100 ms
}

TEST(DriveStateMachine, AnOnlineControlStepDoesNotAllocate) {
  DriveStateMachineConfig config;
  config.core.online = true;
  config.core.estimator = Estimator::kAlgebraic;
  config.core.online_estimator.excite_j_above_relative_sigma = 0.01;  // dither as well
  Motor motor;
  DriveStateMachine dc{config};
  const DriveCommand start = Identify(0.05, 2.0);
  for (int n = 0; n < 1000; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), n == 0 ? &start : nullptr, nullptr);
    motor.Advance(out.u_V, out.power_enabled);
  }
  ASSERT_EQ(dc.state(), DriveState::kControl);
  StepTelemetry tel;
  test::AllocationScope scope;
  for (int n = 0; n < 2000; ++n) {
    const CycleOutput out = dc.Cycle(motor.Fresh(), nullptr, &tel);
    motor.Advance(out.u_V, out.power_enabled);
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(dc.state(), DriveState::kControl);
  EXPECT_NE(tel.online.state[kOnlineRs], OnlineState::kOff);
}

}  // namespace
}  // namespace bldc::core
