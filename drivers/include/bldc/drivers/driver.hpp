#pragma once
/// The one seam between the drive's control loop and a power stage: the SUNDIALS emulator over
/// a local socket, or an inverter on a CAN bus. The control loop only ever sees this interface.

#include <cstdint>
#include <string_view>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/wire/power_stage_codes.hpp"

namespace bldc::drivers {

/// Banded result codes (moteus style): 0 ok; 1–9 no data yet (not an error); 2x link faults;
/// 3x faults the power stage reports; 4x bad calls.
enum class DriverStatus : std::uint8_t {
  kOk = 0,
  kNoNewSample = 1,  ///< no sample by the deadline (real time: not an error by itself)
  /// Nothing newer for longer than the peer's stall bound, which it said it absorbs (the
  /// emulator's stall absorbing, wire/emulator_protocol.hpp): no verdict yet. The sample that
  /// ends the silence says whether the peer held its time over it (Feedback::after_stall).
  kPeerHolding = 2,
  kTimeout = 20,          ///< no sample by the deadline
  kLinkLost = 21,         ///< peer closed, socket or bus error
  kProtocolError = 22,    ///< malformed, unexpected or out-of-sequence frame
  kBusOff = 23,           ///< the CAN controller is bus-off
  kE2eFailure = 24,       ///< consecutive frames rejected by the end-to-end check
  kPeerFault = 30,        ///< the power stage (emulator / inverter) reports a fault
  kNotOpen = 40,          ///< Open() not called or failed
  kInvalidArgument = 41,  ///< non-finite voltage or similar
};

const char* ToString(DriverStatus s) noexcept;

/// The mode code every Write carries (a wire contract, shared with the power stage).
using wire::DriveModeCode;

/// One sample from the power stage.
struct Feedback {
  core::Measurement measurement{};  ///< t_s on the power stage's time base
  std::int64_t sample_utime = 0;    ///< host time the sample was received [µs since epoch]
  std::int64_t sequence = 0;        ///< the peer's sample counter
  std::uint32_t peer_status = 0;    ///< wire::kStatus* bits of the peer (0 = healthy)
  /// The power stage's bridge over the period ending at this sample: false when it was open
  /// (disabled, coasting through a late set-point, or tripped).
  bool bridge_enabled = false;
  /// The emulator also sends its true state, so runs can be scored; never set by hardware.
  bool has_truth = false;
  core::MotorState truth{};
  double tau_load_Nm = 0.0;
  /// The power stage held its time over a host stall just before this sample, for stall_ns
  /// [ns] (the emulator's stall absorbing; never on hardware).
  bool after_stall = false;
  std::int64_t stall_ns = 0;
  /// Real time: the sample was already waiting when Read was called, so the loop, not the
  /// power stage, was late for it.
  bool waiting_at_read = false;
};

/// Counters of the link, for telemetry (BLDC_LINK_STATS). The bus and E2E fields are the CAN
/// link's; the emulator link leaves them 0.
struct LinkHealth {
  bool connected = false;
  bool enabled = false;
  std::uint64_t commands_sent = 0;
  std::uint64_t samples_received = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t protocol_errors = 0;
  double round_trip_last_us = 0.0;
  double round_trip_max_us = 0.0;
  double round_trip_mean_us = 0.0;
  std::uint64_t e2e_failures = 0;  ///< frames of this peer rejected by the E2E check
  /// Samples (CAN: frames) the power stage sent that never arrived: gaps in its sequence
  /// (the emulator's sample counter, the CAN alive counters) accepted.
  std::uint64_t frames_lost = 0;
  std::uint64_t frames_ignored = 0;  ///< frames for other nodes / messages
  std::uint64_t peer_faults = 0;     ///< fault frames / samples with fault bits
  /// Samples with the bridge open although the drive enabled it and had seen it closed: the
  /// power stage coasted (a set-point late or refused as stale) or tripped.
  std::uint64_t coasted_samples = 0;
  std::uint64_t heartbeats = 0;        ///< usable heartbeats from the peer
  std::uint8_t peer_state = 0;         ///< the peer's state from its newest heartbeat
  std::uint8_t bus_state = 0;          ///< transport::CanBusState: 0 error active .. 3 bus-off
  std::uint64_t bus_error_frames = 0;  ///< error frames the controller reported
  std::uint64_t bus_off_events = 0;
  std::uint8_t tx_error_count = 0;  ///< last TEC / REC an error frame reported
  std::uint8_t rx_error_count = 0;
  /// Host stalls the power stage absorbed (held its time over) and reported, and their total
  /// and longest held time [ms] (the emulator only; 0 on CAN).
  std::uint64_t stalls_absorbed = 0;
  double stall_held_total_ms = 0.0;
  double stall_held_max_ms = 0.0;
};

/// Implementations: EmulatorDriver and CanDriver (drivers/). Open() runs at start-up
/// (may block, allocate and throw std::runtime_error with a clear message); every other call is
/// made by the real-time thread only and is noexcept, non-allocating and bounded in time.
class Driver {
 public:
  virtual ~Driver() = default;

  /// Connects to the power stage. Throws std::runtime_error naming what failed.
  virtual void Open() = 0;
  /// Power stage on / off. Disable() is the safe state: zero voltage, bridge off.
  virtual DriverStatus Enable() noexcept = 0;
  virtual DriverStatus Disable() noexcept = 0;
  /// Phase voltages to hold from now until the next Write [V], and the drive's mode.
  virtual DriverStatus Write(const core::PhaseArray& u_V, DriveModeCode mode) noexcept = 0;
  /// A sample. Lockstep: the reply to the last Write, waited for until deadline_ns
  /// (CLOCK_MONOTONIC). Real time: the next sample the power stage sent, in order and each
  /// once, waited for until deadline_ns; kNoNewSample when none came by then. The real-time
  /// loop runs on each sample as it arrives, so its period is the power stage's.
  virtual DriverStatus Read(Feedback& out, std::int64_t deadline_ns) noexcept = 0;
  virtual LinkHealth Health() const noexcept = 0;
  virtual std::string_view Name() const noexcept = 0;
};

}  // namespace bldc::drivers
