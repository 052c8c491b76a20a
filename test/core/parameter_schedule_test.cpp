#include "bldc/core/parameter_schedule.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "bldc/core/reference.hpp"

namespace bldc::core {
namespace {

ParameterChange Step(ScheduledParam p, double t_s, double to) {
  return {p, ChangeKind::kStep, t_s, t_s, to};
}
ParameterChange Ramp(ScheduledParam p, double from_s, double to_s, double to) {
  return {p, ChangeKind::kRamp, from_s, to_s, to};
}

TEST(ParameterSchedule, GivesTheNominalBeforeTheFirstChangeAndEachValueAfter) {
  ParameterSchedule s;
  s.changes = {Ramp(ScheduledParam::kRs, 0.2, 1.2, 1.3), Step(ScheduledParam::kJ, 0.5, 1.5),
               Step(ScheduledParam::kRs, 1.5, 1.0), Ramp(ScheduledParam::kLoad, 0.3, 0.4, 0.02)};
  const MotorParams nominal = PaperMotor();
  const MotorParams at0 = s.ParamsAt(nominal, 0.1);
  EXPECT_EQ(at0.Rs_Ohm, nominal.Rs_Ohm);
  EXPECT_EQ(at0.J_kgm2, nominal.J_kgm2);
  EXPECT_DOUBLE_EQ(s.ValueAt(ScheduledParam::kRs, 0.7), 1.15) << "half-way up the ramp";
  EXPECT_DOUBLE_EQ(s.ValueAt(ScheduledParam::kRs, 1.3), 1.3) << "held after the ramp";
  EXPECT_EQ(s.ValueAt(ScheduledParam::kRs, 1.5), 1.0) << "a step acts at its time";
  EXPECT_EQ(s.ValueAt(ScheduledParam::kJ, 0.4999), 1.0);
  EXPECT_EQ(s.ValueAt(ScheduledParam::kJ, 0.5), 1.5);
  EXPECT_EQ(s.ParamsAt(nominal, 0.6).J_kgm2, 1.5 * nominal.J_kgm2);
  EXPECT_EQ(s.ValueAt(ScheduledParam::kL, 2.0), 1.0) << "unscheduled";
  EXPECT_EQ(s.LoadAt(0.0), 0.0) << "the load starts from no added torque";
  EXPECT_DOUBLE_EQ(s.LoadAt(0.35), 0.01);
  EXPECT_DOUBLE_EQ(s.LoadAt(9.0), 0.02);
}

TEST(ParameterSchedule, ARampStartsFromTheValueAnEarlierStepLeft) {
  ParameterSchedule s;
  s.changes = {Step(ScheduledParam::kEp, 0.1, 0.9), Ramp(ScheduledParam::kEp, 0.2, 0.4, 1.1)};
  EXPECT_DOUBLE_EQ(s.ValueAt(ScheduledParam::kEp, 0.3), 1.0);
  // Steps taken as at one time, ramps at another (a plant segment starting at a step).
  EXPECT_EQ(s.ValueAt(ScheduledParam::kEp, 0.09, 0.1), 0.9);
}

TEST(ParameterSchedule, NamesEveryBreakAsTheNextSegmentBoundary) {
  ParameterSchedule s;
  s.changes = {Ramp(ScheduledParam::kRs, 0.2, 1.2, 1.3), Step(ScheduledParam::kJ, 0.5, 1.5)};
  EXPECT_EQ(s.NextBreakAfter(0.0), 0.2);
  EXPECT_EQ(s.NextBreakAfter(0.2), 0.5);
  EXPECT_EQ(s.NextBreakAfter(0.5), 1.2);
  EXPECT_EQ(s.NextBreakAfter(1.2), std::numeric_limits<double>::infinity());
  EXPECT_EQ(s.MaxFactors().Rs_Ohm, 1.3);
  EXPECT_EQ(s.MinFactors().Rs_Ohm, 1.0);
  EXPECT_EQ(s.MaxFactors().J_kgm2, 1.5);
}

TEST(ParameterSchedule, RefusesBadChangesNamingTheFieldAndTheRule) {
  const auto refused = [](std::vector<ParameterChange> changes) {
    return ValidateParameterSchedule(ParameterSchedule{std::move(changes)}).Message();
  };
  EXPECT_EQ(refused({Ramp(ScheduledParam::kRs, 0.2, 1.2, 1.3)}), "");
  EXPECT_EQ(refused({Ramp(ScheduledParam::kRs, 0.5, 0.5, 1.3)}),
            "changes[0].end_s must be finite and after start_s = 0.5 (a ramp), got 0.5");
  EXPECT_EQ(refused({Step(ScheduledParam::kRs, -1.0, 1.3)}),
            "changes[0].start_s must be finite and >= 0, got -1");
  EXPECT_EQ(refused({Step(ScheduledParam::kJ, 1.0, 0.0)}),
            "changes[0].to must be finite and > 0 (a factor of the nominal J_kgm2), got 0");
  EXPECT_EQ(refused({Step(ScheduledParam::kLoad, 1.0, -0.02)}), "") << "a torque may be negative";
  EXPECT_EQ(refused({{ScheduledParam::kL, ChangeKind::kStep, 1.0, 2.0, 1.1}}),
            "changes[0].end_s is for ramps: a step acts at start_s = 1, got 2");
  EXPECT_EQ(refused({Ramp(ScheduledParam::kRs, 0.2, 1.2, 1.3), Step(ScheduledParam::kJ, 0.5, 2.0),
                     Step(ScheduledParam::kRs, 1.0, 1.0)}),
            "changes[2].start_s = 1 is before the end of changes[0] of Rs_Ohm at 1.2 s (the "
            "changes of one parameter are in time order and do not overlap)");
}

TEST(ParameterSchedule, ParsesTheNamesItPrints) {
  for (int k = 0; k < kScheduledParamCount; ++k) {
    const auto p = static_cast<ScheduledParam>(k);
    EXPECT_EQ(ParseScheduledParam(ToString(p)), p);
  }
  EXPECT_EQ(ParseChangeKind("ramp"), ChangeKind::kRamp);
  EXPECT_EQ(ParseChangeKind("Ramp"), std::nullopt);
  EXPECT_EQ(ParseScheduledParam("Rs"), std::nullopt);
}

TEST(RepeatedReference, StartsThePapersTrajectoryOverEveryRepeatPeriod) {
  ReferenceConfig r;
  r.repeat_s = 1.0;
  EXPECT_TRUE(ValidateReference(r).empty());
  for (const double t : {0.1, 0.3, 0.77}) {
    const ReferenceSample once = EvaluateReference(r, t);
    const ReferenceSample again = EvaluateReference(r, t + 2.0);
    EXPECT_NEAR(again.omega_rad_s, once.omega_rad_s, 1e-9) << t;
    EXPECT_NEAR(again.domega_rad_s2, once.domega_rad_s2, 1e-6) << t;
  }
  EXPECT_EQ(EvaluateReference(r, 1.0).omega_rad_s, r.paper.step1_rad_s) << "the restart: a step";
  ReferenceConfig once;
  EXPECT_NE(EvaluateReference(once, 1.1).omega_rad_s, r.paper.step1_rad_s);
  r.repeat_s = 0.4;
  EXPECT_EQ(ValidateReference(r).field(), "reference.repeat_s");
}

}  // namespace
}  // namespace bldc::core
