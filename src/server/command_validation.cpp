#include "bldc/server/command_validation.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace bldc::server {

namespace {
ValidatedCommand Reject(std::string reason) {
  return ValidatedCommand{false, std::move(reason), {}};
}

bool ParseReference(const bldc_lcm::drive_command_t& m, const CommandLimits& limits,
                    core::DriveCommand& out, std::string& reason) {
  using T = bldc_lcm::drive_command_t;
  if (m.reference_kind == T::REFERENCE_NONE) return true;
  if (m.reference_kind == T::REFERENCE_PAPER) {
    out.has_reference = true;
    out.reference.kind = core::ReferenceKind::kPaper;
    return true;
  }
  if (m.reference_kind == T::REFERENCE_CONSTANT) {
    if (!std::isfinite(m.omega_ref_rad_s) || std::abs(m.omega_ref_rad_s) > limits.max_speed_rad_s) {
      reason = fmt::format("omega_ref_rad_s must be finite and within ±{} rad/s, got {}",
                           limits.max_speed_rad_s, m.omega_ref_rad_s);
      return false;
    }
    out.has_reference = true;
    out.reference.kind = core::ReferenceKind::kConstant;
    out.reference.constant_rad_s = m.omega_ref_rad_s;
    return true;
  }
  reason = fmt::format("unknown reference_kind {}", m.reference_kind);
  return false;
}
}  // namespace

ValidatedCommand ValidateCommand(const bldc_lcm::drive_command_t& m, const CommandLimits& limits,
                                 std::int64_t last_seq) {
  using T = bldc_lcm::drive_command_t;
  if (m.seq <= last_seq) {
    return Reject(fmt::format("seq {} is not after the last accepted seq {}", m.seq, last_seq));
  }
  core::DriveCommand cmd;
  cmd.seq = m.seq;
  std::string reason;
  switch (m.command) {
    case T::START_IDENTIFICATION:
      cmd.type = core::CommandType::kStartIdentification;
      if (!std::isfinite(m.identification_s) || m.identification_s < 0.0 ||
          m.identification_s > limits.max_identification_s) {
        return Reject(fmt::format("identification_s must be in [0, {}] s, got {}",
                                  limits.max_identification_s, m.identification_s));
      }
      cmd.identification_s = m.identification_s;
      break;
    case T::START_CONTROL:
      cmd.type = core::CommandType::kStartControl;
      break;
    case T::SET_REFERENCE:
      cmd.type = core::CommandType::kSetReference;
      if (m.reference_kind == T::REFERENCE_NONE) {
        return Reject("SET_REFERENCE needs a reference_kind");
      }
      break;
    case T::STOP:
      cmd.type = core::CommandType::kStop;
      break;
    case T::CLEAR_FAULT:
      cmd.type = core::CommandType::kClearFault;
      break;
    case T::ARM: {
      ValidatedCommand v{true, {}, cmd, CommandAction::kArm};
      return v;
    }
    case T::DISARM: {
      cmd.type = core::CommandType::kStop;
      ValidatedCommand v{true, {}, cmd, CommandAction::kDisarm};
      return v;
    }
    default:
      return Reject(fmt::format("unknown command {}", m.command));
  }
  if (cmd.type == core::CommandType::kStartIdentification ||
      cmd.type == core::CommandType::kStartControl) {
    if (!std::isfinite(m.control_s) || m.control_s < 0.0 || m.control_s > limits.max_control_s) {
      return Reject(
          fmt::format("control_s must be in [0, {}] s, got {}", limits.max_control_s, m.control_s));
    }
    cmd.control_s = m.control_s;
  }
  if (cmd.type == core::CommandType::kStartControl ||
      cmd.type == core::CommandType::kSetReference) {
    if (!ParseReference(m, limits, cmd, reason)) return Reject(reason);
  }
  return ValidatedCommand{true, {}, cmd};
}

std::string ValidateCommandLimits(const CommandLimits& l) {
  const auto bad = [](double v) { return !std::isfinite(v) || v < 0.0; };
  if (bad(l.arm_window_s)) return fmt::format("arm_window_s must be >= 0, got {}", l.arm_window_s);
  if (bad(l.max_age_s)) return fmt::format("max_age_s must be >= 0, got {}", l.max_age_s);
  if (bad(l.rate_limit_per_s) || l.rate_limit_per_s == 0.0) {
    return fmt::format("rate_limit_per_s must be > 0, got {}", l.rate_limit_per_s);
  }
  if (l.burst < 1) return fmt::format("burst must be >= 1, got {}", l.burst);
  return {};
}

bool Energises(core::CommandType type) noexcept {
  return type == core::CommandType::kStartIdentification ||
         type == core::CommandType::kStartControl || type == core::CommandType::kSetReference;
}

CommandGate::CommandGate(const CommandLimits& limits)
    : limits_(limits), tokens_(static_cast<double>(limits.burst)) {}

std::string CommandGate::Admit(const bldc_lcm::drive_command_t& m, std::int64_t now_us) {
  if (last_refill_us_ != 0 && now_us > last_refill_us_) {
    tokens_ = std::min(
        static_cast<double>(limits_.burst),
        tokens_ + limits_.rate_limit_per_s * static_cast<double>(now_us - last_refill_us_) * 1e-6);
  }
  last_refill_us_ = now_us;
  if (tokens_ < 1.0) {
    return fmt::format("rate limit: more than {} commands/s (burst {})", limits_.rate_limit_per_s,
                       limits_.burst);
  }
  tokens_ -= 1.0;
  if (limits_.max_age_s > 0.0) {
    // In double: utime comes off the wire, and now − utime overflows int64 for one near
    // either end of its range (found by test/fuzz/drive_command_fuzz).
    const double age_s = (static_cast<double>(now_us) - static_cast<double>(m.utime)) * 1e-6;
    if (!(std::abs(age_s) <= limits_.max_age_s)) {
      return fmt::format(
          "expired: utime is {:.3f} s from now (limit ±{} s; a replay or a clock "
          "off by that much)",
          -age_s, limits_.max_age_s);
    }
  }
  return {};
}

bool CommandGate::Armed(std::int64_t now_us) const noexcept {
  return limits_.arm_window_s == 0.0 || now_us < armed_until_us_;
}

ValidatedCommand CommandGate::Gate(ValidatedCommand v, std::int64_t now_us) {
  if (!v.accepted) return v;
  switch (v.action) {
    case CommandAction::kArm:
      armed_until_us_ = now_us + static_cast<std::int64_t>(limits_.arm_window_s * 1e6);
      return v;
    case CommandAction::kDisarm:
      armed_until_us_ = 0;
      return v;
    case CommandAction::kForward:
      break;
  }
  if (Energises(v.command.type) && !Armed(now_us)) {
    return ValidatedCommand{
        false,
        fmt::format("not armed: send ARM first (it arms the drive for {} s)", limits_.arm_window_s),
        {},
        CommandAction::kForward};
  }
  return v;
}

}  // namespace bldc::server
