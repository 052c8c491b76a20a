#include "bldc/server/command_validation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace bldc::server {
namespace {

using Msg = bldc_lcm::drive_command_t;

Msg Make(std::int8_t command, std::int64_t seq) {
  Msg m{};
  m.utime = 1;
  m.seq = seq;
  m.command = command;
  return m;
}

TEST(ValidateCommand, AcceptsATimedIdentificationAndCarriesItsDurations) {
  Msg m = Make(Msg::START_IDENTIFICATION, 1);
  m.identification_s = 0.05;
  m.control_s = 1.0;
  const ValidatedCommand v = ValidateCommand(m, CommandLimits{}, -1);
  ASSERT_TRUE(v.accepted) << v.reason;
  EXPECT_EQ(v.command.type, core::CommandType::kStartIdentification);
  EXPECT_EQ(v.command.identification_s, 0.05);
  EXPECT_EQ(v.command.control_s, 1.0);
  EXPECT_EQ(v.command.seq, 1);
}

TEST(ValidateCommand, RejectsAnUnknownCommandNamingIt) {
  const ValidatedCommand v = ValidateCommand(Make(42, 1), CommandLimits{}, -1);
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.reason.find("unknown command 42"), std::string::npos);
}

TEST(ValidateCommand, RejectsAReplayedOrStaleSequenceNumber) {
  const ValidatedCommand v = ValidateCommand(Make(Msg::STOP, 5), CommandLimits{}, 5);
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.reason.find("seq 5"), std::string::npos);
  EXPECT_TRUE(ValidateCommand(Make(Msg::STOP, 6), CommandLimits{}, 5).accepted);
}

TEST(ValidateCommand, RejectsOutOfRangeAndNonFiniteValues) {
  Msg m = Make(Msg::START_IDENTIFICATION, 1);
  m.identification_s = 5.0;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("identification_s"),
            std::string::npos);
  m.identification_s = NAN;
  EXPECT_FALSE(ValidateCommand(m, CommandLimits{}, -1).accepted);
  m = Make(Msg::START_CONTROL, 1);
  m.control_s = -1.0;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("control_s"), std::string::npos);
  m = Make(Msg::SET_REFERENCE, 1);
  m.reference_kind = Msg::REFERENCE_CONSTANT;
  m.omega_ref_rad_s = 1e4;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("omega_ref_rad_s"),
            std::string::npos);
  m.omega_ref_rad_s = INFINITY;
  EXPECT_FALSE(ValidateCommand(m, CommandLimits{}, -1).accepted);
  m.reference_kind = 9;
  m.omega_ref_rad_s = 10.0;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("reference_kind 9"),
            std::string::npos);
  m.reference_kind = 0;
  EXPECT_FALSE(ValidateCommand(m, CommandLimits{}, -1).accepted);
}

TEST(ValidateCommand, AcceptsAConstantReferenceWithinTheSpeedLimit) {
  Msg m = Make(Msg::SET_REFERENCE, 1);
  m.reference_kind = Msg::REFERENCE_CONSTANT;
  m.omega_ref_rad_s = -150.0;
  const ValidatedCommand v = ValidateCommand(m, CommandLimits{}, -1);
  ASSERT_TRUE(v.accepted) << v.reason;
  EXPECT_TRUE(v.command.has_reference);
  EXPECT_EQ(v.command.reference.kind, core::ReferenceKind::kConstant);
  EXPECT_EQ(v.command.reference.constant_rad_s, -150.0);
}

constexpr std::int64_t kT0 = 1'800'000'000'000'000;  // some CLOCK_REALTIME [us]

Msg Stamped(std::int8_t command, std::int64_t seq, std::int64_t utime) {
  Msg m = Make(command, seq);
  m.utime = utime;
  return m;
}

/// Admit, then ValidateCommand, then Gate: what the publisher thread does.
ValidatedCommand Through(CommandGate& gate, const Msg& m, std::int64_t now_us,
                         std::int64_t last_seq = -1) {
  if (std::string why = gate.Admit(m, now_us); !why.empty()) {
    return ValidatedCommand{false, why, {}, CommandAction::kForward};
  }
  return gate.Gate(ValidateCommand(m, CommandLimits{}, last_seq), now_us);
}

TEST(CommandGate, EnergisingCommandsNeedAnArmWithinItsWindow) {
  CommandGate gate{CommandLimits{}};  // 30 s window
  Msg start = Stamped(Msg::START_IDENTIFICATION, 1, kT0);
  start.identification_s = 0.05;
  ValidatedCommand v = Through(gate, start, kT0);
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.reason.find("not armed"), std::string::npos) << v.reason;
  // STOP and CLEAR_FAULT never need arming: they make things safer.
  EXPECT_TRUE(Through(gate, Stamped(Msg::STOP, 2, kT0), kT0).accepted);
  EXPECT_TRUE(Through(gate, Stamped(Msg::CLEAR_FAULT, 3, kT0), kT0).accepted);

  v = Through(gate, Stamped(Msg::ARM, 4, kT0), kT0);
  ASSERT_TRUE(v.accepted);
  EXPECT_EQ(v.action, CommandAction::kArm);
  const std::int64_t t1 = kT0 + 29'000'000;
  start.seq = 5;
  start.utime = t1;
  EXPECT_TRUE(Through(gate, start, t1).accepted);
  // The window expires.
  const std::int64_t t2 = kT0 + 31'000'000;
  start.seq = 6;
  start.utime = t2;
  EXPECT_FALSE(Through(gate, start, t2).accepted);
  // DISARM ends it at once and stops the motor.
  ASSERT_TRUE(Through(gate, Stamped(Msg::ARM, 7, t2), t2).accepted);
  v = Through(gate, Stamped(Msg::DISARM, 8, t2), t2);
  ASSERT_TRUE(v.accepted);
  EXPECT_EQ(v.action, CommandAction::kDisarm);
  EXPECT_EQ(v.command.type, core::CommandType::kStop);
  Msg ref = Stamped(Msg::SET_REFERENCE, 9, t2);
  ref.reference_kind = Msg::REFERENCE_PAPER;
  EXPECT_FALSE(Through(gate, ref, t2).accepted);
}

TEST(CommandGate, ExpiredAndFutureCommandsAreRejected) {
  CommandGate gate{CommandLimits{}};  // ±1 s
  EXPECT_TRUE(gate.Admit(Stamped(Msg::STOP, 1, kT0 - 900'000), kT0).empty());
  EXPECT_NE(gate.Admit(Stamped(Msg::STOP, 2, kT0 - 1'100'000), kT0).find("expired"),
            std::string::npos);
  EXPECT_NE(gate.Admit(Stamped(Msg::STOP, 3, kT0 + 5'000'000), kT0).find("expired"),
            std::string::npos);
}

// Found by test/fuzz/drive_command_fuzz (UBSan): now − utime overflowed int64 for a utime
// near either end of its range.
TEST(CommandGate, AUtimeAtEitherEndOfItsRangeIsExpiredNotAnOverflow) {
  CommandGate gate{CommandLimits{}};
  constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  EXPECT_NE(gate.Admit(Stamped(Msg::STOP, 1, kMin), kT0).find("expired"), std::string::npos);
  EXPECT_NE(gate.Admit(Stamped(Msg::STOP, 2, kMax), kT0).find("expired"), std::string::npos);
  EXPECT_NE(gate.Admit(Stamped(Msg::STOP, 3, kMax), -kT0).find("expired"), std::string::npos);
}

TEST(CommandGate, TheRateLimitAllowsABurstThenTheRate) {
  CommandLimits limits;  // 20/s, burst 10
  CommandGate gate{limits};
  int admitted = 0;
  for (int k = 0; k < 30; ++k) admitted += gate.Admit(Stamped(Msg::STOP, k, kT0), kT0).empty();
  EXPECT_EQ(admitted, 10);
  // 0.5 s later: 10 more tokens.
  admitted = 0;
  for (int k = 0; k < 30; ++k) {
    admitted += gate.Admit(Stamped(Msg::STOP, k, kT0 + 500'000), kT0 + 500'000).empty();
  }
  EXPECT_EQ(admitted, 10);
}

TEST(CommandGate, ArmingCanBeTurnedOffForATrustedBench) {
  CommandLimits limits;
  limits.arm_window_s = 0.0;
  CommandGate gate{limits};
  Msg start = Stamped(Msg::START_CONTROL, 1, kT0);
  EXPECT_TRUE(gate.Gate(ValidateCommand(start, limits, -1), kT0).accepted);
}

TEST(CommandLimits, BadLimitsAreNamed) {
  CommandLimits l;
  l.rate_limit_per_s = 0.0;
  EXPECT_NE(ValidateCommandLimits(l).find("rate_limit_per_s"), std::string::npos);
  l = CommandLimits{};
  l.burst = 0;
  EXPECT_NE(ValidateCommandLimits(l).find("burst"), std::string::npos);
  EXPECT_TRUE(ValidateCommandLimits(CommandLimits{}).empty());
}

}  // namespace
}  // namespace bldc::server
