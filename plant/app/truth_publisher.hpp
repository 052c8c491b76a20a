#pragma once
/// The emulator's truth telemetry: the plant loop pushes one TruthRecord per period into a
/// bounded lock-free queue; a separate, non-real-time thread batches them into
/// bldc_lcm::plant_samples_t (channel NAME_PLANT_TRUTH) and publishes bldc_lcm::plant_params_t
/// (NAME_PLANT_PARAMS) at start, at 1 Hz and as soon as a record's true parameters differ from
/// the last published (a scheduled change; a ramp: at most every kParamsMinInterval); NAME is
/// PlantParamsInfo::name (lcm_channels.hpp). The loop never touches LCM.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/rt/spsc_queue.hpp"
#include "bldc/server/lcm_channels.hpp"

namespace lcm {
class LCM;
}  // namespace lcm

namespace bldc::plant::app {

/// The true state at the start of period `sequence` and the voltage held over it.
struct TruthRecord {
  std::int64_t sequence = 0;            ///< period index n (state at t = n·period)
  double t_s = 0.0;                     ///< plant time [s]
  core::PhaseArray i_A{0.0, 0.0, 0.0};  ///< true phase currents [A]
  double omega_rad_s = 0.0;
  double theta_rad = 0.0;               ///< unwrapped [rad]
  core::PhaseArray u_V{0.0, 0.0, 0.0};  ///< applied over [t_s, t_s + period) [V]
  double tau_load_Nm = 0.0;
  core::MotorParams params{};  ///< the true parameters at t_s (under the schedule)
};

/// 2^14 records: 1.6 s of telemetry at 10 kHz before the loop starts dropping.
using TruthQueue = rt::SpscQueue<TruthRecord, 16384>;

/// The static part of plant_params_t.
struct PlantParamsInfo {
  std::string name = std::string(server::kDefaultDriveName);  ///< the channels' prefix
  core::MotorParams params{};  ///< at start; later the newest record's
  double period_us = 100.0;
  std::string timing = "lockstep";
  std::string noise_mode = "snr";
  double snr_db = 20.0;
  std::int64_t seed = 1;
  double tau_load_Nm = 0.0;  ///< at start; later the newest record's
};

/// Owns the LCM instance and the publishing thread (the TruthQueue's only consumer).
class TruthPublisher {
 public:
  /// Opens LCM at url. Throws std::runtime_error naming the URL if LCM cannot start.
  TruthPublisher(const std::string& url, PlantParamsInfo info, TruthQueue& queue);
  /// Publishes on a caller-owned LCM instance (tests: memq://), which must outlive this.
  TruthPublisher(lcm::LCM& lcm, PlantParamsInfo info, TruthQueue& queue);
  ~TruthPublisher();
  TruthPublisher(const TruthPublisher&) = delete;
  TruthPublisher& operator=(const TruthPublisher&) = delete;

  /// Starts the thread (call before the loop thread raises its own priority or pins itself,
  /// so this thread does not inherit them).
  void Start();
  /// Drains what is queued, publishes the last partial batch and joins. Idempotent.
  void Stop();

  std::uint64_t BatchesPublished() const noexcept { return batches_.load(); }
  std::uint64_t PublishFailures() const noexcept { return failures_.load(); }

 private:
  struct Impl;
  static std::unique_ptr<Impl> MakeOwning(const std::string& url, PlantParamsInfo info);
  void Run();

  std::unique_ptr<Impl> impl_;
  TruthQueue& queue_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> batches_{0};
  std::atomic<std::uint64_t> failures_{0};
};

}  // namespace bldc::plant::app
