#include "bldc/wire/can_inverter_protocol.hpp"

#include <cmath>

namespace bldc::wire {
namespace {

void PutU16(CanFrame& f, std::size_t at, std::uint16_t v) noexcept {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFFu);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void PutU32(CanFrame& f, std::size_t at, std::uint32_t v) noexcept {
  for (std::size_t k = 0; k < 4; ++k) f.data[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}
std::uint16_t GetU16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
std::uint32_t GetU32(const CanFrame& f, std::size_t at) noexcept {
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(f.data[at + k]) << (8 * k);
  return v;
}
std::int16_t GetI16(const CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::int16_t>(GetU16(f, at));
}

/// Rounds value / scale to an integer in [lo, hi]; false when non-finite or outside.
bool Quantize(double value, double scale, double lo, double hi, std::int64_t& out) noexcept {
  if (!std::isfinite(value)) return false;
  const double q = std::round(value / scale);
  if (q < lo || q > hi) return false;
  out = static_cast<std::int64_t>(q);
  return true;
}
bool QuantizeI16(double value, double scale, std::uint16_t& out) noexcept {
  std::int64_t q = 0;
  if (!Quantize(value, scale, -32768.0, 32767.0, q)) return false;
  out = static_cast<std::uint16_t>(static_cast<std::int16_t>(q));
  return true;
}

void Begin(CanFrame& f, std::uint32_t id, std::uint8_t len, std::uint8_t counter) noexcept {
  f.id = id;
  f.extended = false;
  f.fd = true;
  f.brs = true;
  f.error_frame = false;
  f.len = len;
  f.data.fill(0);
  f.data[2] = counter;
}

void Seal(CanFrame& f, std::uint16_t data_id) noexcept {
  PutU16(f, 0, E2eCrc16(data_id, f.data.data() + 2, static_cast<std::size_t>(f.len) - 2));
}

CanCodecStatus Check(const CanFrame& f, InverterMessage m, std::uint8_t node_id,
                     std::uint8_t len) noexcept {
  if (node_id > kInverterMaxNodeId) return CanCodecStatus::kBadNodeId;
  if (f.error_frame || f.extended || !f.fd || f.id != InverterCanId(m, node_id)) {
    return CanCodecStatus::kWrongId;
  }
  if (f.len != len) return CanCodecStatus::kBadLength;
  const std::uint16_t crc =
      E2eCrc16(E2eDataId(m, node_id), f.data.data() + 2, static_cast<std::size_t>(len) - 2);
  if (crc != GetU16(f, 0)) return CanCodecStatus::kCrcError;
  return CanCodecStatus::kOk;
}

}  // namespace

const char* ToString(CanCodecStatus s) noexcept {
  switch (s) {
    case CanCodecStatus::kOk:
      return "ok";
    case CanCodecStatus::kBadNodeId:
      return "bad node id";
    case CanCodecStatus::kOutOfRange:
      return "value out of range";
    case CanCodecStatus::kWrongId:
      return "wrong CAN id";
    case CanCodecStatus::kBadLength:
      return "bad length";
    case CanCodecStatus::kCrcError:
      return "CRC error";
    case CanCodecStatus::kBadField:
      return "bad field";
  }
  return "unknown";
}

const char* ToString(E2eStatus s) noexcept {
  switch (s) {
    case E2eStatus::kOk:
      return "ok";
    case E2eStatus::kOkSomeLost:
      return "ok, frames lost";
    case E2eStatus::kRepeated:
      return "repeated";
    case E2eStatus::kWrongSequence:
      return "wrong sequence";
    case E2eStatus::kCrcError:
      return "CRC error";
    case E2eStatus::kWrongDataId:
      return "wrong data id";
    case E2eStatus::kStale:
      return "stale";
    case E2eStatus::kBadNodeId:
      return "bad node id";
  }
  return "unknown";
}

std::uint32_t InverterCanId(InverterMessage m, std::uint8_t node_id) noexcept {
  if (node_id > kInverterMaxNodeId) return 0;
  switch (m) {
    case InverterMessage::kFault:
      return kFaultBaseId + node_id;
    case InverterMessage::kCommand:
      return kCommandBaseId + node_id;
    case InverterMessage::kFeedback:
      return kFeedbackBaseId + node_id;
    case InverterMessage::kHeartbeat:
      return kHeartbeatBaseId + node_id;
  }
  return 0;
}

std::uint16_t E2eDataId(InverterMessage m, std::uint8_t node_id) noexcept {
  return static_cast<std::uint16_t>(kE2eDataIdPrefix | InverterCanId(m, node_id));
}

std::uint16_t E2eCrc16(std::uint16_t data_id, const std::uint8_t* bytes, std::size_t n) noexcept {
  return bldc_inv_crc16(data_id, bytes, static_cast<std::uint32_t>(n));
}

CanCodecStatus Encode(const InverterCommand& m, std::uint8_t node_id, CanFrame& out) noexcept {
  if (node_id > kInverterMaxNodeId) return CanCodecStatus::kBadNodeId;
  std::array<std::uint16_t, 3> u{};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!QuantizeI16(m.u_V[k], kVoltScale_V, u[k])) return CanCodecStatus::kOutOfRange;
  }
  if (static_cast<std::uint8_t>(m.mode) > 3) return CanCodecStatus::kOutOfRange;
  Begin(out, InverterCanId(InverterMessage::kCommand, node_id), kCommandFrameBytesCan,
        m.alive_counter);
  out.data[3] = static_cast<std::uint8_t>((m.enable ? kInverterEnable : 0u) |
                                          (m.sync_request ? kInverterSyncRequest : 0u));
  out.data[4] = static_cast<std::uint8_t>(m.mode);
  for (std::size_t k = 0; k < 3; ++k) PutU16(out, 6 + 2 * k, u[k]);
  PutU32(out, 12, m.basis_time_us);
  Seal(out, E2eDataId(InverterMessage::kCommand, node_id));
  return CanCodecStatus::kOk;
}

CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterCommand& out) noexcept {
  const CanCodecStatus s = Check(f, InverterMessage::kCommand, node_id, kCommandFrameBytesCan);
  if (s != CanCodecStatus::kOk) return s;
  if ((f.data[3] & ~(kInverterEnable | kInverterSyncRequest)) != 0 || f.data[4] > 3 ||
      f.data[5] != 0) {
    return CanCodecStatus::kBadField;
  }
  out.alive_counter = f.data[2];
  out.enable = (f.data[3] & kInverterEnable) != 0;
  out.sync_request = (f.data[3] & kInverterSyncRequest) != 0;
  out.mode = static_cast<DriveModeCode>(f.data[4]);
  for (std::size_t k = 0; k < 3; ++k) out.u_V[k] = GetI16(f, 6 + 2 * k) * kVoltScale_V;
  out.basis_time_us = GetU32(f, 12);
  return CanCodecStatus::kOk;
}

CanCodecStatus Encode(const InverterFeedback& m, std::uint8_t node_id, CanFrame& out) noexcept {
  if (node_id > kInverterMaxNodeId) return CanCodecStatus::kBadNodeId;
  std::array<std::uint16_t, 3> i{};
  std::array<std::uint16_t, 3> u{};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!QuantizeI16(m.i_A[k], kCurrentScale_A, i[k]) ||
        !QuantizeI16(m.u_V[k], kVoltScale_V, u[k])) {
      return CanCodecStatus::kOutOfRange;
    }
  }
  if (!std::isfinite(m.theta_rad)) return CanCodecStatus::kOutOfRange;
  constexpr double kTwoPi = 6.283185307179586;
  double wrapped = std::fmod(m.theta_rad, kTwoPi);
  if (wrapped < 0.0) wrapped += kTwoPi;
  const auto theta = static_cast<std::uint16_t>(
      static_cast<std::uint32_t>(std::llround(wrapped / kThetaScale_rad)) & 0xFFFFu);
  std::int64_t omega = 0;
  std::int64_t bus = 0;
  if (!Quantize(m.omega_rad_s, kOmegaScale_rad_s, -2147483648.0, 2147483647.0, omega) ||
      !Quantize(m.bus_V, kVoltScale_V, 0.0, 65535.0, bus)) {
    return CanCodecStatus::kOutOfRange;
  }
  Begin(out, InverterCanId(InverterMessage::kFeedback, node_id), kFeedbackFrameBytesCan,
        m.alive_counter);
  out.data[3] = m.bridge_enabled ? 1 : 0;
  for (std::size_t k = 0; k < 3; ++k) PutU16(out, 4 + 2 * k, i[k]);
  PutU16(out, 10, theta);
  PutU32(out, 12, static_cast<std::uint32_t>(static_cast<std::int32_t>(omega)));
  PutU16(out, 16, static_cast<std::uint16_t>(bus));
  for (std::size_t k = 0; k < 3; ++k) PutU16(out, 18 + 2 * k, u[k]);
  PutU32(out, 24, m.status);
  PutU32(out, 28, m.sample_time_us);
  Seal(out, E2eDataId(InverterMessage::kFeedback, node_id));
  return CanCodecStatus::kOk;
}

CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterFeedback& out) noexcept {
  const CanCodecStatus s = Check(f, InverterMessage::kFeedback, node_id, kFeedbackFrameBytesCan);
  if (s != CanCodecStatus::kOk) return s;
  if ((f.data[3] & ~1u) != 0) return CanCodecStatus::kBadField;
  out.alive_counter = f.data[2];
  out.bridge_enabled = (f.data[3] & 1u) != 0;
  for (std::size_t k = 0; k < 3; ++k) {
    out.i_A[k] = GetI16(f, 4 + 2 * k) * kCurrentScale_A;
    out.u_V[k] = GetI16(f, 18 + 2 * k) * kVoltScale_V;
  }
  out.theta_rad = GetU16(f, 10) * kThetaScale_rad;
  out.omega_rad_s = static_cast<std::int32_t>(GetU32(f, 12)) * kOmegaScale_rad_s;
  out.bus_V = GetU16(f, 16) * kVoltScale_V;
  out.status = GetU32(f, 24);
  out.sample_time_us = GetU32(f, 28);
  return CanCodecStatus::kOk;
}

CanCodecStatus Encode(const InverterHeartbeat& m, std::uint8_t node_id, CanFrame& out) noexcept {
  if (node_id > kInverterMaxNodeId) return CanCodecStatus::kBadNodeId;
  Begin(out, InverterCanId(InverterMessage::kHeartbeat, node_id), kHeartbeatFrameBytes,
        m.alive_counter);
  out.data[3] = m.state;
  PutU32(out, 4, m.uptime_ms);
  Seal(out, E2eDataId(InverterMessage::kHeartbeat, node_id));
  return CanCodecStatus::kOk;
}

CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterHeartbeat& out) noexcept {
  const CanCodecStatus s = Check(f, InverterMessage::kHeartbeat, node_id, kHeartbeatFrameBytes);
  if (s != CanCodecStatus::kOk) return s;
  out.alive_counter = f.data[2];
  out.state = f.data[3];
  out.uptime_ms = GetU32(f, 4);
  return CanCodecStatus::kOk;
}

CanCodecStatus Encode(const InverterFault& m, std::uint8_t node_id, CanFrame& out) noexcept {
  if (node_id > kInverterMaxNodeId) return CanCodecStatus::kBadNodeId;
  Begin(out, InverterCanId(InverterMessage::kFault, node_id), kFaultFrameBytes, m.alive_counter);
  PutU32(out, 4, m.fault_bits);
  Seal(out, E2eDataId(InverterMessage::kFault, node_id));
  return CanCodecStatus::kOk;
}

CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterFault& out) noexcept {
  const CanCodecStatus s = Check(f, InverterMessage::kFault, node_id, kFaultFrameBytes);
  if (s != CanCodecStatus::kOk) return s;
  if (f.data[3] != 0) return CanCodecStatus::kBadField;
  out.alive_counter = f.data[2];
  out.fault_bits = GetU32(f, 4);
  return CanCodecStatus::kOk;
}

E2eStatus E2eReceiver::Check(CanCodecStatus decoded, std::uint8_t counter,
                             std::int64_t rx_timestamp_ns, std::int64_t now_ns) noexcept {
  // The age check comes first for a good frame: a stale one never moves the counter.
  if (decoded == CanCodecStatus::kOk && now_ns - rx_timestamp_ns > max_age_ns_) {
    ++counters_.stale;
    return E2eStatus::kStale;
  }
  std::uint8_t lost = 0;
  const auto s = static_cast<E2eStatus>(
      bldc_inv_e2e_check(&rx_, static_cast<bldc_inv_codec_status>(decoded), counter, &lost));
  switch (s) {
    case E2eStatus::kOk:
      ++counters_.ok;
      break;
    case E2eStatus::kOkSomeLost:
      ++counters_.ok;
      counters_.lost_frames += lost;
      break;
    case E2eStatus::kRepeated:
      ++counters_.repeated;
      break;
    case E2eStatus::kWrongSequence:
      ++counters_.wrong_sequence;
      break;
    case E2eStatus::kCrcError:
      ++counters_.crc_errors;
      break;
    case E2eStatus::kWrongDataId:
      ++counters_.wrong_data_id;
      break;
    case E2eStatus::kStale:
    case E2eStatus::kBadNodeId:
      break;
  }
  return s;
}

}  // namespace bldc::wire
