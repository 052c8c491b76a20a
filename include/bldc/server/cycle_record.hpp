#pragma once
/// What the control thread hands the publisher thread for every cycle, through a bounded
/// lock-free queue. Trivially copyable, fixed size.

#include <cstdint>
#include <type_traits>

#include "bldc/core/drive_state_machine.hpp"
#include "bldc/drivers/driver.hpp"

namespace bldc::server {

struct CycleRecord {
  std::int64_t sequence = 0;      ///< drive cycle counter
  std::int64_t sample_utime = 0;  ///< host time of the sample [µs since epoch]
  double sample_t_s = 0.0;        ///< the newest sample's time on the power stage's clock [s]
  core::DriveState state = core::DriveState::kIdle;
  bool state_changed = false;
  bool stepped = false;  ///< a fresh sample went through the algorithm
  bool sequence_done = false;
  bool power_enabled = false;
  core::CommandResult command_result = core::CommandResult::kNone;
  std::int64_t command_seq = -1;  ///< seq of the command seen this cycle (-1 none)
  std::int64_t last_applied_command_seq = -1;
  core::PlausibilityStatus plausibility = core::PlausibilityStatus::kOk;
  bool refined = false;  ///< the refined estimate arrived this cycle (see refine_status)
  core::PlausibilityStatus refine_status = core::PlausibilityStatus::kOk;
  core::Fault fault{};
  core::WindingTemperatureEstimate winding{};  ///< the winding's temperature from Rs
  double current_limit_A = 0.0;                ///< the cascade's |Ip| clamp (folded back)
  drivers::DriverStatus driver_status = drivers::DriverStatus::kOk;
  core::StepTelemetry telemetry{};  ///< valid when stepped
  core::PhaseArray u_V{0.0, 0.0, 0.0};
  bool has_truth = false;
  core::MotorState truth{};
  double tau_load_Nm = 0.0;
  /// Real time: how late the cycle started on its sample against the power stage's sample
  /// clock (the phase error, rt::SampleClock), or after its deadline when none came [µs].
  float wake_latency_us = 0.0F;
  float compute_us = 0.0F;
  std::int64_t missed_slots = 0;  ///< periods fallen further behind at this cycle (overrun)
  drivers::LinkHealth link{};
};

static_assert(std::is_trivially_copyable_v<CycleRecord>);

}  // namespace bldc::server
