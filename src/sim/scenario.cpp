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

std::vector<TrackingSegment> PaperTrackingWindows() {
  return {TrackingSegment{0.15, 0.25}, TrackingSegment{0.40, 0.50}, TrackingSegment{0.60, 1.0}};
}

std::array<double, 4> RelativeErrors(const core::MotorParams& e, const core::MotorParams& t) {
  return {e.Rs_Ohm / t.Rs_Ohm - 1.0, e.L_H / t.L_H - 1.0, e.ep_Nm_A / t.ep_Nm_A - 1.0,
          e.J_kgm2 / t.J_kgm2 - 1.0};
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
  result.tracking = PaperTrackingWindows();
  std::vector<double> sum_sq(result.tracking.size(), 0.0);
  if (config.record_trace) result.trace.reserve(static_cast<std::size_t>(n_identify + n_control));

  core::StepTelemetry tel;
  const auto run_stage = [&](int periods, bool control) {
    for (int n = 0; n < periods; ++n) {
      const core::MotorState truth = motor.TrueState();
      const core::Measurement m = motor.Sample();
      const core::PhaseArray u = drive.Step(m, &tel);
      for (std::size_t k = 0; k < 3; ++k) {
        result.peak_abs_u_V = std::max(result.peak_abs_u_V, std::abs(u[k]));
        result.peak_abs_i_A = std::max(result.peak_abs_i_A, std::abs(truth.i_A[k]));
        if (control) {
          result.peak_abs_i_control_A = std::max(result.peak_abs_i_control_A, std::abs(truth.i_A[k]));
        }
      }
      if (control) {
        const double t_c = tel.stage_time_s;
        const double err = truth.omega_rad_s - tel.reference.omega_rad_s;
        for (std::size_t s = 0; s < result.tracking.size(); ++s) {
          TrackingSegment& seg = result.tracking[s];
          if (t_c >= seg.from_s - 1e-9 && t_c < seg.to_s - 1e-9) {
            sum_sq[s] += err * err;
            seg.max_abs_rad_s = std::max(seg.max_abs_rad_s, std::abs(err));
            ++seg.samples;
          }
        }
      }
      if (config.record_trace) {
        result.trace.push_back(TraceSample{m.t_s, tel, truth, motor.LoadTorque_Nm()});
      }
      ++result.samples;
      result.plant_status = motor.Step(u, period_s);
      if (result.plant_status != plant::Status::kOk) return false;
    }
    return true;
  };

  drive.StartIdentification();
  motor.RestartNoiseStatistics();
  if (!run_stage(n_identify, false)) return result;
  result.control_status = drive.StartControl();
  result.estimate = drive.estimate();
  if (result.control_status != core::PlausibilityStatus::kOk) return result;
  motor.RestartNoiseStatistics();
  run_stage(n_control, true);
  for (std::size_t s = 0; s < result.tracking.size(); ++s) {
    TrackingSegment& seg = result.tracking[s];
    if (seg.samples > 0) seg.rms_rad_s = std::sqrt(sum_sq[s] / seg.samples);
  }
  return result;
}

}  // namespace bldc::sim
