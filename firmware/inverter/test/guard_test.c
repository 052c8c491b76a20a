/* The guard's unit tests: the protections' rules alone, in the ns and periods both transports
 * feed them. Built for the host and for the Cortex-M4F image. */

#include "bldc_inv/guard.h"

#include "check.h"

#define MS_NS 1000000

static bldc_inv_guard make(uint32_t hold_periods, int64_t watchdog_ns, double trip_current_A) {
  bldc_inv_guard_config c;
  c.hold_periods = hold_periods;
  c.watchdog_ns = watchdog_ns;
  c.trip_current_A = trip_current_A;
  bldc_inv_guard g;
  bldc_inv_guard_init(&g, &c);
  return g;
}

static void test_only_an_enabling_set_point_older_than_its_lifetime_is_stale(void) {
  bldc_inv_guard g = make(3u, 0, 0.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, 2, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(bldc_inv_guard_setpoint(&g, true, 3, 0) == BLDC_INV_GUARD_STALE);
  CHECK(bldc_inv_guard_setpoint(&g, true, -1, 0) == BLDC_INV_GUARD_STALE); /* not sampled yet */
  CHECK(bldc_inv_guard_setpoint(&g, false, 1000000, 0) == BLDC_INV_GUARD_OPEN);
  CHECK(bldc_inv_guard_setpoint(&g, false, -5, 0) == BLDC_INV_GUARD_OPEN);
  const bldc_inv_guard_counters* n = bldc_inv_guard_get_counters(&g);
  CHECK(n->setpoints == 3u && n->stale_setpoints == 2u);
  /* Without a lifetime any age is timely, but a set-point from the future never is. */
  g = make(0u, 0, 0.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, 4000000000, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(bldc_inv_guard_setpoint(&g, true, -1, 0) == BLDC_INV_GUARD_STALE);
}

static void test_a_held_set_point_coasts_once_it_outlives_its_lifetime(void) {
  bldc_inv_guard g = make(3u, 0, 0.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, 1, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(!bldc_inv_guard_check_lifetime(&g, true)); /* age 1 */
  bldc_inv_guard_period(&g);
  CHECK(!bldc_inv_guard_check_lifetime(&g, true)); /* age 2 */
  bldc_inv_guard_period(&g);
  CHECK(bldc_inv_guard_check_lifetime(&g, true)); /* age 3: open for the coming period */
  const bldc_inv_guard_counters* n = bldc_inv_guard_get_counters(&g);
  CHECK(n->coast_events == 1u && n->coast_periods == 0u && bldc_inv_guard_coasting(&g));
  bldc_inv_guard_period(&g);
  bldc_inv_guard_period(&g);
  CHECK(!bldc_inv_guard_check_lifetime(&g, false)); /* already open: no second event */
  CHECK(n->coast_events == 1u && n->coast_periods == 2u);
  /* Not a fault: no status bit, and the next set-point ends the coast. */
  CHECK(!bldc_inv_guard_watchdog_bit(&g) && !bldc_inv_guard_over_current(&g));
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, 0) == BLDC_INV_GUARD_CLOSE);
  bldc_inv_guard_period(&g);
  CHECK(!bldc_inv_guard_coasting(&g) && n->coast_periods == 2u);
  /* An open bridge never coasts, and without a lifetime nothing does. */
  bldc_inv_guard_period(&g);
  bldc_inv_guard_period(&g);
  CHECK(!bldc_inv_guard_check_lifetime(&g, false) && n->coast_events == 1u);
  g = make(0u, 0, 0.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, 0) == BLDC_INV_GUARD_CLOSE);
  for (int k = 0; k < 100; ++k) bldc_inv_guard_period(&g);
  CHECK(!bldc_inv_guard_check_lifetime(&g, true));
}

static void test_the_held_age_saturates_instead_of_wrapping(void) {
  bldc_inv_guard g = make(0u, 0, 0.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, INT64_MAX - 1, 0) == BLDC_INV_GUARD_CLOSE);
  bldc_inv_guard_period(&g);
  bldc_inv_guard_period(&g);
  CHECK(g.held_age_periods == INT64_MAX);
}

static void test_the_watchdog_trips_one_ns_after_its_time_and_reports_once(void) {
  bldc_inv_guard g = make(0u, 20 * MS_NS, 0.0);
  CHECK(!bldc_inv_guard_check_watchdog(&g, 1000 * MS_NS)); /* no set-point yet: not armed */
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == INT64_MAX);
  const int64_t t0 = 5 * MS_NS + 7;
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, t0) == BLDC_INV_GUARD_CLOSE);
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == t0 + 20 * MS_NS + 1);
  CHECK(!bldc_inv_guard_check_watchdog(&g, t0 + 20 * MS_NS));
  CHECK(bldc_inv_guard_check_watchdog(&g, t0 + 20 * MS_NS + 1));
  CHECK(!bldc_inv_guard_check_watchdog(&g, t0 + 40 * MS_NS)); /* tripped once */
  CHECK(bldc_inv_guard_watchdog_tripped(&g) && bldc_inv_guard_watchdog_bit(&g));
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == INT64_MAX);
  bldc_inv_guard_reported(&g); /* still tripped: the bit stays */
  CHECK(bldc_inv_guard_watchdog_bit(&g));
  CHECK(bldc_inv_guard_get_counters(&g)->watchdog_trips == 1u);
  /* A set-point re-arms it; a report has carried the bit: it clears. */
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, t0 + 41 * MS_NS) == BLDC_INV_GUARD_CLOSE);
  CHECK(!bldc_inv_guard_watchdog_tripped(&g) && !bldc_inv_guard_watchdog_bit(&g));
  /* Tripped again and re-armed before any report: the bit stays until one has carried it. */
  CHECK(bldc_inv_guard_check_watchdog(&g, t0 + 61 * MS_NS + 1));
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, t0 + 62 * MS_NS) == BLDC_INV_GUARD_CLOSE);
  CHECK(!bldc_inv_guard_watchdog_tripped(&g) && bldc_inv_guard_watchdog_bit(&g));
  bldc_inv_guard_reported(&g);
  CHECK(!bldc_inv_guard_watchdog_bit(&g));
  CHECK(bldc_inv_guard_get_counters(&g)->watchdog_trips == 2u);
}

static void test_a_stale_set_point_does_not_feed_the_watchdog(void) {
  bldc_inv_guard g = make(3u, 10 * MS_NS, 0.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(bldc_inv_guard_setpoint(&g, true, 5, 9 * MS_NS) == BLDC_INV_GUARD_STALE);
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == 10 * MS_NS + 1);
  CHECK(bldc_inv_guard_check_watchdog(&g, 10 * MS_NS + 1));
}

static void test_an_excused_stall_moves_the_deadline_only_while_armed(void) {
  bldc_inv_guard g = make(0u, 10 * MS_NS, 0.0);
  bldc_inv_guard_excuse_ns(&g, 50 * MS_NS); /* not armed: nothing to move */
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, MS_NS) == BLDC_INV_GUARD_CLOSE);
  bldc_inv_guard_excuse_ns(&g, 30 * MS_NS);
  bldc_inv_guard_excuse_ns(&g, -5 * MS_NS); /* not a stall */
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == 41 * MS_NS + 1);
  /* The set-point's time plus the stall may lie ahead of the clock: no trip, not a huge age. */
  CHECK(!bldc_inv_guard_check_watchdog(&g, 20 * MS_NS));
  CHECK(!bldc_inv_guard_check_watchdog(&g, 41 * MS_NS));
  CHECK(bldc_inv_guard_check_watchdog(&g, 41 * MS_NS + 1));
  bldc_inv_guard_excuse_ns(&g, 30 * MS_NS); /* tripped: stays tripped */
  CHECK(bldc_inv_guard_watchdog_tripped(&g));
  g = make(0u, 0, 0.0); /* no watchdog */
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(!bldc_inv_guard_check_watchdog(&g, INT64_MAX));
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == INT64_MAX);
}

static void test_an_over_current_trips_above_the_limit_and_latches(void) {
  bldc_inv_guard g = make(0u, 0, 2.0);
  const double at_limit[3] = {2.0, -2.0, 0.0};
  CHECK(!bldc_inv_guard_check_current_f64(&g, at_limit));
  const double above[3] = {0.0, -2.0000000001, 0.0}; /* unrounded: below a float's resolution */
  CHECK(bldc_inv_guard_check_current_f64(&g, above));
  const double zero[3] = {0.0, 0.0, 0.0};
  CHECK(bldc_inv_guard_check_current_f64(&g, zero)); /* latched */
  CHECK(bldc_inv_guard_check_current_f64(&g, above));
  CHECK(bldc_inv_guard_get_counters(&g)->over_current_trips == 1u);
  CHECK(bldc_inv_guard_over_current(&g));
  /* A set-point is applied but may not close the bridge, a disabling one does not reset. */
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, 0) == BLDC_INV_GUARD_OPEN);
  CHECK(bldc_inv_guard_setpoint(&g, false, 0, 0) == BLDC_INV_GUARD_OPEN);
  CHECK(bldc_inv_guard_over_current(&g));
  bldc_inv_guard_clear_latch(&g); /* the transport's fault reset */
  CHECK(!bldc_inv_guard_check_current_f64(&g, zero));
  CHECK(bldc_inv_guard_setpoint(&g, true, 0, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(bldc_inv_guard_check_current_f64(&g, above));
  CHECK(bldc_inv_guard_get_counters(&g)->over_current_trips == 2u);
}

static void test_float_samples_trip_by_the_same_rule_as_double_ones(void) {
  bldc_inv_guard g = make(0u, 0, 2.5);
  const float at_limit[3] = {2.5f, -2.5f, 0.0f};
  CHECK(!bldc_inv_guard_check_current_f32(&g, at_limit));
  const float above[3] = {0.0f, 0.0f, 2.5000002f}; /* the next float after the trip */
  CHECK(bldc_inv_guard_check_current_f32(&g, above));
  const float zero[3] = {0.0f, 0.0f, 0.0f};
  CHECK(bldc_inv_guard_check_current_f32(&g, zero)); /* latched, either precision */
  const double zero_d[3] = {0.0, 0.0, 0.0};
  CHECK(bldc_inv_guard_check_current_f64(&g, zero_d));
  CHECK(bldc_inv_guard_get_counters(&g)->over_current_trips == 1u);
  bldc_inv_guard_clear_latch(&g);
  const float below[3] = {0.0f, -2.5000002f, 0.0f};
  CHECK(bldc_inv_guard_check_current_f32(&g, below));
  g = make(0u, 0, 0.0); /* no trip */
  const float big[3] = {1e9f, -1e9f, 0.0f};
  CHECK(!bldc_inv_guard_check_current_f32(&g, big));
}

static void test_no_trip_current_and_non_finite_currents_never_trip(void) {
  bldc_inv_guard g = make(0u, 0, 0.0);
  const double big[3] = {1e9, -1e9, 0.0};
  CHECK(!bldc_inv_guard_check_current_f64(&g, big));
  volatile double zero = 0.0;
  g = make(0u, 0, zero / zero); /* NaN: no trip */
  CHECK(!bldc_inv_guard_check_current_f64(&g, big));
  g = make(0u, 0, 2.0);
  const double nan[3] = {zero / zero, zero / zero, zero / zero};
  CHECK(!bldc_inv_guard_check_current_f64(&g, nan));
}

static void test_a_reset_disarms_and_clears_but_keeps_a_pending_report(void) {
  bldc_inv_guard g = make(3u, 10 * MS_NS, 2.0);
  CHECK(bldc_inv_guard_setpoint(&g, true, 2, 0) == BLDC_INV_GUARD_CLOSE);
  CHECK(bldc_inv_guard_check_watchdog(&g, 11 * MS_NS));
  const double above[3] = {3.0, 0.0, 0.0};
  CHECK(bldc_inv_guard_check_current_f64(&g, above));
  bldc_inv_guard_reset(&g);
  CHECK(!bldc_inv_guard_watchdog_tripped(&g) && !bldc_inv_guard_over_current(&g));
  CHECK(bldc_inv_guard_watchdog_bit(&g)); /* the trip has not been reported yet */
  CHECK(bldc_inv_guard_watchdog_deadline_ns(&g) == INT64_MAX);
  CHECK(!bldc_inv_guard_check_watchdog(&g, 100 * MS_NS));
  /* The held age restarts at 0: three more periods before a coast. */
  bldc_inv_guard_period(&g);
  bldc_inv_guard_period(&g);
  CHECK(!bldc_inv_guard_check_lifetime(&g, true));
  bldc_inv_guard_period(&g);
  CHECK(bldc_inv_guard_check_lifetime(&g, true));
  bldc_inv_guard_reported(&g);
  CHECK(!bldc_inv_guard_watchdog_bit(&g));
  const bldc_inv_guard_counters* n = bldc_inv_guard_get_counters(&g);
  CHECK(n->setpoints == 1u && n->watchdog_trips == 1u && n->over_current_trips == 1u);
}

const test_case kGuardTests[] = {
    {"GuardOnlyAnEnablingSetPointOlderThanItsLifetimeIsStale",
     test_only_an_enabling_set_point_older_than_its_lifetime_is_stale},
    {"GuardAHeldSetPointCoastsOnceItOutlivesItsLifetime",
     test_a_held_set_point_coasts_once_it_outlives_its_lifetime},
    {"GuardTheHeldAgeSaturatesInsteadOfWrapping", test_the_held_age_saturates_instead_of_wrapping},
    {"GuardTheWatchdogTripsOneNsAfterItsTimeAndReportsOnce",
     test_the_watchdog_trips_one_ns_after_its_time_and_reports_once},
    {"GuardAStaleSetPointDoesNotFeedTheWatchdog",
     test_a_stale_set_point_does_not_feed_the_watchdog},
    {"GuardAnExcusedStallMovesTheDeadlineOnlyWhileArmed",
     test_an_excused_stall_moves_the_deadline_only_while_armed},
    {"GuardAnOverCurrentTripsAboveTheLimitAndLatches",
     test_an_over_current_trips_above_the_limit_and_latches},
    {"GuardFloatSamplesTripByTheSameRuleAsDoubleOnes",
     test_float_samples_trip_by_the_same_rule_as_double_ones},
    {"GuardNoTripCurrentAndNonFiniteCurrentsNeverTrip",
     test_no_trip_current_and_non_finite_currents_never_trip},
    {"GuardAResetDisarmsAndClearsButKeepsAPendingReport",
     test_a_reset_disarms_and_clears_but_keeps_a_pending_report},
};
const uint32_t kGuardTestCount = sizeof kGuardTests / sizeof kGuardTests[0];
