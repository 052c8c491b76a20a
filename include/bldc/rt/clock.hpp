#pragma once
/// Clock reads for the real-time loop (deadlines, latencies) and for message time stamps.

#include <cstdint>

namespace bldc::rt {

inline constexpr std::int64_t kNsPerUs = 1'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;

/// CLOCK_MONOTONIC now [ns]: the time base of PeriodicTimer deadlines, wake latencies and
/// sample times. Any thread, real-time safe (vDSO read, no system call), never fails.
std::int64_t MonotonicNowNs() noexcept;

/// CLOCK_REALTIME now [µs since the Unix epoch], the LCM `utime` convention for the time a
/// message was published. Any thread, real-time safe, never fails. Jumps when the wall clock is
/// set: never use it for intervals or deadlines.
std::int64_t RealtimeNowUs() noexcept;

/// Sleeps until the absolute CLOCK_MONOTONIC deadline [ns] (clock_nanosleep TIMER_ABSTIME,
/// EINTR retried: a signal cannot stretch it); returns at once for a past deadline.
void SleepUntilNs(std::int64_t deadline_ns) noexcept;

}  // namespace bldc::rt
