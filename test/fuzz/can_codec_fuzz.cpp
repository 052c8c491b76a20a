// Fuzz target: the CAN FD inverter codec (bldc/wire/can_inverter_protocol.hpp). The first byte
// picks one of three parts:
//   0  a raw frame, decoded as every message type: a frame that decodes re-encodes to the very
//      same bytes, and decoded values are finite and in their field's range;
//   1  values from the input, encoded and decoded: whatever Encode accepts decodes to within
//      half a quantum of what was encoded;
//   2  a sequence of frames (some corrupted, misaddressed or late) through DecodeChecked and
//      one E2eReceiver: only fresh, intact frames whose counter moved by 1..max_delta are
//      usable, out changes only then, and the counters add up.
// A frame's CRC is right by construction when the input asks for it (flag bit), so the fuzzer
// reaches the field checks behind the E2E check without having to guess CRCs.

#include <array>
#include <cmath>
#include <cstdint>

#include "bldc/wire/can_inverter_protocol.hpp"
#include "fuzz_support.hpp"

namespace bldc::wire {
namespace {

using fuzz::ByteReader;

constexpr double kTwoPi = 6.283185307179586;
// A plausible CLOCK_REALTIME [ns] (2024); timestamps come from the kernel, never the wire.
constexpr std::int64_t kBaseNowNs = 1'700'000'000'000'000'000;

InverterMessage MessageOfId(std::uint32_t id) {
  switch (id & 0x780u) {
    case kFaultBaseId:
      return InverterMessage::kFault;
    case kCommandBaseId:
      return InverterMessage::kCommand;
    case kFeedbackBaseId:
      return InverterMessage::kFeedback;
    default:
      return InverterMessage::kHeartbeat;
  }
}

/// Sets bytes 0–1 to the CRC a sender of frame f's message type for node_id would compute.
void Seal(CanFrame& f, std::uint8_t node_id) {
  if (f.len < 2 || f.len > kCanFdMaxBytes) return;
  const std::uint16_t crc = E2eCrc16(E2eDataId(MessageOfId(f.id), node_id & kInverterMaxNodeId),
                                     f.data.data() + 2, static_cast<std::size_t>(f.len) - 2);
  f.data[0] = static_cast<std::uint8_t>(crc & 0xFFu);
  f.data[1] = static_cast<std::uint8_t>(crc >> 8);
}

bool SameWire(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.fd != b.fd || a.len != b.len) return false;
  for (std::size_t k = 0; k < a.len; ++k) {
    if (a.data[k] != b.data[k]) return false;
  }
  return true;
}

bool WithinI16(double v, double scale) {
  return std::isfinite(v) && std::abs(v) <= 32768.0 * scale;
}

template <typename Message>
void DecodeReencode(const CanFrame& f, std::uint8_t node_id) {
  Message m{};
  const CanCodecStatus s = Decode(f, node_id, m);
  if (node_id > kInverterMaxNodeId) BLDC_FUZZ_CHECK(s == CanCodecStatus::kBadNodeId);
  if (s != CanCodecStatus::kOk) return;
  BLDC_FUZZ_CHECK(f.fd && !f.extended && !f.error_frame);
  CanFrame again{};
  BLDC_FUZZ_CHECK(Encode(m, node_id, again) == CanCodecStatus::kOk);
  BLDC_FUZZ_CHECK(SameWire(f, again));
}

void RawFrame(ByteReader& in) {
  const auto node_id = static_cast<std::uint8_t>(in.Take<std::uint8_t>() & 0x1Fu);
  const auto flags = in.Take<std::uint8_t>();
  CanFrame f{};
  f.id = in.Take<std::uint16_t>() & 0x7FFu;
  f.extended = (flags & 1u) != 0;
  f.fd = (flags & 2u) == 0;  // mostly FD frames: the only kind that decodes
  f.brs = (flags & 4u) != 0;
  f.error_frame = (flags & 8u) != 0;
  f.len = in.Take<std::uint8_t>();
  in.TakeBytes(f.data.data(), f.data.size());
  if ((flags & 0x10u) == 0) Seal(f, node_id);

  DecodeReencode<InverterCommand>(f, node_id);
  DecodeReencode<InverterHeartbeat>(f, node_id);
  DecodeReencode<InverterFault>(f, node_id);

  InverterFeedback fb{};
  if (Decode(f, node_id, fb) == CanCodecStatus::kOk) {
    for (std::size_t k = 0; k < 3; ++k) {
      BLDC_FUZZ_CHECK(WithinI16(fb.i_A[k], kCurrentScale_A));
      BLDC_FUZZ_CHECK(WithinI16(fb.u_V[k], kVoltScale_V));
    }
    BLDC_FUZZ_CHECK(fb.theta_rad >= 0.0 && fb.theta_rad < kTwoPi);
    BLDC_FUZZ_CHECK(std::isfinite(fb.omega_rad_s));
    BLDC_FUZZ_CHECK(fb.bus_V >= 0.0 && fb.bus_V <= 655.35 + 1e-9);
    CanFrame again{};
    BLDC_FUZZ_CHECK(Encode(fb, node_id, again) == CanCodecStatus::kOk);
    BLDC_FUZZ_CHECK(SameWire(f, again));
  }
}

/// |a − b| ≤ half a quantum (plus rounding of the scaled value).
bool Near(double a, double b, double scale) {
  return std::abs(a - b) <= 0.5 * scale * (1.0 + 1e-9) + 1e-12 * std::abs(a);
}

void EncodeDecode(ByteReader& in) {
  const auto type = static_cast<std::uint8_t>(in.Take<std::uint8_t>() & 3u);
  const auto node_id = static_cast<std::uint8_t>(in.Take<std::uint8_t>() & 0x1Fu);
  const auto counter = in.Take<std::uint8_t>();
  CanFrame f{};
  if (type == 0) {
    InverterCommand c{};
    c.alive_counter = counter;
    const auto bits = in.Take<std::uint8_t>();
    c.enable = (bits & 1u) != 0;
    c.sync_request = (bits & 2u) != 0;
    c.mode = static_cast<DriveModeCode>((bits >> 2) & 7u);  // 4..7 must be refused
    for (double& u : c.u_V) u = in.Take<double>();
    const CanCodecStatus s = Encode(c, node_id, f);
    if (node_id > kInverterMaxNodeId) BLDC_FUZZ_CHECK(s == CanCodecStatus::kBadNodeId);
    if (s != CanCodecStatus::kOk) return;
    BLDC_FUZZ_CHECK(static_cast<std::uint8_t>(c.mode) <= 3);
    InverterCommand d{};
    BLDC_FUZZ_CHECK(Decode(f, node_id, d) == CanCodecStatus::kOk);
    BLDC_FUZZ_CHECK(d.alive_counter == c.alive_counter && d.enable == c.enable &&
                    d.sync_request == c.sync_request && d.mode == c.mode);
    for (std::size_t k = 0; k < 3; ++k) BLDC_FUZZ_CHECK(Near(d.u_V[k], c.u_V[k], kVoltScale_V));
  } else if (type == 1) {
    InverterFeedback m{};
    m.alive_counter = counter;
    m.bridge_enabled = (in.Take<std::uint8_t>() & 1u) != 0;
    for (double& i : m.i_A) i = in.Take<double>();
    m.theta_rad = in.Take<double>();
    m.omega_rad_s = in.Take<double>();
    m.bus_V = in.Take<double>();
    for (double& u : m.u_V) u = in.Take<double>();
    m.status = in.Take<std::uint32_t>();
    m.sample_time_us = in.Take<std::uint32_t>();
    const CanCodecStatus s = Encode(m, node_id, f);
    if (node_id > kInverterMaxNodeId) BLDC_FUZZ_CHECK(s == CanCodecStatus::kBadNodeId);
    if (s != CanCodecStatus::kOk) return;
    InverterFeedback d{};
    BLDC_FUZZ_CHECK(Decode(f, node_id, d) == CanCodecStatus::kOk);
    BLDC_FUZZ_CHECK(d.alive_counter == m.alive_counter && d.bridge_enabled == m.bridge_enabled &&
                    d.status == m.status && d.sample_time_us == m.sample_time_us);
    for (std::size_t k = 0; k < 3; ++k) {
      BLDC_FUZZ_CHECK(Near(d.i_A[k], m.i_A[k], kCurrentScale_A));
      BLDC_FUZZ_CHECK(Near(d.u_V[k], m.u_V[k], kVoltScale_V));
    }
    BLDC_FUZZ_CHECK(Near(d.omega_rad_s, m.omega_rad_s, kOmegaScale_rad_s));
    BLDC_FUZZ_CHECK(Near(d.bus_V, m.bus_V, kVoltScale_V));
    // The angle wraps: compare on the circle.
    const double err = std::remainder(d.theta_rad - m.theta_rad, kTwoPi);
    BLDC_FUZZ_CHECK(std::abs(err) <= 0.5 * kThetaScale_rad + 1e-15 * std::abs(m.theta_rad) + 1e-12);
  } else if (type == 2) {
    InverterHeartbeat m{};
    m.alive_counter = counter;
    m.state = in.Take<std::uint8_t>();
    m.uptime_ms = in.Take<std::uint32_t>();
    if (Encode(m, node_id, f) != CanCodecStatus::kOk) {
      BLDC_FUZZ_CHECK(node_id > kInverterMaxNodeId);
      return;
    }
    InverterHeartbeat d{};
    BLDC_FUZZ_CHECK(Decode(f, node_id, d) == CanCodecStatus::kOk);
    BLDC_FUZZ_CHECK(d.alive_counter == m.alive_counter && d.state == m.state &&
                    d.uptime_ms == m.uptime_ms);
  } else {
    InverterFault m{};
    m.alive_counter = counter;
    m.fault_bits = in.Take<std::uint32_t>();
    if (Encode(m, node_id, f) != CanCodecStatus::kOk) {
      BLDC_FUZZ_CHECK(node_id > kInverterMaxNodeId);
      return;
    }
    InverterFault d{};
    BLDC_FUZZ_CHECK(Decode(f, node_id, d) == CanCodecStatus::kOk);
    BLDC_FUZZ_CHECK(d.alive_counter == m.alive_counter && d.fault_bits == m.fault_bits);
  }
  // A frame for one node never decodes for another.
  const auto other = static_cast<std::uint8_t>((node_id + 1) & kInverterMaxNodeId);
  InverterFault ff{};
  InverterHeartbeat hb{};
  if (type != 3) BLDC_FUZZ_CHECK(Decode(f, node_id, ff) != CanCodecStatus::kOk);
  BLDC_FUZZ_CHECK(type == 2 || Decode(f, node_id, hb) != CanCodecStatus::kOk);
  BLDC_FUZZ_CHECK(Decode(f, other, hb) != CanCodecStatus::kOk);
}

void E2eSequence(ByteReader& in) {
  const auto node_id = static_cast<std::uint8_t>(in.Take<std::uint8_t>() & 0x1Fu);
  const auto max_delta = in.Take<std::uint8_t>();
  const std::int64_t max_age_ns = in.Take<std::uint32_t>();
  E2eReceiver rx(max_delta, max_age_ns);
  InverterFeedback untouched{};
  untouched.alive_counter = 0xA5;
  untouched.status = 0xDEADBEEF;
  std::uint64_t checks = 0;
  std::uint64_t lost = 0;
  bool have_ref = false;
  std::uint8_t ref = 0;  // the counter the receiver compares the next frame with
  std::int64_t now_ns = kBaseNowNs;
  while (!in.Empty()) {
    const auto counter = in.Take<std::uint8_t>();
    const auto how = in.Take<std::uint8_t>();
    const auto age_ns = static_cast<std::int64_t>(in.Take<std::uint16_t>()) * 1000;
    now_ns += static_cast<std::int64_t>(in.Take<std::uint16_t>()) * 1000;
    InverterFeedback m{};
    m.alive_counter = counter;
    m.sample_time_us = static_cast<std::uint32_t>(checks);
    CanFrame f{};
    const auto tx_node = static_cast<std::uint8_t>(
        (how & 0x40u) != 0 ? (node_id + 1) & kInverterMaxNodeId : node_id & kInverterMaxNodeId);
    BLDC_FUZZ_CHECK(Encode(m, tx_node, f) == CanCodecStatus::kOk);
    if ((how & 0x80u) != 0) f.data[how & 31u] ^= static_cast<std::uint8_t>(1u | (how >> 5));
    if ((how & 0x20u) != 0 && (how & 0x80u) == 0) f.len = 24;  // truncated
    f.rx_timestamp_ns = now_ns - age_ns;

    InverterFeedback out = untouched;
    const E2eStatus s = DecodeChecked(f, node_id, rx, now_ns, out);
    if (node_id > kInverterMaxNodeId) {
      BLDC_FUZZ_CHECK(s == E2eStatus::kBadNodeId);
      continue;
    }
    ++checks;
    InverterFeedback plain{};
    const CanCodecStatus d = Decode(f, node_id, plain);
    if (IsUsable(s)) {
      BLDC_FUZZ_CHECK(d == CanCodecStatus::kOk);
      BLDC_FUZZ_CHECK(age_ns <= max_age_ns);
      BLDC_FUZZ_CHECK(out.alive_counter == counter && out.sample_time_us == m.sample_time_us);
      if (have_ref) {
        const auto delta = static_cast<std::uint8_t>(counter - ref);
        BLDC_FUZZ_CHECK(delta >= 1 && delta <= max_delta);
        BLDC_FUZZ_CHECK((s == E2eStatus::kOk) == (delta == 1));
        lost += static_cast<std::uint64_t>(delta - 1);
      } else {
        BLDC_FUZZ_CHECK(s == E2eStatus::kOk);
      }
    } else {
      BLDC_FUZZ_CHECK(out.alive_counter == untouched.alive_counter &&
                      out.status == untouched.status);
      if (d == CanCodecStatus::kOk && age_ns <= max_age_ns) {
        // Intact and fresh, yet refused: only a counter that did not move right.
        BLDC_FUZZ_CHECK(have_ref);
        const auto delta = static_cast<std::uint8_t>(counter - ref);
        BLDC_FUZZ_CHECK((s == E2eStatus::kRepeated && delta == 0) ||
                        (s == E2eStatus::kWrongSequence && delta > max_delta));
      }
    }
    if (IsUsable(s) || s == E2eStatus::kWrongSequence) {
      have_ref = true;
      ref = counter;
    }
  }
  const E2eCounters& c = rx.Counters();
  BLDC_FUZZ_CHECK(c.ok + c.repeated + c.wrong_sequence + c.crc_errors + c.wrong_data_id + c.stale ==
                  checks);
  BLDC_FUZZ_CHECK(c.lost_frames == lost);
}

}  // namespace
}  // namespace bldc::wire

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  bldc::fuzz::ByteReader in(data, size);
  switch (in.Take<std::uint8_t>() % 3) {
    case 0:
      bldc::wire::RawFrame(in);
      break;
    case 1:
      bldc::wire::EncodeDecode(in);
      break;
    default:
      bldc::wire::E2eSequence(in);
      break;
  }
  return 0;
}
