#include "bldc/core/drive_state_machine.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "bldc/core/check.hpp"

namespace bldc::core {

Invalid ValidateDriveStateMachineConfig(const DriveStateMachineConfig& c) {
  if (auto m = ValidateControlCoreConfig(c.core); !m.empty()) return m;
  if (c.max_missed_samples < 0) {
    return Refuse("max_missed_samples", "must be >= 0, got ", c.max_missed_samples);
  }
  if (!(std::isfinite(c.over_current_trip_A) && c.over_current_trip_A >= 0.0)) {
    return Refuse("over_current_trip_A", "must be >= 0, got ", c.over_current_trip_A);
  }
  if (c.over_current_trip_A > 0.0 && c.over_current_trip_A < c.core.limits.current_limit_A) {
    return Refuse("over_current_trip_A", "must be 0 (off) or >= limits.current_limit_A, got ",
                  c.over_current_trip_A);
  }
  if (!(std::isfinite(c.over_speed_trip_rad_s) && c.over_speed_trip_rad_s >= 0.0)) {
    return Refuse("over_speed_trip_rad_s", "must be >= 0, got ", c.over_speed_trip_rad_s);
  }
  if (c.stuck_samples < 0) return Refuse("stuck_samples", "must be >= 0, got ", c.stuck_samples);
  if (!(std::isfinite(c.stuck_min_voltage_V) && c.stuck_min_voltage_V >= 0.0)) {
    return Refuse("stuck_min_voltage_V", "must be >= 0, got ", c.stuck_min_voltage_V);
  }
  if (c.max_late_cycles_per_block < 0) {
    return Refuse("max_late_cycles_per_block", "must be >= 0, got ", c.max_late_cycles_per_block);
  }
  if (c.max_identification_restarts < 0) {
    return Refuse("max_identification_restarts", "must be >= 0, got ",
                  c.max_identification_restarts);
  }
  if (!(std::isfinite(c.refine_after_s) && c.refine_after_s >= 0.0 && c.refine_after_s <= 10.0)) {
    return Refuse("refine_after_s", "must be in [0, 10], got ", c.refine_after_s);
  }
  if (c.overrun_block_cycles < 1) {
    return Refuse("overrun_block_cycles", "must be >= 1, got ", c.overrun_block_cycles);
  }
  if (c.control_params) {
    if (Invalid m = ValidateMotorParams(*c.control_params); !m.empty()) {
      return m.Within("control_params");
    }
  }
  if (Invalid m = ValidateWindingTemperatureConfig(c.temperature); !m.empty()) {
    return m.Within("temperature");
  }
  return {};
}

namespace {
DriveStateMachineConfig Checked(const DriveStateMachineConfig& c) {
  const std::string config_error = ValidateDriveStateMachineConfig(c).Message();
  BLDC_CHECK(config_error.empty(), config_error.c_str());
  return c;
}

std::int64_t PeriodsIn(double duration_s, double period_s) noexcept {
  return duration_s > 0.0 ? std::llround(duration_s / period_s) : 0;
}
}  // namespace

DriveStateMachine::DriveStateMachine(const DriveStateMachineConfig& config, Refiner* refiner)
    : config_(Checked(config)),
      core_(config_.core),
      refiner_(refiner),
      refine_after_samples_(PeriodsIn(config_.refine_after_s, config_.core.period_s)),
      temperature_(config_.temperature) {}

void DriveStateMachine::FeedTemperature(bool reference) noexcept {
  const IdentifiedParams& e = core_.estimate();
  if (reference) temperature_.SetReference(e.params.Rs_Ohm, e.sigma.Rs_Ohm);
  temperature_.Update(e.params.Rs_Ohm, e.sigma.Rs_Ohm);
}

void DriveStateMachine::FeedOnlineTemperature() noexcept {
  // Only an Rs the data are updating: a frozen one is the last informed value, held.
  const OnlineEstimator& online = core_.online();
  if (!online.running()) return;
  const OnlineEstimate& e = online.estimate();
  const OnlineState s = e.state[kOnlineRs];
  if (s == OnlineState::kUpdating || s == OnlineState::kExciting) {
    UpdateWindingResistance(e.params.Rs_Ohm, e.sigma.Rs_Ohm);
  }
}

void DriveStateMachine::CheckTemperature() noexcept {
  const WindingTemperatureEstimate& t = temperature_.estimate();
  core_.SetCurrentLimitFactor(t.current_limit_factor);
  if (t.over_temperature) Trip(FaultCode::kOverTemperature, t.temperature_C);
}

void DriveStateMachine::SetState(DriveState s) noexcept {
  if (s != state_) changed_ = true;
  if (s != DriveState::kControl && refine_pending_) {
    refiner_->Cancel();
    refine_pending_ = false;
  }
  if (s != DriveState::kControl) awaiting_refined_ = false;
  state_ = s;
  stage_count_ = 0;
}

void DriveStateMachine::Trip(FaultCode code, double value) noexcept {
  if (state_ == DriveState::kFault) return;  // the first fault is the one latched
  fault_ = Fault{code, value, cycle_};
  core_.Stop();
  identify_target_ = control_target_ = control_after_identify_ = 0;
  u_V_ = {0.0, 0.0, 0.0};
  SetState(DriveState::kFault);
}

void DriveStateMachine::CheckSample(const CycleInput& in) noexcept {
  switch (in.status) {
    case SampleStatus::kLinkLost:
      Trip(FaultCode::kLinkLost, 0.0);
      return;
    case SampleStatus::kProtocolError:
      Trip(FaultCode::kProtocolError, 0.0);
      return;
    case SampleStatus::kPeerFault:
      Trip(FaultCode::kPeerFault, in.peer_status);
      return;
    case SampleStatus::kBusOff:
      Trip(FaultCode::kBusOff, 0.0);
      return;
    case SampleStatus::kE2eFailure:
      Trip(FaultCode::kE2eFailure, 0.0);
      return;
    case SampleStatus::kHeld:
      ++missed_;  // the verdict waits for the sample that ends the silence
      return;
    case SampleStatus::kNoNew:
    case SampleStatus::kTimeout:
      if (++missed_ > config_.max_missed_samples) Trip(FaultCode::kFeedbackTimeout, missed_);
      return;
    case SampleStatus::kFresh:
      break;
  }
  if (missed_ > config_.max_missed_samples && !in.after_absorbed_stall) {
    Trip(FaultCode::kFeedbackTimeout, missed_);  // a held silence the power stage ran through
    return;
  }
  missed_ = 0;
  const Measurement& m = in.measurement;
  const double values[] = {m.i_A[0], m.i_A[1], m.i_A[2], m.omega_rad_s, m.theta_rad, m.t_s};
  for (double v : values) {
    if (!std::isfinite(v)) {
      Trip(FaultCode::kNonFiniteMeasurement, v);
      return;
    }
  }
  if (config_.over_current_trip_A > 0.0) {
    for (double i : m.i_A) {
      if (std::abs(i) > config_.over_current_trip_A) {
        Trip(FaultCode::kOverCurrent, i);
        return;
      }
    }
  }
  if (config_.over_speed_trip_rad_s > 0.0 &&
      std::abs(m.omega_rad_s) > config_.over_speed_trip_rad_s) {
    Trip(FaultCode::kOverSpeed, m.omega_rad_s);
    return;
  }
  CheckStuck(m);
}

void DriveStateMachine::CheckStuck(const Measurement& m) noexcept {
  const bool same = have_last_fresh_ && m.i_A == last_fresh_.i_A &&
                    m.theta_rad == last_fresh_.theta_rad &&
                    m.omega_rad_s == last_fresh_.omega_rad_s;
  last_fresh_ = m;
  have_last_fresh_ = true;
  // The voltage that drove the period ending at this sample, as the power stage reports it
  // (else the last command): a measurement frozen under it is stuck.
  double u_max_V = 0.0;
  for (const double u : m.u_applied_valid ? m.u_applied_V : u_V_) {
    u_max_V = std::max(u_max_V, std::abs(u));
  }
  const bool driving = (state_ == DriveState::kIdentify || state_ == DriveState::kControl) &&
                       u_max_V > config_.stuck_min_voltage_V;
  stuck_count_ = same && driving ? stuck_count_ + 1 : 0;
  if (config_.stuck_samples > 0 && stuck_count_ >= config_.stuck_samples) {
    Trip(FaultCode::kStuckMeasurement, stuck_count_);
  }
}

void DriveStateMachine::CheckOverruns(std::int64_t missed_slots) noexcept {
  if (config_.max_late_cycles_per_block <= 0) return;
  if (missed_slots > 0) ++block_late_;
  if (block_late_ > config_.max_late_cycles_per_block) {
    Trip(FaultCode::kOverrunBurst, static_cast<double>(block_late_));
  }
  if (++block_cycles_ >= config_.overrun_block_cycles) block_cycles_ = block_late_ = 0;
}

void DriveStateMachine::RestartIdentification() noexcept {
  if (identification_restarts_ >= config_.max_identification_restarts) {
    Trip(FaultCode::kIdentificationInterrupted, identification_restarts_ + 1);
    return;
  }
  ++identification_restarts_;
  core_.StartIdentification(planned_identification_s_);  // its origin: the next sample stepped
  stage_count_ = 0;  // and the identification runs its full duration from there
  identify_bridge_closed_ = false;
}

bool DriveStateMachine::StartControl(CycleOutput& out) noexcept {
  PlausibilityStatus status = PlausibilityStatus::kOk;
  if (config_.control_params) {
    IdentifiedParams given = core_.estimate();
    given.params = *config_.control_params;
    given.ep_over_J = given.params.ep_Nm_A / given.params.J_kgm2;
    given.electrical_conditioned = given.mechanical_conditioned = true;
    given.sigma = MotorParams{0.0, 0.0, 0.0, 0.0};
    status = core_.StartControlWith(given);
  } else {
    status = state_ == DriveState::kIdentify ? core_.StartControl()
                                             : core_.StartControlWith(core_.estimate());
  }
  out.plausibility = status;
  if (status != PlausibilityStatus::kOk) return false;
  const bool identified = state_ == DriveState::kIdentify;
  SetState(DriveState::kControl);
  if (identified) {
    FeedTemperature(first_identification_);
    refine_sets_reference_ = first_identification_;
    first_identification_ = false;
  }
  if (identified && refiner_ != nullptr && config_.core.estimator == Estimator::kOutputError &&
      !config_.control_params) {
    refiner_->Submit(core_.window(), core_.estimate().params);
    refine_pending_ = true;
    core_.HoldUntilRefined(true);
  }
  return true;
}

bool DriveStateMachine::AwaitRefined() noexcept {
  if (refiner_ == nullptr || config_.core.estimator != Estimator::kOutputError ||
      config_.control_params) {
    return false;
  }
  refiner_->Submit(core_.window(), core_.estimate().params);
  core_.Stop();
  SetState(DriveState::kControl);
  refine_pending_ = true;
  awaiting_refined_ = true;
  return true;
}

void DriveStateMachine::TakeRefined(CycleOutput& out) noexcept {
  RefineOutcome outcome;
  if (!refiner_->TryTake(outcome)) return;
  refine_pending_ = false;
  out.refined = true;
  const IdentifiedParams refined = RefinedEstimate(core_.estimate(), outcome);
  std::string_view field = kPlausibilityFields[0];
  out.refine_status = outcome.fit.status == FitStatus::kFailed
                          ? PlausibilityStatus::kNotConditioned
                          : CheckPlausible(refined, config_.core.bounds, &field);
  if (awaiting_refined_) {
    // No control yet: the refined estimate is the only one there is.
    awaiting_refined_ = false;
    if (out.refine_status == PlausibilityStatus::kOk) {
      out.refine_status = core_.StartControlWith(refined);
      field = core_.refused_field();
    }
    if (out.refine_status != PlausibilityStatus::kOk) {
      Trip(FaultCode::kIdentificationImplausible, PlausibilityFaultValue(out.refine_status, field));
    }
    return;
  }
  if (out.refine_status == PlausibilityStatus::kOk) {
    core_.ApplyRefined(refined);
    FeedTemperature(refine_sets_reference_);
  } else if (out.refine_status == PlausibilityStatus::kTooUncertain) {
    // The window did not carry enough information for this parameter: the algebraic estimate
    // from the same data is no better, so control stops rather than go on with it.
    Trip(FaultCode::kIdentificationImplausible, PlausibilityFaultValue(out.refine_status, field));
  } else {
    core_.HoldUntilRefined(false);  // a failed or refused fit: on with the algebraic estimate
  }
}

CommandResult DriveStateMachine::Apply(const DriveCommand& cmd, CycleOutput& out) noexcept {
  if (state_ == DriveState::kFault && cmd.type != CommandType::kClearFault &&
      cmd.type != CommandType::kStop) {
    return CommandResult::kRefusedInFault;
  }
  switch (cmd.type) {
    case CommandType::kNone:
      return CommandResult::kNone;
    case CommandType::kStartIdentification:
      identify_target_ = PeriodsIn(cmd.identification_s, config_.core.period_s);
      planned_identification_s_ = identify_target_ > 0 ? cmd.identification_s : 0.0;
      core_.StartIdentification(planned_identification_s_);
      identify_bridge_closed_ = false;
      identification_restarts_ = 0;
      control_after_identify_ = PeriodsIn(cmd.control_s, config_.core.period_s);
      control_target_ = 0;
      SetState(DriveState::kIdentify);
      break;
    case CommandType::kStartControl:
      if (cmd.has_reference) core_.SetReference(cmd.reference);
      if (!StartControl(out)) return CommandResult::kRefusedImplausible;
      identify_target_ = 0;
      control_target_ = PeriodsIn(cmd.control_s, config_.core.period_s);
      break;
    case CommandType::kSetReference:
      if (cmd.has_reference) core_.SetReference(cmd.reference);
      break;
    case CommandType::kStop:
      if (state_ != DriveState::kFault) {
        core_.Stop();
        identify_target_ = control_target_ = control_after_identify_ = 0;
        SetState(DriveState::kIdle);
      }
      break;
    case CommandType::kClearFault:
      if (state_ == DriveState::kFault) {
        fault_ = {};
        missed_ = 0;
        SetState(DriveState::kIdle);
      }
      break;
  }
  last_applied_seq_ = cmd.seq;
  return CommandResult::kApplied;
}

CycleOutput DriveStateMachine::Cycle(const CycleInput& input, const DriveCommand* command,
                                     StepTelemetry* telemetry) noexcept {
  CycleOutput out;
  changed_ = false;
  CheckOverruns(input.missed_slots);
  CheckSample(input);
  if (command != nullptr) out.command_result = Apply(*command, out);

  // An open bridge in IDENTIFY: the currents were forced to zero, which the identifier's
  // model cannot explain. Once the bridge had been closed, that restarts the identification
  // (counted); while it stays open, the restarted identification's origin moves on with it.
  if (state_ == DriveState::kIdentify && input.status == SampleStatus::kFresh) {
    if (!input.bridge_open) {
      identify_bridge_closed_ = true;
    } else if (identify_bridge_closed_) {
      RestartIdentification();
    } else if (stage_count_ > 0) {
      core_.StartIdentification(planned_identification_s_);
      stage_count_ = 0;
    }
  }

  // Timed transitions, taken before the sample is used so that the stage boundary falls on a
  // sample exactly as in the in-process scenario.
  if (state_ == DriveState::kIdentify && identify_target_ > 0 && stage_count_ >= identify_target_) {
    if (StartControl(out)) {
      control_target_ = control_after_identify_;
    } else if (AwaitRefined()) {
      out.plausibility = PlausibilityStatus::kOk;  // the refined estimate decides
      control_target_ = control_after_identify_;
    } else {
      Trip(FaultCode::kIdentificationImplausible,
           PlausibilityFaultValue(out.plausibility, core_.refused_field()));
    }
    identify_target_ = 0;
  }
  if (state_ == DriveState::kControl && control_target_ > 0 && stage_count_ >= control_target_) {
    core_.Stop();
    control_target_ = 0;
    SetState(DriveState::kIdle);
    out.sequence_done = true;
  }

  if (refine_pending_ && state_ == DriveState::kControl && input.status == SampleStatus::kFresh &&
      stage_count_ >= refine_after_samples_) {
    TakeRefined(out);
  }

  if (state_ == DriveState::kControl) CheckTemperature();

  bool active = state_ == DriveState::kIdentify || state_ == DriveState::kControl;
  if (!active) {
    u_V_ = {0.0, 0.0, 0.0};
  } else if (input.status == SampleStatus::kFresh) {
    u_V_ = core_.Step(input.measurement, telemetry);
    out.stepped = true;
    ++stage_count_;
    if (core_.online().running() && !core_.online().estimate().plausible) {
      // The cascade already holds its parameters; a motor this far off is stopped.
      constexpr std::array<std::string_view, 4> kFields{
          kPlausibilityFields[2], kPlausibilityFields[3], kPlausibilityFields[4],
          kPlausibilityFields[5]};
      const std::size_t bad = std::min<std::size_t>(core_.online().estimate().implausible_param, 3);
      Trip(FaultCode::kOnlineEstimateImplausible,
           PlausibilityFaultValue(PlausibilityStatus::kOutOfBounds, kFields[bad]));
    } else {
      FeedOnlineTemperature();
    }
    // Defence in depth: the cascade clamps to the bus limit, so this never trips; if it does,
    // nothing beyond the limit leaves the drive.
    const double limit_V = config_.core.limits.phase_voltage_limit_V * (1.0 + 1e-12);
    for (const double u : u_V_) {
      if (!(std::abs(u) <= limit_V)) {
        Trip(FaultCode::kVoltageCommandOutOfRange, u);
        break;
      }
    }
  }  // else: no fresh sample, the previous voltages stay held
  active = state_ == DriveState::kIdentify || state_ == DriveState::kControl;  // a trip above
  if (!active || awaiting_refined_) u_V_ = {0.0, 0.0, 0.0};
  out.u_V = u_V_;
  out.power_enabled = active && !awaiting_refined_;
  out.state = state_;
  out.state_changed = changed_;
  ++cycle_;
  return out;
}

}  // namespace bldc::core
