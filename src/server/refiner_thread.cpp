#include "bldc/server/refiner_thread.hpp"

#include <algorithm>
#include <chrono>

namespace bldc::server {

namespace {
// Lockstep: one TryTake waits at most this fraction of the power stage's watchdog, so that a
// slow machine (a VM under software emulation, a sanitizer build) delays the switch instead
// of faulting the link; the next cycle waits again.
constexpr double kLockstepWaitFractionOfWatchdog = 0.6;
// Lockstep: after this much waiting in all the fit is given up (the algebraic estimate then
// stays in use, as after a failed fit).
constexpr auto kLockstepFitTimeout = std::chrono::seconds(30);
}  // namespace

std::chrono::steady_clock::duration RefinerThread::LockstepWaitPerCycle(
    double peer_watchdog_s) noexcept {
  if (!(peer_watchdog_s > 0.0)) return kLockstepFitTimeout;
  const double wait_s = std::min(kLockstepWaitFractionOfWatchdog * peer_watchdog_s,
                                 std::chrono::duration<double>(kLockstepFitTimeout).count());
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(wait_s));
}

RefinerThread::RefinerThread(const core::OutputErrorConfig& config, int capacity, bool lockstep,
                             double peer_watchdog_s)
    : config_(config),
      wait_for_fit_(lockstep),
      wait_per_cycle_(LockstepWaitPerCycle(peer_watchdog_s)) {
  for (Input& in : input_) in.samples.reserve(static_cast<std::size_t>(std::max(capacity, 1)));
  worker_ = std::thread([this] { Worker(); });
}

RefinerThread::~RefinerThread() {
  stop_.store(true, std::memory_order_release);
  submitted_.fetch_add(1, std::memory_order_acq_rel);  // wakes the worker
  submitted_.notify_one();
  worker_.join();
}

void RefinerThread::Submit(std::span<const core::WindowSample> window,
                           const core::MotorParams& start) noexcept {
  const std::uint64_t gen = submitted_.load(std::memory_order_relaxed) + 1;
  Input& in = input_[gen % 2];
  const std::size_t n = std::min(window.size(), in.samples.capacity());
  in.samples.assign(window.begin(), window.begin() + static_cast<std::ptrdiff_t>(n));
  in.start = start;
  wanted_ = gen;
  waited_ = {};
  submitted_.store(gen, std::memory_order_release);
  submitted_.notify_one();  // a futex wake: never blocks the caller
}

bool RefinerThread::TryTake(core::RefineOutcome& outcome) noexcept {
  if (wanted_ == 0) return false;
  if (wait_for_fit_) {
    const auto start = std::chrono::steady_clock::now();
    while (result_gen_.load(std::memory_order_acquire) != wanted_) {
      const auto now = std::chrono::steady_clock::now();
      if (now - start >= wait_per_cycle_) {
        waited_ += now - start;
        if (waited_ < kLockstepFitTimeout) return false;  // again next cycle
        outcome = core::RefineOutcome{};                  // kFailed: the algebraic estimate stays
        wanted_ = 0;
        return true;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  } else if (result_gen_.load(std::memory_order_acquire) != wanted_) {
    return false;
  }
  outcome = result_;
  wanted_ = 0;
  return true;
}

void RefinerThread::Cancel() noexcept { wanted_ = 0; }

void RefinerThread::Worker() noexcept {
  std::uint64_t done = 0;
  std::vector<core::WindowSample> window;
  while (!stop_.load(std::memory_order_acquire)) {
    submitted_.wait(done, std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) break;
    const std::uint64_t gen = submitted_.load(std::memory_order_acquire);
    if (gen == done) continue;
    const Input& in = input_[gen % 2];
    core::MotorParams start{};
    try {
      window.assign(in.samples.begin(), in.samples.end());
      start = in.start;
    } catch (...) {
      window.clear();
    }
    // A Submit meanwhile may have overwritten the other buffer only; a second one (gen + 2)
    // this one: then its copy is discarded and the newest generation taken instead.
    if (submitted_.load(std::memory_order_acquire) >= gen + 2) {
      done = gen;
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    core::RefineOutcome out;
    try {
      out.fit = core::FitOutputError(window, start, config_);
    } catch (...) {  // std::bad_alloc: a failed fit
      out.fit = core::OutputErrorResult{};
    }
    out.compute_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    done = gen;
    if (submitted_.load(std::memory_order_acquire) != gen) continue;  // replaced meanwhile
    result_ = out;
    result_gen_.store(gen, std::memory_order_release);
  }
}

}  // namespace bldc::server
