#pragma once
/// What every link keeps the same way, whatever its transport: the drive's enable state, the
/// LinkHealth counters, the bridge as the power stage reports it and the measured round trips.
/// EmulatorDriver and CanDriver own one each and fill in only what is their own.

#include <algorithm>
#include <cstdint>

#include "bldc/drivers/driver.hpp"

namespace bldc::drivers {

/// Link bookkeeping of one Driver. Coasted samples (LinkHealth::coasted_samples): a sample with
/// the bridge open while the drive enables it, once the bridge was seen closed since the last
/// Enable — the power stage coasted (a set-point late or refused as stale) or tripped.
///
/// Threading: the driver's real-time thread only. Every call is noexcept, allocation-free and
/// constant-time.
class LinkBookkeeping {
 public:
  /// A new connection: every counter zero, not connected, disabled, no round trip yet.
  void Reset() noexcept { *this = LinkBookkeeping{}; }
  void SetConnected(bool connected) noexcept { health_.connected = connected; }

  /// The drive enables the power stage: a bridge seen open from now on is a coast only once
  /// it has been seen closed again.
  void Enable() noexcept {
    enabled_ = true;
    bridge_seen_closed_ = false;
  }
  void Disable() noexcept { enabled_ = false; }
  bool enabled() const noexcept { return enabled_; }

  void CountCommandSent() noexcept { ++health_.commands_sent; }
  void CountTimeout() noexcept { ++health_.timeouts; }
  void CountProtocolError() noexcept { ++health_.protocol_errors; }

  /// One sample delivered to the drive, with the bridge it reports over its period.
  void CountSample(bool bridge_enabled) noexcept {
    ++health_.samples_received;
    if (bridge_enabled) {
      bridge_seen_closed_ = enabled_;
    } else if (enabled_ && bridge_seen_closed_) {
      ++health_.coasted_samples;
    }
  }

  /// One measured round trip, Write to the sample answering it [µs].
  void CountRoundTrip(double rtt_us) noexcept {
    health_.round_trip_last_us = rtt_us;
    health_.round_trip_max_us = std::max(health_.round_trip_max_us, rtt_us);
    ++round_trips_;
    round_trip_sum_us_ += rtt_us;
  }
  std::uint64_t round_trips() const noexcept { return round_trips_; }
  /// Sum of the round trips measured [µs].
  double round_trip_sum_us() const noexcept { return round_trip_sum_us_; }

  /// The counters with enabled and round_trip_mean_us (0 before the first round trip) filled
  /// in; the transport's own fields (E2E, bus, peer) are left 0 for the driver to fill.
  LinkHealth Health() const noexcept {
    LinkHealth h = health_;
    h.enabled = enabled_;
    h.round_trip_mean_us =
        round_trips_ > 0 ? round_trip_sum_us_ / static_cast<double>(round_trips_) : 0.0;
    return h;
  }

 private:
  LinkHealth health_{};
  bool enabled_ = false;
  bool bridge_seen_closed_ = false;
  std::uint64_t round_trips_ = 0;
  double round_trip_sum_us_ = 0.0;
};

}  // namespace bldc::drivers
