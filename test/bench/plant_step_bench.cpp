// Cost of MotorPlant::Step for one 100 µs period, per integrator at its default tolerances,
// on two inputs recorded once: the paper's open-loop identification input (50 ms) and the
// voltages ControlCore applies in closed loop (50 ms identification, then 0.45 s of control up
// the reference). The plant replays the recording from its start and is rebuilt (untimed) at
// the end, so every iteration integrates a period of the recorded trajectory.
// Counters: RHS evaluations and internal steps per period.

#include <benchmark/benchmark.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "bldc/core/control_core.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/plant/motor_plant.hpp"

namespace {

using namespace bldc;

constexpr double kPeriod_s = 1e-4;

plant::PlantConfig Config(plant::IntegratorKind kind, double tol) {
  plant::PlantConfig c;
  c.load.constant_Nm = 0.01;  // the paper's τL
  c.integrator = kind;
  c.rtol = tol;
  c.atol = tol;
  return c;
}

const std::vector<core::PhaseArray>& PaperInput() {
  static const std::vector<core::PhaseArray> u = [] {
    std::vector<core::PhaseArray> v(500);
    for (std::size_t n = 0; n < v.size(); ++n) {
      const double t_s = static_cast<double>(n) * kPeriod_s;
      for (std::size_t k = 0; k < 3; ++k) {
        v[n][k] = 70.0 * core::BackEmfShape(600.0 * t_s - core::kPhaseShift_rad[k]);
      }
    }
    return v;
  }();
  return u;
}

const std::vector<core::PhaseArray>& ClosedLoopInput() {
  static const std::vector<core::PhaseArray> u = [] {
    plant::MotorPlant motor(Config(plant::IntegratorKind::kCvodeBdf, 1e-12));
    core::ControlCore drive{core::ControlCoreConfig{}};
    std::vector<core::PhaseArray> v;
    drive.StartIdentification();
    for (int n = 0; n < 5000; ++n) {
      if (n == 500) static_cast<void>(drive.StartControl());
      v.push_back(drive.Step(motor.Sample()));
      static_cast<void>(motor.Step(v.back(), kPeriod_s));
    }
    return v;
  }();
  return u;
}

void BM_PlantStep(benchmark::State& state, plant::IntegratorKind kind,
                  const std::vector<core::PhaseArray>& (*input)()) {
  const std::vector<core::PhaseArray>& u = input();
  const plant::PlantConfig config = Config(kind, plant::kDefaultRtol);
  auto motor = std::make_unique<plant::MotorPlant>(config);
  // Rebuilding the plant is untimed; its first period (ARKODE's initial-step estimate: ~10
  // steps) is timed, once per recording, as a drive restart would pay it.
  plant::IntegratorCounters work{};
  std::size_t i = 0;
  long periods = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): benchmark's idiom
    if (motor->Step(u[i], kPeriod_s) != plant::Status::kOk) {
      state.SkipWithError("plant step failed");
      break;
    }
    ++periods;
    if (++i == u.size()) {
      state.PauseTiming();
      const plant::IntegratorCounters c = motor->Counters();
      work.rhs_evals += c.rhs_evals;
      work.steps += c.steps;
      motor = std::make_unique<plant::MotorPlant>(config);
      i = 0;
      state.ResumeTiming();
    }
  }
  const plant::IntegratorCounters c = motor->Counters();
  work.rhs_evals += c.rhs_evals;
  work.steps += c.steps;
  if (periods > 0) {
    const double n = static_cast<double>(periods);
    state.counters["rhs_per_period"] = static_cast<double>(work.rhs_evals) / n;
    state.counters["steps_per_period"] = static_cast<double>(work.steps) / n;
  }
  state.SetLabel(plant::ToString(kind));
}

BENCHMARK_CAPTURE(BM_PlantStep, cvode_paper_input, plant::IntegratorKind::kCvodeBdf, PaperInput)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PlantStep, arkode_erk_paper_input, plant::IntegratorKind::kArkodeErk,
                  PaperInput)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PlantStep, cvode_closed_loop, plant::IntegratorKind::kCvodeBdf,
                  ClosedLoopInput)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PlantStep, arkode_erk_closed_loop, plant::IntegratorKind::kArkodeErk,
                  ClosedLoopInput)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
