#pragma once
/// In-memory CAN bus, the test double of transport::CanBus: a FakeCanLink owns two endpoints
/// wired to each other (what one sends the other receives), with fault injection on each
/// direction. Fixed-size queues: no allocation after construction. Time is a manual clock
/// (SetNow) so tests are deterministic.

#include <array>
#include <cstddef>
#include <cstdint>

#include "bldc/transport/can_bus.hpp"

namespace bldc::test {

/// Faults applied to frames an endpoint sends (each "next" count is used up frame by frame).
struct CanFaultPlan {
  std::uint32_t drop_next = 0;       ///< lose the next n frames
  std::uint32_t duplicate_next = 0;  ///< deliver each of the next n frames twice
  std::uint32_t corrupt_next = 0;    ///< flip bits of the next n frames
  std::uint8_t corrupt_byte = 0;     ///< which payload byte to flip
  std::uint8_t corrupt_mask = 0x01;  ///< bits to flip
  std::int64_t delay_ns = 0;         ///< frames become receivable this long after being sent
};

class FakeCanLink;

class FakeCanBus final : public transport::CanBus {
 public:
  transport::CanStatus Send(const wire::CanFrame& frame,
                            std::int64_t deadline_ns) noexcept override;
  /// Never waits: kTimeout when no frame is receivable at the link's current time.
  transport::CanStatus Receive(wire::CanFrame& out, std::int64_t deadline_ns) noexcept override;
  transport::CanBusState State() const noexcept override { return state_; }
  transport::CanBusCounters Counters() const noexcept override { return counters_; }

  /// Faults for frames this endpoint sends from now on.
  CanFaultPlan& Faults() noexcept { return faults_; }
  /// Forces the controller state (kBusOff makes Send and Receive return kBusOff).
  void SetState(transport::CanBusState s) noexcept;
  /// Calls fn(ctx) after the peer's Send queued frames here (nullptr: none): a node that
  /// answers at once, such as a virtual inverter, in a single-threaded test. fn may Receive
  /// and Send on this endpoint.
  void SetOnFrameQueued(void (*fn)(void*), void* ctx) noexcept {
    on_queued_ = fn;
    on_queued_ctx_ = ctx;
  }

 private:
  friend class FakeCanLink;
  static constexpr std::size_t kQueueFrames = 64;
  bool Push(const wire::CanFrame& f, std::int64_t ready_ns) noexcept;

  FakeCanLink* link_ = nullptr;
  FakeCanBus* peer_ = nullptr;
  std::array<wire::CanFrame, kQueueFrames> rx_queue_{};
  std::array<std::int64_t, kQueueFrames> rx_ready_ns_{};
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  CanFaultPlan faults_{};
  void (*on_queued_)(void*) = nullptr;
  void* on_queued_ctx_ = nullptr;
  transport::CanBusState state_ = transport::CanBusState::kErrorActive;
  transport::CanBusCounters counters_{};
};

class FakeCanLink {
 public:
  FakeCanLink() noexcept;
  FakeCanLink(const FakeCanLink&) = delete;
  FakeCanLink& operator=(const FakeCanLink&) = delete;

  FakeCanBus& A() noexcept { return a_; }
  FakeCanBus& B() noexcept { return b_; }
  /// The link's clock [ns]: sent frames are stamped with it (rx_timestamp_ns).
  void SetNow(std::int64_t now_ns) noexcept { now_ns_ = now_ns; }
  std::int64_t Now() const noexcept { return now_ns_; }

 private:
  FakeCanBus a_;
  FakeCanBus b_;
  std::int64_t now_ns_ = 0;
};

}  // namespace bldc::test
