// Proves that the plant's per-period calls do not allocate: every malloc / calloc / realloc
// made by this process (C++ new included, CVODE's C allocations included) is counted while a
// guard is active. glibc-only interposition; skipped under sanitizers, which own malloc.

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>
#include <limits>
#include <vector>

#include "bldc/plant/motor_plant.hpp"

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define BLDC_COUNT_ALLOCATIONS 1
namespace {
bool g_counting = false;
long g_allocations = 0;
}  // namespace

extern "C" {
// NOLINTBEGIN(bugprone-reserved-identifier): glibc's own allocator entry points, not ours
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
// NOLINTEND(bugprone-reserved-identifier)

void* malloc(std::size_t size) noexcept {
  if (g_counting) ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t nmemb, std::size_t size) noexcept {
  if (g_counting) ++g_allocations;
  return __libc_calloc(nmemb, size);
}
void* realloc(void* ptr, std::size_t size) noexcept {
  if (g_counting) ++g_allocations;
  return __libc_realloc(ptr, size);
}
}
#endif

namespace bldc::plant {
namespace {

#ifdef BLDC_COUNT_ALLOCATIONS
// Steps `plant` 100 periods (and one rejected period) with the counter on: none may allocate.
void ExpectStepAndSampleDoNotAllocate(MotorPlant& plant) {
  ASSERT_EQ(plant.Step({1.0, 0.0, -1.0}, 1e-4), Status::kOk);  // warm-up outside the guard

  // The counter must see an allocation made through a shared library (libstdc++'s new).
  g_allocations = 0;
  g_counting = true;
  auto* volatile probe = new std::vector<double>(16);
  g_counting = false;
  delete probe;
  ASSERT_GE(g_allocations, 1);

  g_allocations = 0;
  g_counting = true;
  bool all_ok = true;
  double sink = 0.0;
  for (int n = 0; n < 100; ++n) {
    const double u = 50.0 * ((n / 10) % 2 == 0 ? 1.0 : -1.0);
    all_ok = all_ok && plant.Step({u, -u, 0.0}, 1e-4) == Status::kOk;
    sink += plant.Sample().omega_rad_s + plant.TrueState().i_A[0] + plant.TrueParams().Rs_Ohm;
  }
  all_ok = all_ok && plant.Step({0.0, 0.0, 0.0}, std::numeric_limits<double>::quiet_NaN()) ==
                         Status::kInvalidInput;
  g_counting = false;

  EXPECT_TRUE(all_ok);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(g_allocations, 0);
}
#endif

TEST(MotorPlant, StepAndSampleDoNotAllocate) {
#ifndef BLDC_COUNT_ALLOCATIONS
  GTEST_SKIP() << "allocation counting needs glibc without sanitizers";
#else
  PlantConfig c;
  c.load.constant_Nm = 0.01;
  c.load.steps = {{0.0042, 0.02}};  // exercises the split period too
  c.noise.mode = NoiseMode::kSnr;
  c.track_energy = true;
  c.schedule.changes = {{core::ScheduledParam::kRs, core::ChangeKind::kRamp, 0.001, 0.003, 1.3},
                        {core::ScheduledParam::kJ, core::ChangeKind::kStep, 0.0037, 0.0037, 1.5}};
  MotorPlant plant(c);
  ExpectStepAndSampleDoNotAllocate(plant);
#endif
}

TEST(MotorPlant, ErkStepAndSampleDoNotAllocate) {
#ifndef BLDC_COUNT_ALLOCATIONS
  GTEST_SKIP() << "allocation counting needs glibc without sanitizers";
#else
  PlantConfig c;
  c.integrator = IntegratorKind::kArkodeErk;
  c.load.constant_Nm = 0.01;
  c.load.steps = {{0.0042, 0.02}};  // exercises the split period too
  c.noise.mode = NoiseMode::kSnr;
  c.track_energy = true;
  c.initial.omega_rad_s = 300.0;  // and the step boundaries at the corners of e(θ)
  c.schedule.changes = {{core::ScheduledParam::kRs, core::ChangeKind::kRamp, 0.001, 0.003, 1.3},
                        {core::ScheduledParam::kJ, core::ChangeKind::kStep, 0.0037, 0.0037, 1.5}};
  MotorPlant plant(c);
  ExpectStepAndSampleDoNotAllocate(plant);
  EXPECT_EQ(plant.Counters().jac_evals, 0);
#endif
}

}  // namespace
}  // namespace bldc::plant
