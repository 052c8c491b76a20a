// Cost of one per-sample step of the drive's algorithm: the identifier (with and without the
// 3×3 solve), the GPI cascade, and the cascade with the on-line estimator. Inputs are a
// pre-recorded noise-free trajectory so the plant's cost is not measured.

#include <benchmark/benchmark.h>

#include <vector>

#include "../support/rk4_motor.hpp"
#include "bldc/core/control_core.hpp"

namespace {

using namespace bldc;

/// Samples of the closed loop (identification then control) at 10 kHz, recorded once.
struct Recording {
  std::vector<core::Measurement> identify;
  std::vector<core::Measurement> control;
  core::IdentifiedParams estimate;
};

const Recording& Record() {
  static const Recording rec = [] {
    Recording r;
    core::ControlCore drive{core::ControlCoreConfig{}};
    const core::MotorParams motor = core::PaperMotor();
    core::MotorStateVector x{};
    double t = 0.0;
    const auto run = [&](std::vector<core::Measurement>& out, int n) {
      for (int k = 0; k < n; ++k) {
        const core::MotorState s = core::FromVector(x);
        const core::Measurement m{t, s.i_A, s.omega_rad_s, s.theta_rad};
        out.push_back(m);
        const core::PhaseArray u = drive.Step(m);
        test::Rk4Advance(motor, x, u, 0.01, 1e-4, 4);
        t += 1e-4;
      }
    };
    drive.StartIdentification();
    run(r.identify, 500);
    drive.StartControl();
    r.estimate = drive.estimate();
    run(r.control, 10000);
    return r;
  }();
  return rec;
}

void BM_IdentifyStep(benchmark::State& state) {
  const Recording& rec = Record();
  core::ControlCoreConfig cfg;
  cfg.solve_every = static_cast<int>(state.range(0));
  core::ControlCore drive(cfg);
  std::size_t i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): benchmark's idiom
    if (i == 0) drive.StartIdentification();
    benchmark::DoNotOptimize(drive.Step(rec.identify[i]));
    i = (i + 1) % rec.identify.size();
  }
  state.SetLabel(state.range(0) == 1 ? "solve every sample" : "solve every 1000th sample");
}
BENCHMARK(BM_IdentifyStep)->Arg(1)->Arg(1000);

void BM_ControlStep(benchmark::State& state) {
  const Recording& rec = Record();
  core::ControlCore drive{core::ControlCoreConfig{}};
  drive.StartControlWith(rec.estimate);
  core::StepTelemetry tel;
  std::size_t i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): benchmark's idiom
    benchmark::DoNotOptimize(drive.Step(rec.control[i], &tel));
    i = (i + 1) % rec.control.size();
  }
  state.SetLabel("GPI cascade + telemetry");
}
BENCHMARK(BM_ControlStep);

void BM_ControlStepOnline(benchmark::State& state) {
  const Recording& rec = Record();
  core::ControlCoreConfig cfg;
  cfg.online = true;
  cfg.online_estimator.excite_j_above_relative_sigma = 0.01;  // both excitations, throughout
  core::ControlCore drive{cfg};
  drive.StartControlWith(rec.estimate);
  core::StepTelemetry tel;
  std::size_t i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): benchmark's idiom
    benchmark::DoNotOptimize(drive.Step(rec.control[i], &tel));
    i = (i + 1) % rec.control.size();
  }
  state.SetLabel("GPI cascade + on-line estimator + excitation + telemetry");
}
BENCHMARK(BM_ControlStepOnline);

}  // namespace

BENCHMARK_MAIN();
