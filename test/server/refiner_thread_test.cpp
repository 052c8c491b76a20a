// server::RefinerThread: the fit off the control thread, the lockstep wait and its bound.

#include "bldc/server/refiner_thread.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "../support/rk4_motor.hpp"
#include "bldc/core/excitation.hpp"

namespace bldc::server {
namespace {

using std::chrono::milliseconds;

/// The paper's excitation on the noise-free motor: 500 samples at 10 kHz.
std::vector<core::WindowSample> PaperWindow() {
  const core::MotorParams p = core::PaperMotor();
  core::IdentificationExcitation excitation{core::ExcitationConfig{}};
  core::MotorStateVector x{};
  core::PhaseArray u{0.0, 0.0, 0.0};
  std::vector<core::WindowSample> window;
  for (int k = 0; k < 500; ++k) {
    if (k > 0) test::Rk4Advance(p, x, u, 0.01, 1e-4, 20);
    const core::MotorState s = core::FromVector(x);
    core::WindowSample w;
    w.t_s = k * 1e-4;
    w.i_A = s.i_A;
    w.omega_rad_s = s.omega_rad_s;
    w.theta_rad = s.theta_rad;
    w.u_V = u;
    window.push_back(w);
    u = excitation.Step(w.t_s, s.i_A, s.theta_rad, 1e-4);
  }
  return window;
}

core::MotorParams Off(const core::MotorParams& p) {
  return {p.Rs_Ohm * 1.05, p.L_H * 0.95, p.ep_Nm_A * 1.05, p.J_kgm2 * 0.95};
}

TEST(RefinerThread, ALockstepCycleWaitsAtMostSixTenthsOfThePeersWatchdog) {
  using D = std::chrono::duration<double>;
  EXPECT_NEAR(D(RefinerThread::LockstepWaitPerCycle(0.5)).count(), 0.3, 1e-9);
  EXPECT_NEAR(D(RefinerThread::LockstepWaitPerCycle(20.0)).count(), 12.0, 1e-9);
  // No watchdog: only the 30 s bound on all waits together.
  EXPECT_NEAR(D(RefinerThread::LockstepWaitPerCycle(0.0)).count(), 30.0, 1e-9);
  EXPECT_NEAR(D(RefinerThread::LockstepWaitPerCycle(1e6)).count(), 30.0, 1e-9);
}

TEST(RefinerThread, NothingToTakeBeforeASubmit) {
  RefinerThread r(core::OutputErrorConfig{}, 1000, /*lockstep=*/true, 0.5);
  core::RefineOutcome out;
  EXPECT_FALSE(r.TryTake(out));  // does not wait: nothing was submitted
}

TEST(RefinerThread, RealTimeNeverWaitsAndDeliversTheFitOnceLater) {
  const std::vector<core::WindowSample> window = PaperWindow();
  const core::MotorParams truth = core::PaperMotor();
  RefinerThread r(core::OutputErrorConfig{}, 1000, /*lockstep=*/false, 0.0);
  core::RefineOutcome out;
  r.Submit(window, Off(truth));
  const auto t0 = std::chrono::steady_clock::now();
  const bool at_once = r.TryTake(out);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, milliseconds(5));  // no fit on this thread
  bool taken = at_once;
  while (!taken && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    std::this_thread::sleep_for(milliseconds(1));
    taken = r.TryTake(out);
  }
  ASSERT_TRUE(taken);
  ASSERT_NE(out.fit.status, core::FitStatus::kFailed);
  EXPECT_NEAR(out.fit.params.ep_Nm_A / truth.ep_Nm_A, 1.0, 1e-3);
  EXPECT_NEAR(out.fit.params.J_kgm2 / truth.J_kgm2, 1.0, 1e-3);
  EXPECT_GT(out.compute_s, 0.0);
  EXPECT_FALSE(r.TryTake(out));  // once per Submit
}

TEST(RefinerThread, LockstepWaitsForTheFitSoTheSwitchSampleRepeats) {
  const std::vector<core::WindowSample> window = PaperWindow();
  RefinerThread r(core::OutputErrorConfig{}, 1000, /*lockstep=*/true, 0.0);
  core::RefineOutcome out;
  r.Submit(window, Off(core::PaperMotor()));
  ASSERT_TRUE(r.TryTake(out));  // the first call, however long the fit takes
  EXPECT_NE(out.fit.status, core::FitStatus::kFailed);
}

TEST(RefinerThread, ACancelledFitIsNeverTaken) {
  const std::vector<core::WindowSample> window = PaperWindow();
  RefinerThread r(core::OutputErrorConfig{}, 1000, /*lockstep=*/true, 0.0);
  core::RefineOutcome out;
  r.Submit(window, Off(core::PaperMotor()));
  r.Cancel();
  EXPECT_FALSE(r.TryTake(out));
}

TEST(RefinerThread, AWindowLongerThanTheCapacityIsCutNotOverrun) {
  const std::vector<core::WindowSample> window = PaperWindow();
  RefinerThread r(core::OutputErrorConfig{}, 400, /*lockstep=*/true, 0.0);
  core::RefineOutcome out;
  r.Submit(window, Off(core::PaperMotor()));
  ASSERT_TRUE(r.TryTake(out));
  EXPECT_NE(out.fit.status, core::FitStatus::kFailed);
}

}  // namespace
}  // namespace bldc::server
