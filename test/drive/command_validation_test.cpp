#include "bldc/drive/command_validation.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace bldc::drive {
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
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("identification_s"), std::string::npos);
  m.identification_s = NAN;
  EXPECT_FALSE(ValidateCommand(m, CommandLimits{}, -1).accepted);
  m = Make(Msg::START_CONTROL, 1);
  m.control_s = -1.0;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("control_s"), std::string::npos);
  m = Make(Msg::SET_REFERENCE, 1);
  m.reference_kind = Msg::REFERENCE_CONSTANT;
  m.omega_ref_rad_s = 1e4;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("omega_ref_rad_s"), std::string::npos);
  m.omega_ref_rad_s = INFINITY;
  EXPECT_FALSE(ValidateCommand(m, CommandLimits{}, -1).accepted);
  m.reference_kind = 9;
  m.omega_ref_rad_s = 10.0;
  EXPECT_NE(ValidateCommand(m, CommandLimits{}, -1).reason.find("reference_kind 9"), std::string::npos);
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

}  // namespace
}  // namespace bldc::drive
