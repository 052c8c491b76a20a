#include "bldc/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bldc::sim {

ScenarioConfig PaperScenario() {
  ScenarioConfig c;
  c.plant.params = core::PaperMotor();
  c.plant.load.constant_Nm = 0.01;
  c.drive.period_s = 1e-4;
  return c;
}

std::string ValidateScenario(const ScenarioConfig& c) {
  if (auto m = core::ValidateDriveCoreConfig(c.drive); !m.empty()) return "drive." + m;
  if (auto m = plant::ValidatePlantConfig(c.plant); !m.empty()) return "plant." + m;
  if (!(std::isfinite(c.identification_s) && c.identification_s > 0.0)) {
    return "identification_s must be > 0, got " + std::to_string(c.identification_s);
  }
  if (!(std::isfinite(c.control_s) && c.control_s >= 0.0)) {
    return "control_s must be >= 0, got " + std::to_string(c.control_s);
  }
  return {};
}

namespace {
int PeriodsIn(double duration_s, double period_s) {
  return static_cast<int>(std::lround(duration_s / period_s));
}
}  // namespace

ScenarioResult RunScenario(const ScenarioConfig& config) {
  if (const std::string msg = ValidateScenario(config); !msg.empty()) {
    throw std::invalid_argument("scenario: " + msg);
  }
  const double period_s = config.drive.period_s;
  const int n_identify = PeriodsIn(config.identification_s, period_s);
  const int n_control = PeriodsIn(config.control_s, period_s);

  plant::MotorPlant motor(config.plant);
  core::DriveCore drive(config.drive);
  ScenarioResult result;
  result.true_params = config.plant.params;
  report::SummaryAccumulator acc;
  if (config.record_trace) {
    result.trace.reserve(static_cast<std::size_t>(n_identify) +
                         static_cast<std::size_t>(n_control));
  }

  core::StepTelemetry tel;
  const auto run_stage = [&](int periods, bool control) {
    for (int n = 0; n < periods; ++n) {
      const core::MotorState truth = motor.TrueState();
      const core::Measurement m = motor.Sample();
      // The emulator process learns of a stage change with the stage's first command, so its
      // new SNR window starts with the stage's second sample; do the same here, so the two
      // give the same numbers for the same seed.
      if (n == 0) motor.RestartNoiseStatistics();
      const core::PhaseArray u = drive.Step(m, &tel);
      acc.Add(control, tel.stage_time_s, truth.omega_rad_s, tel.reference.omega_rad_s, u,
              truth.i_A);
      if (config.record_trace) {
        result.trace.push_back(TraceSample{m.t_s, tel, truth, motor.LoadTorque_Nm()});
      }
      ++result.samples;
      result.plant_status = motor.Step(u, period_s);
      if (result.plant_status != plant::Status::kOk) return false;
    }
    return true;
  };

  report::RunSummary& summary = result.summary;
  summary.mode = "in-process";
  summary.true_params = config.plant.params;
  summary.identification_s = config.identification_s;
  summary.tracking_on_true_speed = true;
  summary.loop.period_us = period_s * 1e6;
  summary.loop.timing = "in-process";
  const auto finish = [&] {
    summary.estimate = result.estimate;
    summary.loop.cycles = result.samples;
    report::TakeTracking(acc, summary);
    if (result.control_status != core::PlausibilityStatus::kOk) {
      summary.faults.push_back({"identification_implausible",
                                std::string(core::ToString(result.control_status)), 0.0,
                                config.identification_s});
    }
    if (result.plant_status != plant::Status::kOk) {
      summary.faults.push_back(
          {"plant_failure", plant::ToString(result.plant_status), 0.0, motor.Time_s()});
    }
    return result;
  };

  drive.StartIdentification();
  if (!run_stage(n_identify, false)) return finish();
  result.control_status = drive.StartControl();
  result.estimate = drive.estimate();
  if (result.control_status != core::PlausibilityStatus::kOk) return finish();
  run_stage(n_control, true);
  return finish();
}

}  // namespace bldc::sim
