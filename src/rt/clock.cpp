#include "bldc/rt/clock.hpp"

#include <cerrno>
#include <ctime>

namespace bldc::rt {
namespace {

std::int64_t ReadNs(clockid_t clock) noexcept {
  timespec ts{};
  // Cannot fail for CLOCK_MONOTONIC / CLOCK_REALTIME with a valid pointer.
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + static_cast<std::int64_t>(ts.tv_nsec);
}

}  // namespace

std::int64_t MonotonicNowNs() noexcept { return ReadNs(CLOCK_MONOTONIC); }

std::int64_t RealtimeNowUs() noexcept { return ReadNs(CLOCK_REALTIME) / kNsPerUs; }

void SleepUntilNs(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  // clock_nanosleep returns the error number instead of setting errno.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace bldc::rt
