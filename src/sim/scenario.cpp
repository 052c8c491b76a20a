#include "bldc/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "bldc/plant/setpoint_delay.hpp"

namespace bldc::sim {

ScenarioConfig PaperScenario() {
  ScenarioConfig c;
  c.plant.params = core::PaperMotor();
  c.plant.load.constant_Nm = 0.01;
  c.drive.core.period_s = 1e-4;
  c.drive.max_missed_samples = 0;  // every in-process sample is fresh, as in lockstep
  SetEncoder(c, core::kDefaultEncoderCountsPerRev);
  return c;
}

void SetEncoder(ScenarioConfig& c, std::int64_t counts_per_rev) {
  c.plant.noise.encoder_counts_per_rev = counts_per_rev;
  c.drive.core.fit.sensor.encoder_count_rad = core::EncoderCount_rad(counts_per_rev);
}

std::string ValidateScenario(const ScenarioConfig& c) {
  if (auto m = core::ValidateDriveStateMachineConfig(c.drive); !m.empty()) {
    return m.Within("drive").Message();
  }
  if (auto m = plant::ValidatePlantConfig(c.plant); !m.empty()) return "plant." + m;
  if (!(std::isfinite(c.identification_s) && c.identification_s > 0.0)) {
    return "identification_s must be > 0, got " + std::to_string(c.identification_s);
  }
  if (c.setpoint_delay_periods < 0 ||
      c.setpoint_delay_periods > plant::SetpointDelayLine::kMaxDelayPeriods) {
    return "setpoint_delay_periods must be in [0, " +
           std::to_string(plant::SetpointDelayLine::kMaxDelayPeriods) + "], got " +
           std::to_string(c.setpoint_delay_periods);
  }
  if (!(std::isfinite(c.control_s) && c.control_s >= 0.0)) {
    return "control_s must be >= 0, got " + std::to_string(c.control_s);
  }
  return {};
}

ScenarioResult RunScenario(const ScenarioConfig& config) {
  if (const std::string msg = ValidateScenario(config); !msg.empty()) {
    throw std::invalid_argument("scenario: " + msg);
  }
  const double period_s = config.drive.core.period_s;
  plant::MotorPlant motor(config.plant);
  // The drive's own state machine, as bldc-drive runs it: the timed sequence, the stage
  // boundaries and every fault check on every sample.
  // The output-error fit runs inline: in process no deadline is at stake, and the state machine
  // takes its estimate at the same control sample as in a lockstep run of the processes.
  core::InlineRefiner refiner(config.drive.core.fit);
  core::DriveStateMachineConfig drive_config = config.drive;
  if (config.control_on_truth) drive_config.control_params = config.plant.params;
  core::DriveStateMachine drive(drive_config, &refiner);
  ScenarioResult result;
  result.true_params = config.plant.params;
  report::SummaryAccumulator acc;
  if (config.record_trace) {
    result.trace.reserve(static_cast<std::size_t>(
        std::lround((config.identification_s + config.control_s) / period_s)));
  }

  core::DriveCommand start;
  start.type = core::CommandType::kStartIdentification;
  start.seq = 0;
  start.identification_s = config.identification_s;
  start.control_s = config.control_s;

  // The emulated power stage of bldc-plant in lockstep: the voltages of a cycle are held over
  // the next period (or setpoint_delay_periods later, an open bridge at once) with the bridge
  // as the drive enabled it, each sample reports what drove the period ending at it, and a
  // set-point of a new drive state restarts the SNR window before the sample that answers it.
  core::StepTelemetry tel;
  plant::SetpointDelayLine delay_line(config.setpoint_delay_periods);
  plant::HeldSetpoint acting{};
  bool bridge_on = false;
  core::DriveState plant_mode = core::DriveState::kIdle;
  bool identified = false;
  for (const core::DriveCommand* command = &start;; command = nullptr) {
    const core::MotorState truth = motor.TrueState();
    core::CycleInput in;
    in.status = core::SampleStatus::kFresh;
    in.measurement = motor.Sample();
    in.measurement.u_applied_valid = true;
    in.measurement.u_applied_V = acting.u_V;
    in.bridge_open = !bridge_on;
    if (config.control_on_truth) drive.GiveControlParams(motor.TrueParams());
    const core::DriveState before = drive.state();
    const core::CycleOutput out = drive.Cycle(in, command, &tel);
    if (before == core::DriveState::kIdentify && out.state != core::DriveState::kIdentify &&
        !identified) {
      identified = true;
      result.control_status = out.plausibility;
      result.estimate = drive.core().estimate();
    }
    if (out.stepped) {
      acc.Add(out.state == core::DriveState::kControl, tel.stage_time_s, truth.omega_rad_s,
              tel.reference.omega_rad_s, out.u_V, truth.i_A);
      if (config.record_trace || config.on_sample) {
        TraceSample sample{in.measurement.t_s,
                           tel,
                           truth,
                           motor.LoadTorque_Nm(),
                           motor.TrueParams(),
                           drive.core().params_in_use(),
                           drive.winding_temperature()};
        if (config.on_sample) config.on_sample(sample);
        if (config.record_trace) result.trace.push_back(sample);
      }
      ++result.samples;
    }
    if (out.sequence_done || out.state == core::DriveState::kFault) break;
    if (out.state != plant_mode) motor.RestartNoiseStatistics();
    plant_mode = out.state;
    if (!out.power_enabled) delay_line.Clear();
    acting = delay_line.Advance(out.power_enabled ? plant::HeldSetpoint{out.u_V, true}
                                                  : plant::HeldSetpoint{});
    bridge_on = acting.bridge_on;
    if (motor.bridge_enabled() != bridge_on) motor.SetBridgeEnabled(bridge_on);
    result.plant_status = motor.Step(acting.u_V, period_s);
    if (result.plant_status != plant::Status::kOk) break;
  }

  if (const core::IdentifiedParams& used = drive.core().estimate();
      identified && used.source == core::Estimator::kOutputError) {
    result.algebraic = result.estimate.params;
    result.estimate = used;
  }
  report::RunSummary& summary = result.summary;
  summary.mode = "in-process";
  summary.true_params = config.plant.params;
  summary.identification_s = config.identification_s;
  summary.tracking_on_true_speed = true;
  summary.loop.period_us = period_s * 1e6;
  summary.loop.timing = "in-process";
  summary.estimate = result.estimate;
  summary.algebraic = result.algebraic;
  summary.loop.cycles = result.samples;
  summary.winding = drive.winding_temperature();
  report::TakeTracking(acc, summary);
  const core::Fault& fault = drive.fault();
  if (fault.code == core::FaultCode::kIdentificationImplausible) {
    summary.faults.push_back({std::string(core::ToString(fault.code)),
                              core::DescribePlausibilityFault(fault.value), 0.0, motor.Time_s()});
  } else if (fault.code != core::FaultCode::kNone) {
    summary.faults.push_back({std::string(core::ToString(fault.code)),
                              std::string(core::ToString(fault.code)), fault.value,
                              motor.Time_s()});
  }
  if (result.plant_status != plant::Status::kOk) {
    summary.faults.push_back(
        {"plant_failure", plant::ToString(result.plant_status), 0.0, motor.Time_s()});
  }
  return result;
}

}  // namespace bldc::sim
