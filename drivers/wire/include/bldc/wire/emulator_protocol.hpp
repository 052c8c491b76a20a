#pragma once
/// The drive ↔ emulator wire format (one frame per SOCK_SEQPACKET message): pure functions, no
/// I/O, so the codec is unit-tested and fuzzed on its own.
///
/// Every frame is a fixed-size little-endian record: a 20-byte header
///   magic u32 = kEmulatorMagic, version u16 = kEmulatorProtocolVersion, type u8, flags u8 (0),
///   length u32 (whole frame, header included), sequence u64,
/// then the type's payload. Doubles are IEEE-754 binary64 sent bit for bit, so a sample
/// decodes to exactly the value the plant computed.
///
/// Conversation: on connect the emulator sends one Hello, then the Sample at its current time
/// (t = 0 on a fresh plant). Lockstep: each Command is answered by exactly one Sample taken
/// one period later. Real time: the emulator sends one Sample per period whatever arrives.
///
/// Stall absorbing (real time, HelloFrame::stall_absorb_ns > 0): a host that takes a vCPU
/// away for tens of ms stops one side. An emulator may hold its simulated time across such a
/// stall, which a motor cannot: when no Command arrived for stall_absorb_ns, or its own
/// period woke stall_absorb_ns or more late, the plant does not advance (nothing is stepped or
/// sent, the bridge keeps its state), for stall_limit_ns at most; beyond that its watchdog and
/// the drive's feedback timeout act as without absorbing. The first Sample after an absorbed
/// stall carries kSampleAfterStall and the stall's length: only such a Sample excuses, to the
/// drive, the silence that preceded it. A closed socket is a lost link at once, as ever.
///
/// Every function is noexcept and allocation-free; Decode never reads outside the span.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/timing.hpp"
#include "bldc/wire/power_stage_codes.hpp"

namespace bldc::wire {

inline constexpr std::uint32_t kEmulatorMagic = 0x45444C42;  ///< "BLDE" on the wire
/// 2: Command carries basis_sequence (the set-point lifetime of bldc-plant --hold-periods).
/// 3: stall absorbing (Hello stall_absorb_ns / stall_limit_ns, Sample kSampleAfterStall,
///    stall_ns and stalls_absorbed).
inline constexpr std::uint16_t kEmulatorProtocolVersion = 3;

enum class FrameType : std::uint8_t { kHello = 1, kCommand = 2, kSample = 3 };

/// HelloFrame::timing is core::Timing, sent as its value: lockstep one period per Command, as
/// fast as the drive answers; real time one period per wall-clock period, commands or not.
static_assert(static_cast<std::uint8_t>(core::Timing::kLockstep) == 0 &&
                  static_cast<std::uint8_t>(core::Timing::kRealtime) == 1,
              "the Hello's timing byte is core::Timing's value");

/// Noise mode on the wire; same values as plant::NoiseMode (the wire does not depend on the
/// plant).
enum class WireNoiseMode : std::uint8_t { kNone = 0, kAbsolute = 1, kSnr = 2 };

/// Sample::status carries the power-stage status bits of power_stage_codes.hpp (kStatus*).

/// Info bits of Sample::flags.
inline constexpr std::uint8_t kSampleBridgeEnabled = 1u << 0;  ///< the last period had power on
/// The emulator held its time over a stall just before this sample (stall absorbing, above).
inline constexpr std::uint8_t kSampleAfterStall = 1u << 1;
inline constexpr std::uint8_t kSampleFlagsMask = kSampleBridgeEnabled | kSampleAfterStall;

/// Bits of Command::flags.
inline constexpr std::uint8_t kCommandEnable = 1u << 0;    ///< power stage on (else zero voltage)
inline constexpr std::uint8_t kCommandShutdown = 1u << 1;  ///< emulator: stop and exit cleanly
/// Lockstep: this Command and all after it, and their Samples, go through the shared-memory
/// ring the Hello offered (transport::LockstepRing); sent once, over the socket.
inline constexpr std::uint8_t kCommandViaRing = 1u << 2;

struct FrameHeader {
  std::uint32_t magic = kEmulatorMagic;
  std::uint16_t version = kEmulatorProtocolVersion;
  FrameType type = FrameType::kHello;
  std::uint8_t flags = 0;
  std::uint32_t length_bytes = 0;  ///< whole frame, header included
  std::uint64_t sequence = 0;      ///< Command: drive's counter from 1; Sample: period index n
};

/// Emulator → drive, once per connection: the truth the drive may score against and the set-up
/// it must agree with.
struct HelloFrame {
  core::MotorParams params{};        ///< true motor parameters
  double period_s = 1e-4;            ///< plant period [s] (the exact double the plant steps)
  std::int64_t period_ns = 100'000;  ///< the same period [ns], rounded
  core::Timing timing = core::Timing::kLockstep;
  WireNoiseMode noise_mode = WireNoiseMode::kSnr;
  double snr_db = 20.0;            ///< kSnr only [dB]
  double sigma_i_A = 0.0;          ///< kAbsolute only [A]
  double sigma_omega_rad_s = 0.0;  ///< kAbsolute only [rad/s]
  double sigma_theta_rad = 0.0;    ///< angle noise [rad]
  std::uint64_t seed = 1;          ///< noise seed
  double load_constant_Nm = 0.0;   ///< constant part of τL [N·m]
  std::int64_t watchdog_ns = 0;    ///< command watchdog [ns]; 0 = off
  double t_s = 0.0;                ///< plant time when the connection started [s]
  /// Real time: a silence (or the emulator's own late wake) this long is a stall the emulator
  /// absorbs [ns]; 0 = no absorbing (always 0 in lockstep).
  std::int64_t stall_absorb_ns = 0;
  std::int64_t stall_limit_ns = 0;  ///< the longest stall absorbed [ns]
};

/// Drive → emulator: voltages to hold over the coming period.
struct CommandFrame {
  std::uint64_t sequence = 0;  ///< 1, 2, 3, ... per connection
  core::PhaseArray u_V{0.0, 0.0, 0.0};
  bool enable = false;    ///< false: the emulator applies zero voltage
  bool shutdown = false;  ///< ask the emulator to exit (u_V ignored)
  bool via_ring = false;  ///< kCommandViaRing
  /// The mode the drive computed this command in. When it differs from the previous command's
  /// (the first command's is compared with kIdle) the emulator restarts its SNR statistics
  /// before the sample that answers it (see bldc-plant).
  DriveModeCode mode = DriveModeCode::kIdle;
  /// The Sample (its sequence, the period index) this command was computed from: the
  /// emulator refuses a set-point older than its lifetime and coasts when none is renewed.
  std::uint64_t basis_sequence = 0;
};

/// Emulator → drive: the state at the end of a period.
struct SampleFrame {
  std::uint64_t sequence = 0;           ///< period index n: this sample is at t = n·period
  std::uint64_t command_sequence = 0;   ///< newest Command applied (0: none yet)
  core::Measurement measured{};         ///< with noise; t_s = plant time [s]
  core::MotorState truth{};             ///< noise-free state at t_s, θ unwrapped
  double tau_load_Nm = 0.0;             ///< τL at t_s [N·m]
  core::PhaseArray u_V{0.0, 0.0, 0.0};  ///< voltage applied over the period ending here [V]
  std::uint32_t status = 0;             ///< kStatus* fault bits
  std::uint8_t flags = 0;               ///< kSample* info bits
  /// Emulator time spent before this send [ns]: lockstep, since the command was received
  /// (decode, one integration period, sampling); real time, since the period's wake-up.
  std::int64_t service_ns = 0;
  std::uint64_t overruns = 0;  ///< real-time periods that started late (0 in lockstep)
  /// kSampleAfterStall: how long the emulator held its time before this sample [ns]; else 0.
  std::int64_t stall_ns = 0;
  std::uint64_t stalls_absorbed = 0;  ///< stalls absorbed on this connection so far
};

inline constexpr std::size_t kFrameHeaderBytes = 20;
inline constexpr std::size_t kHelloFrameBytes = kFrameHeaderBytes + 136;
inline constexpr std::size_t kCommandFrameBytes = kFrameHeaderBytes + 40;
inline constexpr std::size_t kSampleFrameBytes = kFrameHeaderBytes + 168;
/// Large enough for any frame; receive buffers are one byte larger so a longer message shows.
inline constexpr std::size_t kMaxFrameBytes = kSampleFrameBytes;

using HelloBuffer = std::array<std::byte, kHelloFrameBytes>;
using CommandBuffer = std::array<std::byte, kCommandFrameBytes>;
using SampleBuffer = std::array<std::byte, kSampleFrameBytes>;

enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kBadMagic = 1,    ///< first four bytes are not kEmulatorMagic (or fewer than four bytes)
  kBadVersion = 2,  ///< another protocol version
  kBadLength = 3,   ///< shorter than a header, or length ≠ bytes received or the type's size
  kBadType = 4,     ///< unknown type, or not the type the caller decodes
  kBadField = 5,    ///< an enumerated field out of range, or a reserved bit set
};

const char* ToString(DecodeStatus s) noexcept;

/// Encoders: write the whole frame (header included) into out.
void Encode(const HelloFrame& f, std::span<std::byte, kHelloFrameBytes> out) noexcept;
void Encode(const CommandFrame& f, std::span<std::byte, kCommandFrameBytes> out) noexcept;
void Encode(const SampleFrame& f, std::span<std::byte, kSampleFrameBytes> out) noexcept;

/// Checks magic, version, length (against bytes.size() and the type's size) and type; fills out
/// on kOk. bytes is exactly one received message.
DecodeStatus DecodeHeader(std::span<const std::byte> bytes, FrameHeader& out) noexcept;

/// Decode one received message as the given frame type. kBadType if it is another (valid) type;
/// out is written only on kOk.
DecodeStatus Decode(std::span<const std::byte> bytes, HelloFrame& out) noexcept;
DecodeStatus Decode(std::span<const std::byte> bytes, CommandFrame& out) noexcept;
DecodeStatus Decode(std::span<const std::byte> bytes, SampleFrame& out) noexcept;

}  // namespace bldc::wire
