#include "bldc/rt/clock.hpp"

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

}  // namespace bldc::rt
