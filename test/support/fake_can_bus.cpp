#include "fake_can_bus.hpp"

namespace bldc::test {

FakeCanLink::FakeCanLink() noexcept {
  a_.link_ = this;
  a_.peer_ = &b_;
  b_.link_ = this;
  b_.peer_ = &a_;
}

void FakeCanBus::SetState(transport::CanBusState s) noexcept {
  if (s == transport::CanBusState::kBusOff && state_ != transport::CanBusState::kBusOff)
    ++counters_.bus_off_events;
  if (s != transport::CanBusState::kBusOff && state_ == transport::CanBusState::kBusOff)
    ++counters_.restarts;
  state_ = s;
}

bool FakeCanBus::Push(const wire::CanFrame& f, std::int64_t ready_ns) noexcept {
  if (rx_count_ == kQueueFrames) return false;
  rx_queue_[(rx_head_ + rx_count_) % kQueueFrames] = f;
  rx_ready_ns_[(rx_head_ + rx_count_) % kQueueFrames] = ready_ns;
  ++rx_count_;
  return true;
}

transport::CanStatus FakeCanBus::Send(const wire::CanFrame& frame,
                                      std::int64_t /*deadline_ns*/) noexcept {
  if (state_ == transport::CanBusState::kBusOff) return transport::CanStatus::kBusOff;
  if (!wire::IsValidFdLength(frame.len) || (!frame.fd && frame.len > wire::kCanClassicMaxBytes)) {
    return transport::CanStatus::kInvalidFrame;
  }
  ++counters_.tx_frames;
  if (faults_.drop_next > 0) {
    --faults_.drop_next;
    return transport::CanStatus::kOk;  // lost on the wire: the sender cannot tell
  }
  wire::CanFrame f = frame;
  // Stamped at the send time; a delayed frame becomes receivable delay_ns later, so the
  // receiver sees an old stamp (the model of a frame that sat in a queue).
  f.rx_timestamp_ns = link_->Now();
  if (faults_.corrupt_next > 0) {
    --faults_.corrupt_next;
    if (faults_.corrupt_byte < f.len) f.data[faults_.corrupt_byte] ^= faults_.corrupt_mask;
  }
  int copies = 1;
  if (faults_.duplicate_next > 0) {
    --faults_.duplicate_next;
    copies = 2;
  }
  for (int k = 0; k < copies; ++k) {
    if (!peer_->Push(f, link_->Now() + faults_.delay_ns)) {
      ++counters_.tx_timeouts;
      return transport::CanStatus::kTimeout;
    }
  }
  if (peer_->on_queued_ != nullptr) peer_->on_queued_(peer_->on_queued_ctx_);
  return transport::CanStatus::kOk;
}

transport::CanStatus FakeCanBus::Receive(wire::CanFrame& out,
                                         std::int64_t /*deadline_ns*/) noexcept {
  if (state_ == transport::CanBusState::kBusOff) return transport::CanStatus::kBusOff;
  if (rx_count_ == 0 || rx_ready_ns_[rx_head_] > link_->Now()) {
    ++counters_.rx_timeouts;
    return transport::CanStatus::kTimeout;
  }
  out = rx_queue_[rx_head_];
  rx_head_ = (rx_head_ + 1) % kQueueFrames;
  --rx_count_;
  ++counters_.rx_frames;
  return transport::CanStatus::kOk;
}

}  // namespace bldc::test
