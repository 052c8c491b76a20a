#include "bldc/wire/emulator_protocol.hpp"

#include <bit>

#include "bldc/core/check.hpp"

namespace bldc::wire {
namespace {

static_assert(kMaxFrameBytes >= kHelloFrameBytes && kMaxFrameBytes >= kCommandFrameBytes &&
              kMaxFrameBytes >= kSampleFrameBytes);

/// Little-endian writer over a fixed span; a write past the end is a bug in this file.
class Writer {
 public:
  explicit Writer(std::span<std::byte> out) noexcept : out_(out) {}
  void U8(std::uint8_t v) noexcept { Put(v, 1); }
  void U16(std::uint16_t v) noexcept { Put(v, 2); }
  void U32(std::uint32_t v) noexcept { Put(v, 4); }
  void U64(std::uint64_t v) noexcept { Put(v, 8); }
  void I64(std::int64_t v) noexcept { Put(static_cast<std::uint64_t>(v), 8); }
  void F64(double v) noexcept { Put(std::bit_cast<std::uint64_t>(v), 8); }
  void Zeros(std::size_t n) noexcept { Put(0, n); }
  std::size_t Position() const noexcept { return pos_; }

 private:
  void Put(std::uint64_t v, std::size_t n) noexcept {
    BLDC_CHECK(pos_ + n <= out_.size(), "frame encoder overflow");
    for (std::size_t k = 0; k < n; ++k) {
      out_[pos_ + k] = k < 8 ? static_cast<std::byte>((v >> (8 * k)) & 0xFFu) : std::byte{0};
    }
    pos_ += n;
  }
  std::span<std::byte> out_;
  std::size_t pos_ = 0;
};

/// Little-endian reader; the callers check the length first, so reads stay in bounds.
class Reader {
 public:
  explicit Reader(std::span<const std::byte> in) noexcept : in_(in) {}
  std::uint8_t U8() noexcept { return static_cast<std::uint8_t>(Get(1)); }
  std::uint16_t U16() noexcept { return static_cast<std::uint16_t>(Get(2)); }
  std::uint32_t U32() noexcept { return static_cast<std::uint32_t>(Get(4)); }
  std::uint64_t U64() noexcept { return Get(8); }
  std::int64_t I64() noexcept { return static_cast<std::int64_t>(Get(8)); }
  double F64() noexcept { return std::bit_cast<double>(Get(8)); }
  /// True when the next n bytes are all zero (reserved padding).
  bool Zeros(std::size_t n) noexcept { return Get(n) == 0; }

 private:
  std::uint64_t Get(std::size_t n) noexcept {
    std::uint64_t v = 0;
    bool any = false;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t at = pos_ + k;
      const auto b = at < in_.size() ? std::to_integer<std::uint64_t>(in_[at]) : 0u;
      if (k < 8) {
        v |= b << (8 * k);
      } else {
        any = any || b != 0;
      }
    }
    pos_ += n;
    return any ? 1 : v;
  }
  std::span<const std::byte> in_;
  std::size_t pos_ = 0;
};

std::size_t FrameBytes(FrameType t) noexcept {
  switch (t) {
    case FrameType::kHello:
      return kHelloFrameBytes;
    case FrameType::kCommand:
      return kCommandFrameBytes;
    case FrameType::kSample:
      return kSampleFrameBytes;
  }
  return 0;
}

void WriteHeader(Writer& w, FrameType type, std::uint64_t sequence) noexcept {
  w.U32(kEmulatorMagic);
  w.U16(kEmulatorProtocolVersion);
  w.U8(static_cast<std::uint8_t>(type));
  w.U8(0);
  w.U32(static_cast<std::uint32_t>(FrameBytes(type)));
  w.U64(sequence);
}

void CheckEnd(const Writer& w, std::size_t expected) noexcept {
  BLDC_CHECK(w.Position() == expected, "frame layout differs from the frame's size");
}

void WritePhases(Writer& w, const core::PhaseArray& a) noexcept {
  for (double v : a) w.F64(v);
}
core::PhaseArray ReadPhases(Reader& r) noexcept {
  core::PhaseArray a{};
  for (double& v : a) v = r.F64();
  return a;
}

/// Header check against the expected frame type.
DecodeStatus DecodeAs(std::span<const std::byte> bytes, FrameType want, FrameHeader& h) noexcept {
  const DecodeStatus s = DecodeHeader(bytes, h);
  if (s != DecodeStatus::kOk) return s;
  return h.type == want ? DecodeStatus::kOk : DecodeStatus::kBadType;
}

}  // namespace

const char* ToString(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk:
      return "kOk";
    case DecodeStatus::kBadMagic:
      return "kBadMagic";
    case DecodeStatus::kBadVersion:
      return "kBadVersion";
    case DecodeStatus::kBadLength:
      return "kBadLength";
    case DecodeStatus::kBadType:
      return "kBadType";
    case DecodeStatus::kBadField:
      return "kBadField";
  }
  return "unknown DecodeStatus";
}

void Encode(const HelloFrame& f, std::span<std::byte, kHelloFrameBytes> out) noexcept {
  Writer w(out);
  WriteHeader(w, FrameType::kHello, 0);
  w.F64(f.params.Rs_Ohm);
  w.F64(f.params.L_H);
  w.F64(f.params.ep_Nm_A);
  w.F64(f.params.J_kgm2);
  w.F64(f.period_s);
  w.I64(f.period_ns);
  w.U8(static_cast<std::uint8_t>(f.timing));
  w.U8(static_cast<std::uint8_t>(f.noise_mode));
  w.Zeros(6);
  w.F64(f.snr_db);
  w.F64(f.sigma_i_A);
  w.F64(f.sigma_omega_rad_s);
  w.F64(f.sigma_theta_rad);
  w.U64(f.seed);
  w.F64(f.load_constant_Nm);
  w.I64(f.watchdog_ns);
  w.F64(f.t_s);
  w.I64(f.stall_absorb_ns);
  w.I64(f.stall_limit_ns);
  CheckEnd(w, kHelloFrameBytes);
}

void Encode(const CommandFrame& f, std::span<std::byte, kCommandFrameBytes> out) noexcept {
  Writer w(out);
  WriteHeader(w, FrameType::kCommand, f.sequence);
  WritePhases(w, f.u_V);
  std::uint8_t flags = 0;
  if (f.enable) flags |= kCommandEnable;
  if (f.shutdown) flags |= kCommandShutdown;
  if (f.via_ring) flags |= kCommandViaRing;
  w.U8(flags);
  w.U8(static_cast<std::uint8_t>(f.mode));
  w.Zeros(6);
  w.U64(f.basis_sequence);
  CheckEnd(w, kCommandFrameBytes);
}

void Encode(const SampleFrame& f, std::span<std::byte, kSampleFrameBytes> out) noexcept {
  Writer w(out);
  WriteHeader(w, FrameType::kSample, f.sequence);
  w.U64(f.command_sequence);
  w.F64(f.measured.t_s);
  WritePhases(w, f.measured.i_A);
  w.F64(f.measured.omega_rad_s);
  w.F64(f.measured.theta_rad);
  WritePhases(w, f.truth.i_A);
  w.F64(f.truth.omega_rad_s);
  w.F64(f.truth.theta_rad);
  w.F64(f.tau_load_Nm);
  WritePhases(w, f.u_V);
  w.U32(f.status);
  w.U8(f.flags);
  w.Zeros(3);
  w.I64(f.service_ns);
  w.U64(f.overruns);
  w.I64(f.stall_ns);
  w.U64(f.stalls_absorbed);
  CheckEnd(w, kSampleFrameBytes);
}

DecodeStatus DecodeHeader(std::span<const std::byte> bytes, FrameHeader& out) noexcept {
  if (bytes.size() < 4) return DecodeStatus::kBadMagic;
  Reader r(bytes);
  FrameHeader h;
  h.magic = r.U32();
  if (h.magic != kEmulatorMagic) return DecodeStatus::kBadMagic;
  if (bytes.size() < kFrameHeaderBytes) return DecodeStatus::kBadLength;
  h.version = r.U16();
  if (h.version != kEmulatorProtocolVersion) return DecodeStatus::kBadVersion;
  const std::uint8_t type = r.U8();
  h.flags = r.U8();
  h.length_bytes = r.U32();
  h.sequence = r.U64();
  if (type < static_cast<std::uint8_t>(FrameType::kHello) ||
      type > static_cast<std::uint8_t>(FrameType::kSample)) {
    return DecodeStatus::kBadType;
  }
  h.type = static_cast<FrameType>(type);
  if (h.length_bytes != bytes.size() || h.length_bytes != FrameBytes(h.type)) {
    return DecodeStatus::kBadLength;
  }
  if (h.flags != 0) return DecodeStatus::kBadField;
  out = h;
  return DecodeStatus::kOk;
}

DecodeStatus Decode(std::span<const std::byte> bytes, HelloFrame& out) noexcept {
  FrameHeader h;
  if (const DecodeStatus s = DecodeAs(bytes, FrameType::kHello, h); s != DecodeStatus::kOk) {
    return s;
  }
  Reader r(bytes.subspan(kFrameHeaderBytes));
  HelloFrame f;
  f.params.Rs_Ohm = r.F64();
  f.params.L_H = r.F64();
  f.params.ep_Nm_A = r.F64();
  f.params.J_kgm2 = r.F64();
  f.period_s = r.F64();
  f.period_ns = r.I64();
  const std::uint8_t timing = r.U8();
  const std::uint8_t noise = r.U8();
  const bool pad_ok = r.Zeros(6);
  if (timing > static_cast<std::uint8_t>(core::Timing::kRealtime) ||
      noise > static_cast<std::uint8_t>(WireNoiseMode::kSnr) || !pad_ok) {
    return DecodeStatus::kBadField;
  }
  f.timing = static_cast<core::Timing>(timing);
  f.noise_mode = static_cast<WireNoiseMode>(noise);
  f.snr_db = r.F64();
  f.sigma_i_A = r.F64();
  f.sigma_omega_rad_s = r.F64();
  f.sigma_theta_rad = r.F64();
  f.seed = r.U64();
  f.load_constant_Nm = r.F64();
  f.watchdog_ns = r.I64();
  f.t_s = r.F64();
  f.stall_absorb_ns = r.I64();
  f.stall_limit_ns = r.I64();
  if (f.stall_absorb_ns < 0 || f.stall_limit_ns < f.stall_absorb_ns) return DecodeStatus::kBadField;
  out = f;
  return DecodeStatus::kOk;
}

DecodeStatus Decode(std::span<const std::byte> bytes, CommandFrame& out) noexcept {
  FrameHeader h;
  if (const DecodeStatus s = DecodeAs(bytes, FrameType::kCommand, h); s != DecodeStatus::kOk) {
    return s;
  }
  Reader r(bytes.subspan(kFrameHeaderBytes));
  CommandFrame f;
  f.sequence = h.sequence;
  f.u_V = ReadPhases(r);
  const std::uint8_t flags = r.U8();
  const std::uint8_t mode = r.U8();
  const bool pad_ok = r.Zeros(6);
  f.basis_sequence = r.U64();
  if ((flags & ~(kCommandEnable | kCommandShutdown | kCommandViaRing)) != 0 ||
      mode > static_cast<std::uint8_t>(DriveModeCode::kFault) || !pad_ok) {
    return DecodeStatus::kBadField;
  }
  f.enable = (flags & kCommandEnable) != 0;
  f.shutdown = (flags & kCommandShutdown) != 0;
  f.via_ring = (flags & kCommandViaRing) != 0;
  f.mode = static_cast<DriveModeCode>(mode);
  out = f;
  return DecodeStatus::kOk;
}

DecodeStatus Decode(std::span<const std::byte> bytes, SampleFrame& out) noexcept {
  FrameHeader h;
  if (const DecodeStatus s = DecodeAs(bytes, FrameType::kSample, h); s != DecodeStatus::kOk) {
    return s;
  }
  Reader r(bytes.subspan(kFrameHeaderBytes));
  SampleFrame f;
  f.sequence = h.sequence;
  f.command_sequence = r.U64();
  f.measured.t_s = r.F64();
  f.measured.i_A = ReadPhases(r);
  f.measured.omega_rad_s = r.F64();
  f.measured.theta_rad = r.F64();
  f.truth.i_A = ReadPhases(r);
  f.truth.omega_rad_s = r.F64();
  f.truth.theta_rad = r.F64();
  f.tau_load_Nm = r.F64();
  f.u_V = ReadPhases(r);
  f.status = r.U32();
  f.flags = r.U8();
  const bool pad_ok = r.Zeros(3);
  if ((f.status & ~kStatusFaultMask) != 0 || (f.flags & ~kSampleFlagsMask) != 0 || !pad_ok) {
    return DecodeStatus::kBadField;
  }
  f.service_ns = r.I64();
  f.overruns = r.U64();
  f.stall_ns = r.I64();
  f.stalls_absorbed = r.U64();
  if (f.stall_ns < 0 || ((f.flags & kSampleAfterStall) == 0 && f.stall_ns != 0)) {
    return DecodeStatus::kBadField;
  }
  out = f;
  return DecodeStatus::kOk;
}

}  // namespace bldc::wire
