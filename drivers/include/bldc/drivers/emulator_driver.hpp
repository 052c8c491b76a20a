#pragma once
/// The Driver for the SUNDIALS emulator (bldc-plant) over a local SOCK_SEQPACKET socket.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "bldc/core/timing.hpp"
#include "bldc/drivers/driver.hpp"
#include "bldc/drivers/link_bookkeeping.hpp"
#include "bldc/transport/lockstep_ring.hpp"
#include "bldc/transport/unix_seqpacket.hpp"
#include "bldc/wire/emulator_protocol.hpp"

namespace bldc::drivers {

struct EmulatorDriverConfig {
  std::string socket_path = "/tmp/bldc-plant.sock";
  /// How long Open() keeps retrying the connection and then waits for the Hello [ns].
  std::int64_t connect_timeout_ns = 5'000'000'000;
  /// Must match the emulator's --timing (Open() checks it against the Hello).
  core::Timing timing = core::Timing::kLockstep;
  /// Lockstep: busy-poll this long for the answer before sleeping [ns]; 0 = sleep at once.
  /// With the drive and the emulator pinned to different CPUs (and bldc-plant --spin-us) it
  /// cuts the transport from ~90 to ~5 µs per period on a VM, where waking a sleeping CPU is
  /// slow; it burns a CPU. Never on a CPU shared with the emulator: it starves it (~400 µs).
  std::int64_t spin_ns = 0;
  /// Lockstep: take the shared-memory ring the emulator offers with its Hello (frames through
  /// shared memory and a futex instead of the socket; see transport::LockstepRing).
  bool use_ring = true;
};

/// Counters beyond LinkHealth (telemetry, tests).
struct EmulatorLinkStats {
  std::uint64_t send_drops = 0;    ///< Writes refused because the socket was full
  std::uint64_t samples_lost = 0;  ///< real time: Samples the emulator sent that never came
  std::uint64_t peer_faults = 0;   ///< samples with a kStatus* fault bit
  std::uint64_t round_trips = 0;   ///< Write → matching Sample round trips measured
  double round_trip_sum_us = 0.0;  ///< their sum [µs] (mean = sum / round_trips)
  /// The same minus the emulator's own time from receiving the command to sending the answer
  /// (SampleFrame::service_ns, mostly the integration): the transport alone [µs].
  double transport_last_us = 0.0;
  double transport_sum_us = 0.0;
  double transport_max_us = 0.0;
  wire::SampleFrame last_sample{};  ///< the newest valid Sample received (all fields)
};

/// Client side of the emulator link.
///
/// Lockstep (config.timing): Write sends Command n; Read waits until its deadline for the
/// Sample answering it (command_sequence == n) — any other answer is kProtocolError. Before the
/// first Write, Read returns the Sample the emulator sent on connect (t = 0 on a fresh plant).
/// Each Write must be followed by its Read; a second Read of the same answer is kNoNewSample.
/// When the Hello offers the shared-memory ring (transport::LockstepRing) and use_ring is set,
/// the first Write takes it (wire::kCommandViaRing) and every frame after it goes through the
/// ring; a Write then cannot see a closed emulator, the Read after it does (it looks at the
/// socket every 10 ms while it waits).
///
/// Real time (on the emulator's sample clock): Write sends without blocking (a full socket —
/// the emulator has not read ~10 commands — drops the command, counts it and returns
/// kTimeout); Read returns the next Sample in the order sent, waiting for it until deadline_ns,
/// or kNoNewSample when none came by then. Every Sample is returned, none twice, none out of
/// order (that is kProtocolError); a gap in the sequence (the emulator could not send) is
/// counted as lost (LinkHealth::frames_lost). When the Hello announced stall absorbing
/// (stall_absorb_ns > 0), a silence of the emulator from stall_absorb_ns to stall_limit_ns
/// since the newest sample arrived returns kPeerHolding instead: the drive defers its verdict
/// to the sample that ends the silence (Feedback::after_stall). Stalls reported so far are in
/// LinkHealth::stalls_absorbed and the held times.
///
/// Read fills out (measurement.u_applied_V: the voltage the emulator held over the period
/// ending at the sample, u_applied_valid = true) and returns kOk, or kPeerFault (out filled
/// too) when the Sample carries a fault bit; kTimeout when the deadline passes (lockstep);
/// kLinkLost once the emulator closed or reset the connection (every later call also returns
/// kLinkLost; reconnecting means a new Open()). Enable()/Disable() set the enable flag of the
/// next Command; in real time Disable() also sends a zero-voltage disabled Command at once.
///
/// Threading: Open() and Hello() at start-up; everything else from the one real-time thread.
/// All calls but Open() are noexcept and allocation-free.
class EmulatorDriver final : public Driver {
 public:
  explicit EmulatorDriver(EmulatorDriverConfig config);

  /// Connects (retrying until connect_timeout_ns), reads the Hello and checks that its timing
  /// matches config.timing. Throws std::runtime_error naming the path and what failed.
  void Open() override;
  DriverStatus Enable() noexcept override;
  DriverStatus Disable() noexcept override;
  DriverStatus Write(const core::PhaseArray& u_V, DriveModeCode mode) noexcept override;
  DriverStatus Read(Feedback& out, std::int64_t deadline_ns) noexcept override;
  LinkHealth Health() const noexcept override;
  std::string_view Name() const noexcept override { return "emulator"; }

  /// The emulator's Hello (true parameters, period, timing, noise) — valid after Open().
  const wire::HelloFrame& Hello() const noexcept { return hello_; }
  EmulatorLinkStats Stats() const noexcept;

  /// Asks the emulator to exit cleanly (a Command with the shutdown flag), waiting for room in
  /// the socket until deadline_ns (the receiver queues only ~10 messages, see
  /// unix_seqpacket.hpp). kOk once sent, kTimeout if there was no room in time.
  DriverStatus RequestShutdown(std::int64_t deadline_ns) noexcept;

 private:
  DriverStatus SendCommand(const wire::CommandFrame& command,
                           std::int64_t deadline_ns = 0) noexcept;
  DriverStatus ReadLockstep(Feedback& out, std::int64_t deadline_ns) noexcept;
  DriverStatus ReadNext(Feedback& out, std::int64_t deadline_ns) noexcept;
  /// Lockstep through the ring: waits for the Sample into rx_, looking at the socket for the
  /// emulator's EOF every LockstepRing::kPeerCheckNs.
  transport::SocketStatus ReceiveFromRing(std::size_t& n, std::int64_t deadline_ns,
                                          std::int64_t spin_until_ns) noexcept;
  DriverStatus Deliver(const wire::SampleFrame& s, Feedback& out) noexcept;
  void NoteRoundTrip(const wire::SampleFrame& s, std::int64_t received_ns) noexcept;
  DriverStatus LinkLost() noexcept;

  static constexpr std::size_t kPendingSlots = 16;  // outstanding Writes kept for round trips
  struct PendingWrite {
    std::uint64_t sequence = 0;
    std::int64_t sent_ns = 0;
  };

  EmulatorDriverConfig config_;
  transport::SeqpacketSocket socket_;
  transport::LockstepRing ring_;  // lockstep: the ring the Hello offered (closed: none)
  bool via_ring_ = false;         // the Command that took the ring was sent
  wire::HelloFrame hello_{};
  bool open_ = false;
  bool link_lost_ = false;
  DriveModeCode last_mode_ = DriveModeCode::kIdle;
  std::uint64_t next_sequence_ = 1;
  std::uint64_t last_written_sequence_ = 0;  // 0: the connect Sample is the expected answer
  bool answer_consumed_ = false;             // lockstep: the expected answer was returned
  bool have_sample_ = false;
  std::int64_t last_sample_ns_ = 0;  // when the newest sample was delivered (monotonic)
  double stall_held_total_ms_ = 0.0;
  double stall_held_max_ms_ = 0.0;
  std::uint64_t stalls_absorbed_ = 0;
  std::uint64_t last_returned_sample_ = 0;  // period index of the last Sample returned
  std::uint64_t last_timed_command_ = 0;    // newest command whose round trip was taken
  std::array<PendingWrite, kPendingSlots> pending_{};
  std::array<std::byte, wire::kMaxFrameBytes + 1> rx_{};
  wire::CommandBuffer tx_{};
  LinkBookkeeping link_;
  EmulatorLinkStats stats_{};  // round_trips and round_trip_sum_us are link_'s
};

}  // namespace bldc::drivers
