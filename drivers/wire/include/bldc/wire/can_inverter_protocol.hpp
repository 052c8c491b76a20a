#pragma once
/// The drive ↔ inverter CAN FD protocol (docs/inverter_protocol.md, drivers/can/
/// bldc_inverter.dbc): the drive's codec, in double precision; pure functions, no I/O, no
/// allocation, no exceptions. The protocol's constants and its CRC are the inverter library's
/// (firmware/inverter, bldc_inv/protocol.h), the one definition both sides build from.
///
/// 11-bit IDs = base + node_id (node_id 0..15). All fields little-endian. Every frame starts
/// with an E2E header in the manner of AUTOSAR E2E Profile 5: bytes 0–1 CRC-16/CCITT-FALSE
/// (poly 0x1021, init 0xFFFF) over the data ID (low byte, high byte; not sent) and bytes 2..len-1,
/// byte 2 an alive counter (+1 mod 256 per frame sent). Data ID = 0xB000 | CAN ID, so it is
/// unique per message type and node; a frame for another node or type fails the check.
///
///   Fault     0x080+n  8 B  counter, reserved, fault_bits u32
///   Command   0x100+n 16 B  counter, flags(b0 enable, b1 sync request), mode u8, rsvd,
///                           u_V[3] i16 ×0.01 V, basis_time u32 µs
///   Feedback  0x180+n 32 B  counter, flags(b0 bridge on), i_A[3] i16 ×0.01 A,
///                           theta u16 ×2π/65536 rad, omega i32 ×0.001 rad/s,
///                           bus u16 ×0.01 V, u_V[3] i16 ×0.01 V, status u32, sample_time u32 µs
///   Heartbeat 0x700+n  8 B  counter, state u8, uptime u32 ms, 1 rsvd

#include <array>
#include <cstdint>

#include "bldc/wire/can_frame.hpp"
#include "bldc/wire/power_stage_codes.hpp"
#include "bldc_inv/e2e.h"
#include "bldc_inv/protocol.h"

namespace bldc::wire {

inline constexpr std::uint8_t kInverterMaxNodeId = BLDC_INV_MAX_NODE_ID;
inline constexpr std::uint32_t kFaultBaseId = BLDC_INV_FAULT_BASE_ID;
inline constexpr std::uint32_t kCommandBaseId = BLDC_INV_COMMAND_BASE_ID;
inline constexpr std::uint32_t kFeedbackBaseId = BLDC_INV_FEEDBACK_BASE_ID;
inline constexpr std::uint32_t kHeartbeatBaseId = BLDC_INV_HEARTBEAT_BASE_ID;
inline constexpr std::uint8_t kFaultFrameBytes = BLDC_INV_FAULT_BYTES;
inline constexpr std::uint8_t kCommandFrameBytesCan = BLDC_INV_COMMAND_BYTES;
inline constexpr std::uint8_t kFeedbackFrameBytesCan = BLDC_INV_FEEDBACK_BYTES;
inline constexpr std::uint8_t kHeartbeatFrameBytes = BLDC_INV_HEARTBEAT_BYTES;
inline constexpr std::uint16_t kE2eDataIdPrefix = BLDC_INV_E2E_DATA_ID_PREFIX;

/// The field scales in double precision: the library's float ones, rounded.
inline constexpr double kVoltScale_V = 0.01;
inline constexpr double kCurrentScale_A = 0.01;
inline constexpr double kOmegaScale_rad_s = 0.001;
inline constexpr double kThetaScale_rad =
    6.283185307179586 / static_cast<double>(BLDC_INV_THETA_COUNTS_PER_TURN);
static_assert(static_cast<float>(kVoltScale_V) == BLDC_INV_VOLT_SCALE_V);
static_assert(static_cast<float>(kCurrentScale_A) == BLDC_INV_CURRENT_SCALE_A);
static_assert(static_cast<float>(kOmegaScale_rad_s) == BLDC_INV_OMEGA_SCALE_RAD_S);

enum class InverterMessage : std::uint8_t {
  kFault = BLDC_INV_MSG_FAULT,
  kCommand = BLDC_INV_MSG_COMMAND,
  kFeedback = BLDC_INV_MSG_FEEDBACK,
  kHeartbeat = BLDC_INV_MSG_HEARTBEAT,
};

/// Encode / decode results. Bands: 0 ok; 1x bad input to Encode; 2x frame rejected by Decode.
enum class CanCodecStatus : std::uint8_t {
  kOk = BLDC_INV_CODEC_OK,
  kBadNodeId = BLDC_INV_CODEC_BAD_NODE_ID,    ///< node_id above kInverterMaxNodeId
  kOutOfRange = BLDC_INV_CODEC_OUT_OF_RANGE,  ///< a value is non-finite or does not fit its field
  kWrongId = BLDC_INV_CODEC_WRONG_ID,      ///< another message type, node, extended ID, or not FD
  kBadLength = BLDC_INV_CODEC_BAD_LENGTH,  ///< len is not the message's size
  kCrcError = BLDC_INV_CODEC_CRC_ERROR,    ///< E2E CRC mismatch (corrupted)
  kBadField = BLDC_INV_CODEC_BAD_FIELD,  ///< reserved bits set or an enumerated field out of range
};

const char* ToString(CanCodecStatus s) noexcept;

/// CAN ID of a message for a node; 0 when node_id is out of range.
std::uint32_t InverterCanId(InverterMessage m, std::uint8_t node_id) noexcept;
/// E2E data ID (0xB000 | CAN ID).
std::uint16_t E2eDataId(InverterMessage m, std::uint8_t node_id) noexcept;
/// CRC-16/CCITT-FALSE over the data ID (little-endian) and then bytes.
std::uint16_t E2eCrc16(std::uint16_t data_id, const std::uint8_t* bytes, std::size_t n) noexcept;

inline constexpr std::uint8_t kInverterEnable = BLDC_INV_FLAG_ENABLE;
/// Command flag: "answer with a Feedback of your newest sample; this frame is no set-point"
/// (the drive's start-up probe, CanDriver::Open). A lockstep virtual inverter does not advance
/// its plant for it; a real inverter, which sends a Feedback every period anyway, ignores it.
inline constexpr std::uint8_t kInverterSyncRequest = BLDC_INV_FLAG_SYNC_REQUEST;

/// Drive → inverter, once per control period.
struct InverterCommand {
  std::uint8_t alive_counter = 0;
  bool enable = false;
  bool sync_request = false;  ///< kInverterSyncRequest: a probe, not a set-point
  DriveModeCode mode = DriveModeCode::kIdle;
  std::array<double, 3> u_V{0.0, 0.0, 0.0};  ///< phase voltages to hold [V], |u| ≤ 327.67
  /// sample_time_us of the Feedback this set-point was computed from: the inverter refuses a
  /// set-point older than its lifetime and coasts when none is renewed in time.
  std::uint32_t basis_time_us = 0;
};

/// Inverter → drive, once per control period, sampled at sample_time_us.
struct InverterFeedback {
  std::uint8_t alive_counter = 0;
  bool bridge_enabled = false;
  std::array<double, 3> i_A{0.0, 0.0, 0.0};  ///< phase currents [A], |i| ≤ 327.67
  double theta_rad = 0.0;                    ///< rotor electrical angle, wrapped to [0, 2π)
  double omega_rad_s = 0.0;                  ///< electrical speed [rad/s]
  double bus_V = 0.0;                        ///< DC bus voltage [V], 0..655.35
  std::array<double, 3> u_V{0.0, 0.0, 0.0};  ///< voltage applied over the last period [V]
  std::uint32_t status = 0;                  ///< fault / status bits (0 = healthy)
  std::uint32_t sample_time_us = 0;          ///< inverter clock at sampling [µs], wraps
};

struct InverterHeartbeat {
  std::uint8_t alive_counter = 0;
  std::uint8_t state = 0;  ///< inverter state machine (0 init, 1 ready, 2 running, 3 fault)
  std::uint32_t uptime_ms = 0;
};

struct InverterFault {
  std::uint8_t alive_counter = 0;
  std::uint32_t fault_bits = 0;
};

/// Encoders fill out (id, fd, brs, len, data; rx_timestamp_ns untouched). out is written only
/// on kOk.
CanCodecStatus Encode(const InverterCommand& m, std::uint8_t node_id, CanFrame& out) noexcept;
CanCodecStatus Encode(const InverterFeedback& m, std::uint8_t node_id, CanFrame& out) noexcept;
CanCodecStatus Encode(const InverterHeartbeat& m, std::uint8_t node_id, CanFrame& out) noexcept;
CanCodecStatus Encode(const InverterFault& m, std::uint8_t node_id, CanFrame& out) noexcept;

/// Decoders check node_id, ID, length and the E2E CRC (with the data ID expected from
/// node_id), then fields; out is written only on kOk. The counter check is E2eReceiver's.
CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterCommand& out) noexcept;
CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterFeedback& out) noexcept;
CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterHeartbeat& out) noexcept;
CanCodecStatus Decode(const CanFrame& f, std::uint8_t node_id, InverterFault& out) noexcept;

/// E2E check result of one received frame. Only kOk and kOkSomeLost may be acted on.
enum class E2eStatus : std::uint8_t {
  kOk = BLDC_INV_E2E_OK,                    ///< counter = last + 1
  kOkSomeLost = BLDC_INV_E2E_OK_SOME_LOST,  ///< jumped by 2..max_delta: data good, frames lost
  kRepeated = BLDC_INV_E2E_REPEATED,        ///< same counter as the last accepted frame (duplicate)
  kWrongSequence = BLDC_INV_E2E_WRONG_SEQUENCE,  ///< jumped by more than max_delta (or back)
  kCrcError = BLDC_INV_E2E_CRC_ERROR,            ///< CRC mismatch or wrong length: corrupted
  kWrongDataId = BLDC_INV_E2E_WRONG_DATA_ID,     ///< for another node / message (misaddressed)
  kStale = BLDC_INV_E2E_STALE,                   ///< older than max_age_ns when checked
  kBadNodeId = BLDC_INV_E2E_BAD_NODE_ID,         ///< the receiver's own node id is invalid
};

const char* ToString(E2eStatus s) noexcept;
constexpr bool IsUsable(E2eStatus s) noexcept {
  return s == E2eStatus::kOk || s == E2eStatus::kOkSomeLost;
}

struct E2eCounters {
  std::uint64_t ok = 0;
  std::uint64_t lost_frames = 0;  ///< frames missing, summed over kOkSomeLost jumps
  std::uint64_t repeated = 0;
  std::uint64_t wrong_sequence = 0;
  std::uint64_t crc_errors = 0;
  std::uint64_t wrong_data_id = 0;
  std::uint64_t stale = 0;
};

/// Per-message receiver state (one per message type and node): the library's counter check
/// (bldc_inv_e2e_check) with the age check and the counters added. Real-time thread only.
class E2eReceiver {
 public:
  /// max_delta: the largest counter jump still accepted (frames lost in between);
  /// max_age_ns: how old (now − rx timestamp) a frame may be when checked.
  E2eReceiver(std::uint8_t max_delta, std::int64_t max_age_ns) noexcept : max_age_ns_(max_age_ns) {
    bldc_inv_e2e_init(&rx_, max_delta);
  }

  /// Classifies one frame from the decoder's result and its counter. The first usable frame
  /// synchronises the counter. A rejected frame never moves the accepted counter.
  E2eStatus Check(CanCodecStatus decoded, std::uint8_t counter, std::int64_t rx_timestamp_ns,
                  std::int64_t now_ns) noexcept;
  const E2eCounters& Counters() const noexcept { return counters_; }
  void Reset() noexcept { bldc_inv_e2e_reset(&rx_); }

 private:
  bldc_inv_e2e_receiver rx_{};
  std::int64_t max_age_ns_;
  E2eCounters counters_{};
};

/// Decodes and E2E-checks in one call; out is written only when the result IsUsable.
template <typename Message>
E2eStatus DecodeChecked(const CanFrame& f, std::uint8_t node_id, E2eReceiver& rx,
                        std::int64_t now_ns, Message& out) noexcept {
  if (node_id > kInverterMaxNodeId) return E2eStatus::kBadNodeId;
  Message m{};
  const CanCodecStatus d = Decode(f, node_id, m);
  const E2eStatus s = rx.Check(d, m.alive_counter, f.rx_timestamp_ns, now_ns);
  if (IsUsable(s)) out = m;
  return s;
}

}  // namespace bldc::wire
