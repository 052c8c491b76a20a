#pragma once
/// The paper's experiment run in one process: the drive's state machine (core::DriveStateMachine,
/// as bldc-drive runs it) against the SUNDIALS plant in lockstep, sample by sample: the timed
/// sequence identify-then-control with the drive's fault checks. This is the reference the
/// multi-process runs are checked against, and what the closed-loop tests run.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bldc/core/drive_state_machine.hpp"
#include "bldc/plant/motor_plant.hpp"
#include "bldc/report/run_summary.hpp"

namespace bldc::sim {

struct TraceSample;

struct ScenarioConfig {
  core::DriveStateMachineConfig drive{};  ///< drive.core.period_s is the control period
  plant::PlantConfig plant{};             ///< the true motor, load and noise
  /// The power stage applies each set-point this many periods late (plant::SetpointDelayLine,
  /// as bldc-plant's PowerStage with plant.setpoint_delay_periods); 0 = at once.
  std::int64_t setpoint_delay_periods = 0;
  double identification_s = 0.05;  ///< identification stage length (paper: 0.05 s)
  double control_s = 1.0;          ///< control stage length, control time runs from 0
  bool record_trace = false;       ///< keep every sample in ScenarioResult::trace
  /// Set: called with every sample as the trace would keep it, in order (a benchmark scores a
  /// long run without keeping it).
  std::function<void(const TraceSample&)> on_sample;
  /// The reference run of a benchmark, in process only: control starts on the plant's
  /// parameters (drive.control_params = plant.params) and the cascade is given the plant's
  /// true parameters before every sample (DriveStateMachine::GiveControlParams), schedule
  /// included.
  bool control_on_truth = false;
};

/// The paper's section V set-up: its motor, τL = 0.01 N·m, gains, reference, 10 kHz; noise as
/// given (mode kNone, or kSnr at snr_db with seed); the drive's default encoder
/// (core::kDefaultEncoderCountsPerRev), as bldc-plant and bldc-drive default to.
ScenarioConfig PaperScenario();

/// The encoder of the emulated motor and what the drive's estimators know of it, together.
void SetEncoder(ScenarioConfig& config, std::int64_t counts_per_rev);

/// Empty when valid, otherwise names the first bad field.
std::string ValidateScenario(const ScenarioConfig& config);

/// One recorded sample (ScenarioConfig::record_trace).
struct TraceSample {
  double t_s = 0.0;
  core::StepTelemetry telemetry{};  ///< what the drive saw and computed
  core::MotorState truth{};         ///< the plant's true state at t_s
  double tau_load_Nm = 0.0;
  core::MotorParams true_params{};    ///< the plant's parameters at t_s (PlantConfig::schedule)
  core::MotorParams params_in_use{};  ///< the parameters the cascade used (control)
  core::WindingTemperatureEstimate winding{};  ///< the drive's, after this sample
};

struct ScenarioResult {
  core::MotorParams true_params{};
  /// The estimate control ended on: the refined one when it replaced the algebraic one.
  core::IdentifiedParams estimate{};
  std::optional<core::MotorParams> algebraic;  ///< the algebraic estimate, when replaced
  core::PlausibilityStatus control_status{};   ///< why control did (not) start
  /// Tracking on the true speed in the paper's windows, peaks of the commanded voltage and of
  /// the true currents, as bldc-drive reports them.
  report::RunSummary summary;
  int samples = 0;
  plant::Status plant_status = plant::Status::kOk;
  std::vector<TraceSample> trace;
};

/// Runs the scenario. Throws std::invalid_argument for a bad config (naming the field). A
/// fault of the drive's state machine ends the run with it in result.summary.faults; a plant
/// integration failure ends it with result.plant_status set.
ScenarioResult RunScenario(const ScenarioConfig& config);

}  // namespace bldc::sim
