// The fault texts rendered from the core's table: the published reasons (their wording is part
// of drive_status_t and the summary), and docs/faults.md for any configuration.
#include "bldc/server/fault_text.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "bldc/config/config_file.hpp"
#include "bldc/core/identified_params.hpp"
#include "bldc/server/config_keys.hpp"

namespace bldc::server {
namespace {

using core::Fault;
using core::FaultCode;

std::string Reason(FaultCode code, double value) {
  FaultSettings s;
  s.controller.max_missed_samples = 20;
  return DescribeFault(Fault{code, value, 0}, s);
}

TEST(DescribeFault, GivesEachFaultItsReasonWithTheTrippingValueAndTheLimit) {
  EXPECT_EQ(Reason(FaultCode::kNone, 0), "no fault");
  EXPECT_EQ(Reason(static_cast<FaultCode>(999), 0), "unknown fault");
  EXPECT_EQ(Reason(FaultCode::kLinkLost, 0),
            "link to the power stage lost (peer closed or link error)");
  EXPECT_EQ(Reason(FaultCode::kFeedbackTimeout, 21), "no fresh sample for 21 periods (limit 20)");
  EXPECT_EQ(Reason(FaultCode::kProtocolError, 0),
            "malformed or out-of-sequence frame from the power stage");
  EXPECT_EQ(Reason(FaultCode::kPeerFault, 10), "the power stage reports a fault (status bits 0xa)");
  EXPECT_EQ(Reason(FaultCode::kBusOff, 0), "the CAN controller is bus-off");
  EXPECT_EQ(Reason(FaultCode::kE2eFailure, 3),
            "consecutive frames from the inverter rejected by the end-to-end check");
  EXPECT_EQ(Reason(FaultCode::kNonFiniteMeasurement, std::numeric_limits<double>::infinity()),
            "non-finite measurement (inf)");
  EXPECT_EQ(Reason(FaultCode::kOverCurrent, 17.25),
            "phase current 17.250 A beyond the trip level 15.000 A");
  EXPECT_EQ(Reason(FaultCode::kOverSpeed, 1234.56),
            "speed 1234.6 rad/s beyond the trip level 1000.0 rad/s");
  EXPECT_EQ(Reason(FaultCode::kStuckMeasurement, 10),
            "measurement frozen for 10 samples while driving");
  EXPECT_EQ(Reason(FaultCode::kVoltageCommandOutOfRange, 250.5),
            "computed phase voltage 250.5 V beyond the bus limit 200 V (not sent)");
  EXPECT_EQ(
      Reason(FaultCode::kIdentificationImplausible,
             static_cast<double>(static_cast<int>(core::PlausibilityStatus::kNotConditioned))),
      "identification result refused: " +
          std::string(core::ToString(core::PlausibilityStatus::kNotConditioned)));
  EXPECT_EQ(Reason(FaultCode::kIdentificationInterrupted, 4),
            "identification interrupted 4 times by an open bridge (late set-points coasted; "
            "limit 3 restarts)");
  EXPECT_EQ(Reason(FaultCode::kOverrunBurst, 51),
            "51 of 1000 cycles woke a period or more late (limit 50)");
}

TEST(DescribeFault, ReadsTheLimitsOfTheRunningConfiguration) {
  DriveServerConfig cfg;
  cfg.controller.over_current_trip_A = 12.5;
  cfg.controller.max_late_cycles_per_block = 7;
  const FaultSettings s = FaultSettingsOf(cfg);
  EXPECT_EQ(DescribeFault(Fault{FaultCode::kOverCurrent, 13.0, 0}, s),
            "phase current 13.000 A beyond the trip level 12.500 A");
  EXPECT_EQ(DescribeFault(Fault{FaultCode::kOverrunBurst, 8, 0}, s),
            "8 of 1000 cycles woke a period or more late (limit 7)");
}

TEST(FaultTableMarkdown, HasOneRowPerFaultWithEveryPlaceholderRendered) {
  const std::string md = FaultTableMarkdown(FaultSettings{});
  for (const core::FaultInfo& f : core::FaultTable()) {
    const std::string row =
        "| " + std::to_string(static_cast<int>(f.code)) + " | `" + std::string(f.name) + "` | ";
    EXPECT_NE(md.find(row), std::string::npos) << f.name;
  }
  EXPECT_EQ(md.find('{'), std::string::npos) << md;
  EXPECT_EQ(md.find('}'), std::string::npos) << md;
}

TEST(FaultTableMarkdown, NamesEachSettingByItsKeyWithTheEffectiveValue) {
  FaultSettings s;
  s.controller.over_current_trip_A = 12.0;
  s.controller.max_missed_samples = 42;
  s.lockstep_timeout_s = 0.5;
  s.can_watchdog_ms = 250.0;
  const std::string md = FaultTableMarkdown(s);
  EXPECT_NE(md.find("`limits.over_current_trip_A` (12 A)"), std::string::npos) << md;
  EXPECT_NE(md.find("`loop.drive.max_missed` (42)"), std::string::npos) << md;
  EXPECT_NE(md.find("`loop.drive.lockstep_timeout_ms` (500 ms)"), std::string::npos) << md;
  EXPECT_NE(md.find("`driver.can.watchdog_ms` (250 ms)"), std::string::npos) << md;
  EXPECT_NE(md.find("`loop.drive.max_late_per_block` (50)"), std::string::npos) << md;
}

TEST(FaultTableMarkdown, EveryKeyItNamesIsAKeyOfTheConfigurationSchema) {
  namespace keys = config_keys;
  for (const std::string_view key :
       {keys::kMaxMissed, keys::kLockstepTimeout, keys::kOverCurrentTrip, keys::kOverSpeedTrip,
        keys::kCurrentLimit, keys::kPhaseVoltageLimit, keys::kCanWatchdog, keys::kCanMaxE2eFailures,
        keys::kPlantHoldPeriods, keys::kMaxLatePerBlock, keys::kMaxRelativeSigma}) {
    EXPECT_TRUE(config::IsKey(key)) << key;
  }
  EXPECT_FALSE(config::IsKey("loop.drive.no_such_key"));
}

TEST(FaultTableMarkdown, NamesASettingItDoesNotKnowByItsKeyAlone) {
  const std::string md = FaultTableMarkdown(FaultSettings{});
  EXPECT_NE(md.find("`driver.can.max_e2e_failures` consecutive"), std::string::npos) << md;
  EXPECT_NE(md.find("`plant.hold_periods`)"), std::string::npos) << md;
}

}  // namespace
}  // namespace bldc::server
