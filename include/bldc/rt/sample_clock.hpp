#pragma once
/// The power stage's sample clock as the drive sees it, for a real-time loop that runs on each
/// sample as it arrives (the drive's period is then the stage's, locked by construction): each
/// sample's time on the stage's clock against the moment the drive started on it (this host's
/// CLOCK_MONOTONIC). Their difference is a constant offset — transport and the two clocks'
/// origins — plus how late this cycle is. The offset is the floor of that difference, the
/// smallest over the previous block of samples (over the current one until a block is full),
/// so a drift between the two clocks (ppm on hardware) is followed within two blocks. A
/// sample's lateness, the loop's phase error, is its difference above the floor. When
/// kSlipSamples samples in a row are a period or more late, the stage's clock slipped (an
/// emulator that overslept a period steps no time for it): the floor moves up to their
/// smallest offset and follows the smallest offset down again from there, as at the start, so
/// a backlog the loop works off is not taken for a slip.
///
/// Owned and called by the real-time thread only: noexcept, no allocation.

#include <cstdint>

namespace bldc::rt {

class SampleClock {
 public:
  /// Samples per block over which the floor is taken: 10 ms at 10 kHz, so that a slip of the
  /// stage's clock (an emulator that overslept a period) is followed within 20 ms.
  static constexpr std::int64_t kDefaultBlockSamples = 100;
  /// Consecutive samples a period or more late that make a slip of the stage's clock.
  static constexpr std::int64_t kSlipSamples = 8;

  /// period_ns > 0 and block_samples > 0, else a defect (aborts with file and line).
  explicit SampleClock(std::int64_t period_ns,
                       std::int64_t block_samples = kDefaultBlockSamples) noexcept;

  /// One sample: its time on the stage's clock and when this cycle started on it [ns]. rebase:
  /// the stage's clock moved against ours just before it (the emulator held its time over a
  /// stall), so the floor is taken afresh from this sample on. Returns its lateness [ns], ≥ 0.
  std::int64_t Observe(std::int64_t stage_ns, std::int64_t cycle_ns, bool rebase) noexcept;

  /// When the next sample is due on this host's clock (the newest one's stage time plus one
  /// period, at the floor) [ns]; 0 before the first sample.
  std::int64_t NextDue_ns() const noexcept;
  /// Whole periods the newest sample was late by.
  std::int64_t late_periods() const noexcept { return late_periods_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  /// The floor taken afresh at offset_ns, followed down as at the start.
  void StartFloor(std::int64_t offset_ns) noexcept;

  std::int64_t period_ns_;
  std::int64_t block_samples_;
  bool have_floor_ = false;
  std::int64_t floor_ns_ = 0;      // the offset's floor in use
  std::int64_t block_min_ns_ = 0;  // the smallest offset of the current block
  std::int64_t block_count_ = 0;   // samples in the current block
  bool full_block_seen_ = false;   // floor_ns_ is a whole block's minimum
  std::int64_t newest_stage_ns_ = 0;
  std::int64_t late_periods_ = 0;
  std::int64_t slip_count_ = 0;   // consecutive samples a period or more late
  std::int64_t slip_min_ns_ = 0;  // their smallest offset
};

/// The cadence of a real-time loop that runs on the stage's samples: it waits for the next one
/// until one and a half periods after it took the last, and runs a cycle without a sample when none
/// came by then (one per period of silence, never a burst of them). Each cycle gets its
/// lateness — the phase error to the sample clock, or how late the loop woke for its deadline —
/// and the periods the loop itself fell further behind by, which is what the drive's overrun
/// check counts: a sample that was already waiting when the loop asked for it and is later than
/// the one before by a period or more, or a silent cycle that woke a period or more late. A
/// sample the stage sent late, while the loop waited for it, is no overrun of the loop's.
class SampleCadence {
 public:
  struct Cycle {
    std::int64_t late_ns = 0;       ///< after the sample was due, or after the deadline
    std::int64_t missed_slots = 0;  ///< periods fallen further behind at this cycle
  };

  /// The first wait ends one and a half periods after start_ns.
  SampleCadence(std::int64_t period_ns, std::int64_t start_ns) noexcept;

  /// Until when the next wait for a sample lasts (CLOCK_MONOTONIC [ns]).
  std::int64_t deadline_ns() const noexcept { return deadline_ns_; }
  /// A sample came: its stage time, when the cycle started on it, SampleClock's rebase, and
  /// whether it was already waiting when the loop asked for it.
  Cycle OnSample(std::int64_t stage_ns, std::int64_t cycle_ns, bool rebase,
                 bool waiting_at_read) noexcept;
  /// None came by the deadline; the cycle started at now_ns.
  Cycle OnSilence(std::int64_t now_ns) noexcept;

  /// Cycles with missed_slots > 0, and the sum of those slots, since construction.
  std::int64_t late_cycles() const noexcept { return late_cycles_; }
  std::int64_t missed_slots() const noexcept { return missed_slots_; }

 private:
  Cycle Count(Cycle c) noexcept;

  SampleClock clock_;
  std::int64_t period_ns_;
  std::int64_t deadline_ns_;
  std::int64_t behind_periods_ = 0;  // whole periods the newest sample was late by
  std::int64_t late_cycles_ = 0;
  std::int64_t missed_slots_ = 0;
};

}  // namespace bldc::rt
