#pragma once
/// The paper's experiment run in one process: DriveCore against the SUNDIALS plant, sample by
/// sample, identification for a while and then control on the reference. This is the reference
/// the multi-process runs are checked against, and what the closed-loop tests run.

#include <cstdint>
#include <string>
#include <vector>

#include "bldc/core/drive_core.hpp"
#include "bldc/plant/motor_plant.hpp"

namespace bldc::sim {

struct ScenarioConfig {
  core::DriveCoreConfig drive{};   ///< drive.period_s is the control period
  plant::PlantConfig plant{};      ///< the true motor, load and noise
  double identification_s = 0.05;  ///< identification stage length (paper: 0.05 s)
  double control_s = 1.0;          ///< control stage length, control time runs from 0
  bool record_trace = false;       ///< keep every sample in ScenarioResult::trace
};

/// The paper's section V set-up: its motor, τL = 0.01 N·m, gains, reference, 10 kHz; noise as
/// given (mode kNone, or kSnr at snr_db with seed).
ScenarioConfig PaperScenario();

/// Empty when valid, otherwise names the first bad field.
std::string ValidateScenario(const ScenarioConfig& config);

/// Tracking error of the true speed against ω* over the control-time window [from_s, to_s).
struct TrackingSegment {
  double from_s = 0.0;
  double to_s = 0.0;
  double rms_rad_s = 0.0;
  double max_abs_rad_s = 0.0;
  int samples = 0;
};

/// One recorded sample (ScenarioConfig::record_trace).
struct TraceSample {
  double t_s = 0.0;
  core::StepTelemetry telemetry{};  ///< what the drive saw and computed
  core::MotorState truth{};         ///< the plant's true state at t_s
  double tau_load_Nm = 0.0;
};

struct ScenarioResult {
  core::MotorParams true_params{};
  core::IdentifiedParams estimate{};         ///< at the end of identification
  core::PlausibilityStatus control_status{};  ///< why control did (not) start
  std::vector<TrackingSegment> tracking;      ///< the paper's three windows
  double peak_abs_u_V = 0.0;                  ///< over the whole run, commanded
  double peak_abs_i_A = 0.0;                  ///< over the whole run, true currents
  double peak_abs_i_control_A = 0.0;          ///< control stage only, true currents
  int samples = 0;
  plant::Status plant_status = plant::Status::kOk;
  std::vector<TraceSample> trace;
};

/// Runs the scenario. Throws std::invalid_argument for a bad config (naming the field);
/// a plant integration failure ends the run early with result.plant_status set.
ScenarioResult RunScenario(const ScenarioConfig& config);

/// The paper's tracking windows in control time: [0.15, 0.25), [0.40, 0.50), [0.60, 1.0).
std::vector<TrackingSegment> PaperTrackingWindows();

/// Relative error estimate/truth − 1 for each parameter, in the order Rs, L, ep, J.
std::array<double, 4> RelativeErrors(const core::MotorParams& estimate,
                                     const core::MotorParams& truth);

}  // namespace bldc::sim
