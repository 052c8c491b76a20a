// Fuzz target: the LCM command path of bldc-drive as its publisher thread runs it
// (CommandIntake's handler): bytes decoded as bldc_lcm::drive_command_t, then
// CommandGate::Admit, ValidateCommand, CommandGate::Gate, with the last accepted seq carried
// from command to command. Input:
//   byte 0       limits: bits pick arm window, max age, rate and burst within bldc-drive's
//                command-line ranges (the config parser has its own target, later);
//   then records [u32 dt_us][u8 n | 0x80 = "prepend the type's hash"][n bytes message].
// Invariants: an accepted command has finite values within the limits and a seq after the last
// accepted one; an energising command is accepted only inside an arm window opened by an
// accepted ARM and not closed by a DISARM; no admitted command is older or newer than the max
// age; the admitted count never beats the token bucket; STOP and CLEAR_FAULT are refused only by
// the rate limit, the age or the seq; every rejection says why.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "bldc/server/command_validation.hpp"
#include "bldc_lcm/drive_command_t.hpp"
#include "fuzz_support.hpp"

namespace bldc::server {
namespace {

using bldc_lcm::drive_command_t;
using fuzz::ByteReader;

// A plausible CLOCK_REALTIME [µs] (2024): the drive's clock, never the sender's.
constexpr std::int64_t kStartUs = 1'700'000'000'000'000;

CommandLimits LimitsFrom(std::uint8_t bits) {
  CommandLimits l;
  constexpr double kArmWindows[] = {30.0, 0.0, 0.5, 86400.0};
  constexpr double kMaxAges[] = {1.0, 0.0, 0.001, 3600.0};
  constexpr double kRates[] = {20.0, 0.1, 10000.0, 1.0};
  l.arm_window_s = kArmWindows[bits & 3u];
  l.max_age_s = kMaxAges[(bits >> 2) & 3u];
  l.rate_limit_per_s = kRates[(bits >> 4) & 3u];
  l.burst = (bits & 0x40u) != 0 ? 1 : 10;
  BLDC_FUZZ_CHECK(ValidateCommandLimits(l).empty());
  return l;
}

bool InRange(double v, double hi) { return std::isfinite(v) && v >= 0.0 && v <= hi; }

/// The checks every accepted, validated command must pass.
void CheckAccepted(const ValidatedCommand& v, const drive_command_t& m, const CommandLimits& l,
                   std::int64_t last_seq) {
  BLDC_FUZZ_CHECK(v.reason.empty());
  BLDC_FUZZ_CHECK(m.seq > last_seq);
  const core::DriveCommand& c = v.command;
  BLDC_FUZZ_CHECK(c.seq == m.seq);
  BLDC_FUZZ_CHECK(InRange(c.identification_s, l.max_identification_s));
  BLDC_FUZZ_CHECK(InRange(c.control_s, l.max_control_s));
  if (c.has_reference && c.reference.kind == core::ReferenceKind::kConstant) {
    BLDC_FUZZ_CHECK(std::isfinite(c.reference.constant_rad_s) &&
                    std::abs(c.reference.constant_rad_s) <= l.max_speed_rad_s);
  }
  switch (m.command) {
    case drive_command_t::START_IDENTIFICATION:
      BLDC_FUZZ_CHECK(c.type == core::CommandType::kStartIdentification);
      break;
    case drive_command_t::START_CONTROL:
      BLDC_FUZZ_CHECK(c.type == core::CommandType::kStartControl);
      break;
    case drive_command_t::SET_REFERENCE:
      BLDC_FUZZ_CHECK(c.type == core::CommandType::kSetReference && c.has_reference);
      break;
    case drive_command_t::STOP:
    case drive_command_t::DISARM:
      BLDC_FUZZ_CHECK(c.type == core::CommandType::kStop);
      break;
    case drive_command_t::CLEAR_FAULT:
      BLDC_FUZZ_CHECK(c.type == core::CommandType::kClearFault);
      break;
    case drive_command_t::ARM:
      BLDC_FUZZ_CHECK(v.action == CommandAction::kArm);
      break;
    default:
      BLDC_FUZZ_FAIL("an unknown command was accepted");
  }
}

}  // namespace
}  // namespace bldc::server

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bldc::server;
  ByteReader in(data, size);
  const CommandLimits limits = LimitsFrom(in.Take<std::uint8_t>());
  CommandGate gate(limits);
  std::int64_t now_us = kStartUs;
  std::int64_t last_seq = -1;
  std::int64_t armed_until_us = 0;  // the model: an accepted ARM opens, DISARM closes
  double admitted = 0.0;

  while (!in.Empty()) {
    now_us += in.Take<std::uint32_t>();
    const auto n_and_flag = in.Take<std::uint8_t>();
    std::uint8_t buf[8 + 128] = {};
    int len = 0;
    if ((n_and_flag & 0x80u) != 0) {
      const std::int64_t hash = drive_command_t::getHash();
      for (int k = 0; k < 8; ++k) buf[k] = static_cast<std::uint8_t>(hash >> (56 - 8 * k));
      len = 8;
    }
    len += static_cast<int>(in.TakeBytes(buf + len, n_and_flag & 0x7Fu));

    drive_command_t msg{};
    const int used = msg.decode(buf, 0, len);
    if (used < 0) continue;  // LCM drops what does not decode: the handler never sees it
    BLDC_FUZZ_CHECK(used <= len);

    const std::string why = gate.Admit(msg, now_us);
    if (!why.empty()) continue;
    admitted += 1.0;
    BLDC_FUZZ_CHECK(admitted <=
                    limits.burst +
                        limits.rate_limit_per_s * static_cast<double>(now_us - kStartUs) * 1e-6 +
                        1e-6);
    if (limits.max_age_s > 0.0) {
      const double age_s = (static_cast<double>(now_us) - static_cast<double>(msg.utime)) * 1e-6;
      BLDC_FUZZ_CHECK(std::abs(age_s) <= limits.max_age_s * (1.0 + 1e-9));
    }

    const ValidatedCommand checked = ValidateCommand(msg, limits, last_seq);
    if (!checked.accepted) {
      BLDC_FUZZ_CHECK(!checked.reason.empty());
      const bool always =
          msg.command == drive_command_t::STOP || msg.command == drive_command_t::CLEAR_FAULT ||
          msg.command == drive_command_t::ARM || msg.command == drive_command_t::DISARM;
      BLDC_FUZZ_CHECK(!always || msg.seq <= last_seq);
      continue;
    }
    CheckAccepted(checked, msg, limits, last_seq);
    const ValidatedCommand v = gate.Gate(checked, now_us);
    const bool model_armed = limits.arm_window_s == 0.0 || now_us < armed_until_us;
    if (!v.accepted) {
      BLDC_FUZZ_CHECK(!v.reason.empty());
      BLDC_FUZZ_CHECK(Energises(checked.command.type) && !model_armed);
      continue;
    }
    CheckAccepted(v, msg, limits, last_seq);
    if (Energises(v.command.type)) BLDC_FUZZ_CHECK(model_armed);
    BLDC_FUZZ_CHECK(gate.Armed(now_us) == (v.action == CommandAction::kArm || model_armed) ||
                    v.action == CommandAction::kDisarm);
    if (v.action == CommandAction::kArm) {
      armed_until_us = now_us + static_cast<std::int64_t>(limits.arm_window_s * 1e6);
    } else if (v.action == CommandAction::kDisarm) {
      armed_until_us = 0;
      BLDC_FUZZ_CHECK(!gate.Armed(now_us) || limits.arm_window_s == 0.0);
    }
    last_seq = msg.seq;
  }
  return 0;
}
