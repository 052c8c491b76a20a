#pragma once
/// The drive server's core::Refiner: the output-error fit on a worker thread of normal
/// priority, so that the control thread never waits for it or allocates. Submit copies the
/// window into one of two preallocated buffers and wakes the worker; TryTake looks at an
/// atomic. In lockstep TryTake waits for the fit instead (the simulated time stands still
/// meanwhile), which makes the switch sample, and so the run, repeatable as long as the fit
/// takes less than one cycle's wait, LockstepWaitPerCycle of the power stage's watchdog
/// (beyond, the switch slips by whole cycles rather than hold the power stage past its
/// watchdog).

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "bldc/core/refiner.hpp"

namespace bldc::server {

class RefinerThread final : public core::Refiner {
 public:
  /// How long one lockstep TryTake waits: 60 % of the power stage's command watchdog (the
  /// rest is its margin for the cycle's own work), or without a per-cycle limit when the
  /// watchdog is off (peer_watchdog_s <= 0). Either way all waits together end at 30 s, after
  /// which the fit counts as failed.
  static std::chrono::steady_clock::duration LockstepWaitPerCycle(double peer_watchdog_s) noexcept;

  /// Starts the worker. capacity: the longest window Submit takes (longer ones are cut).
  /// lockstep: TryTake waits for the fit, at most LockstepWaitPerCycle(peer_watchdog_s) a call.
  RefinerThread(const core::OutputErrorConfig& config, int capacity, bool lockstep,
                double peer_watchdog_s);
  ~RefinerThread() override;
  RefinerThread(const RefinerThread&) = delete;
  RefinerThread& operator=(const RefinerThread&) = delete;

  void Submit(std::span<const core::WindowSample> window,
              const core::MotorParams& start) noexcept override;
  bool TryTake(core::RefineOutcome& outcome) noexcept override;
  void Cancel() noexcept override;

 private:
  struct Input {
    std::vector<core::WindowSample> samples;  // reserved to capacity
    core::MotorParams start{};
  };
  void Worker() noexcept;

  core::OutputErrorConfig config_;
  bool wait_for_fit_;
  std::chrono::steady_clock::duration wait_per_cycle_;
  std::array<Input, 2> input_;
  // Generation g's window is in input_[g % 2]; 0 = none yet. Written by the control thread.
  std::atomic<std::uint64_t> submitted_{0};
  std::uint64_t wanted_ = 0;  // the generation TryTake may return (0: none); control thread only
  std::chrono::steady_clock::duration waited_{};  // lockstep: waited for `wanted_` so far
  core::RefineOutcome result_{};
  std::atomic<std::uint64_t> result_gen_{0};  // the generation result_ holds (release/acquire)
  std::atomic<bool> stop_{false};
  std::thread worker_;
};

}  // namespace bldc::server
