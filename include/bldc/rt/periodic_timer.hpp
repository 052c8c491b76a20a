#pragma once
/// Absolute-deadline periodic wake-ups for the control loop, with overruns counted and missed
/// slots skipped (never bursted).

#include <cstdint>

namespace bldc::rt {

/// What one WaitNext() did. All times CLOCK_MONOTONIC [ns].
struct WakeInfo {
  std::int64_t deadline_ns = 0;   ///< the grid slot this wake was for
  std::int64_t woke_ns = 0;       ///< when the thread was running again
  std::int64_t latency_ns = 0;    ///< woke_ns − deadline_ns (≥ 0 unless the clock misbehaves)
  std::int64_t missed_slots = 0;  ///< grid slots skipped before this one (0 unless an overrun)
};

/// The slot a cycle should wait for, given the slot it was due to wait for.
struct SlotPlan {
  std::int64_t deadline_ns = 0;   ///< slot to sleep until
  std::int64_t missed_slots = 0;  ///< slots skipped to get there
};

/// Pure grid arithmetic behind PeriodicTimer::WaitNext. When now_ns is later than deadline_ns
/// by at least one period (an overrun), the slots deadline_ns, deadline_ns + period, ... that
/// are not in the future are skipped and the plan is the first slot strictly after now_ns, so a
/// late cycle never causes a burst of back-to-back wake-ups. When it is late by less than a
/// period, the plan is deadline_ns itself (run at once, nothing missed). period_ns must be > 0.
SlotPlan PlanNextSlot(std::int64_t deadline_ns, std::int64_t now_ns,
                      std::int64_t period_ns) noexcept;

/// Sleeps to absolute CLOCK_MONOTONIC deadlines on the grid first_deadline + k·period, so the
/// period does not drift with the loop's own run time. Owned and called by one thread (the
/// real-time loop): noexcept, no allocation, no lock; the only system calls are
/// clock_gettime and clock_nanosleep.
class PeriodicTimer {
 public:
  /// period_ns > 0 [ns]; a non-positive period is a bug and aborts with file and line.
  explicit PeriodicTimer(std::int64_t period_ns) noexcept;

  /// Sets the grid: the first WaitNext() wakes at first_deadline_ns (CLOCK_MONOTONIC [ns]),
  /// e.g. MonotonicNowNs() + period. Resets the overrun and missed-slot counters.
  void Start(std::int64_t first_deadline_ns) noexcept;

  /// Sleeps (clock_nanosleep TIMER_ABSTIME, EINTR retried) until the next grid slot and returns
  /// what happened. A cycle that finds its deadline already passed by at least one period is an
  /// overrun: the missed slots are skipped (see PlanNextSlot) and counted, and it sleeps to the
  /// first future slot. Late by less than a period: returns at once. If Start() was never
  /// called, the grid starts one period from now.
  WakeInfo WaitNext() noexcept;

  /// Cycles that found their deadline passed by ≥ one period, since Start().
  std::int64_t overruns() const noexcept { return overruns_; }
  /// Grid slots skipped by those overruns, since Start().
  std::int64_t missed_slots() const noexcept { return missed_slots_; }
  /// The period [ns].
  std::int64_t period_ns() const noexcept { return period_ns_; }
  /// The slot the next WaitNext() is due for before any overrun skip, CLOCK_MONOTONIC [ns].
  std::int64_t next_deadline_ns() const noexcept { return next_deadline_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t next_deadline_ns_ = 0;
  std::int64_t overruns_ = 0;
  std::int64_t missed_slots_ = 0;
  bool started_ = false;
};

}  // namespace bldc::rt
