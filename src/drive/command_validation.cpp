#include "bldc/drive/command_validation.hpp"

#include <cmath>

#include <fmt/core.h>

namespace bldc::drive {

namespace {
ValidatedCommand Reject(std::string reason) { return ValidatedCommand{false, std::move(reason), {}}; }

bool ParseReference(const bldc_lcm::drive_command_t& m, const CommandLimits& limits,
                    core::DriveCommand& out, std::string& reason) {
  using T = bldc_lcm::drive_command_t;
  if (m.reference_kind == 0) return true;  // none given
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
    case T::START_CONTROL: cmd.type = core::CommandType::kStartControl; break;
    case T::SET_REFERENCE:
      cmd.type = core::CommandType::kSetReference;
      if (m.reference_kind == 0) return Reject("SET_REFERENCE needs a reference_kind");
      break;
    case T::STOP: cmd.type = core::CommandType::kStop; break;
    case T::CLEAR_FAULT: cmd.type = core::CommandType::kClearFault; break;
    default: return Reject(fmt::format("unknown command {}", m.command));
  }
  if (cmd.type == core::CommandType::kStartIdentification ||
      cmd.type == core::CommandType::kStartControl) {
    if (!std::isfinite(m.control_s) || m.control_s < 0.0 || m.control_s > limits.max_control_s) {
      return Reject(fmt::format("control_s must be in [0, {}] s, got {}", limits.max_control_s,
                                m.control_s));
    }
    cmd.control_s = m.control_s;
  }
  if (cmd.type == core::CommandType::kStartControl ||
      cmd.type == core::CommandType::kSetReference) {
    if (!ParseReference(m, limits, cmd, reason)) return Reject(reason);
  }
  return ValidatedCommand{true, {}, cmd};
}

}  // namespace bldc::drive
