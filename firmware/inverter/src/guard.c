#include "bldc_inv/guard.h"

void bldc_inv_guard_init(bldc_inv_guard* g, const bldc_inv_guard_config* config) {
  g->config = *config;
  g->counters = (bldc_inv_guard_counters){0u, 0u, 0u, 0u, 0u, 0u};
  g->last_setpoint_ns = 0;
  g->held_age_periods = 0;
  g->watchdog_armed = false;
  g->watchdog_tripped = false;
  g->watchdog_unreported = false;
  g->over_current = false;
  g->coasting = false;
  g->trip_current_f32_A = (float)config->trip_current_A;
}

bldc_inv_guard_verdict bldc_inv_guard_setpoint(bldc_inv_guard* g, bool enable, int64_t age_periods,
                                               int64_t now_ns) {
  const uint32_t hold = g->config.hold_periods;
  /* Switching off is always timely: only a set-point that drives the bridge can be stale. */
  if (enable && (age_periods < 0 || (hold > 0u && age_periods >= (int64_t)hold))) {
    ++g->counters.stale_setpoints;
    return BLDC_INV_GUARD_STALE;
  }
  ++g->counters.setpoints;
  g->last_setpoint_ns = now_ns;
  g->held_age_periods = age_periods;
  g->coasting = false;
  g->watchdog_armed = g->config.watchdog_ns > 0;
  g->watchdog_tripped = false;
  return enable && !g->over_current ? BLDC_INV_GUARD_CLOSE : BLDC_INV_GUARD_OPEN;
}

bool bldc_inv_guard_check_watchdog(bldc_inv_guard* g, int64_t now_ns) {
  if (!g->watchdog_armed || g->watchdog_tripped ||
      now_ns - g->last_setpoint_ns <= g->config.watchdog_ns) {
    return false;
  }
  g->watchdog_tripped = true;
  g->watchdog_unreported = true;
  ++g->counters.watchdog_trips;
  return true;
}

void bldc_inv_guard_excuse_ns(bldc_inv_guard* g, int64_t stall_ns) {
  if (g->watchdog_armed && !g->watchdog_tripped && stall_ns > 0) g->last_setpoint_ns += stall_ns;
}

int64_t bldc_inv_guard_watchdog_deadline_ns(const bldc_inv_guard* g) {
  if (!g->watchdog_armed || g->watchdog_tripped) return INT64_MAX;
  return g->last_setpoint_ns + g->config.watchdog_ns + 1;
}

void bldc_inv_guard_period(bldc_inv_guard* g) {
  if (g->held_age_periods < INT64_MAX) ++g->held_age_periods;
  if (g->coasting) ++g->counters.coast_periods;
}

bool bldc_inv_guard_check_lifetime(bldc_inv_guard* g, bool bridge_closed) {
  const uint32_t hold = g->config.hold_periods;
  if (hold == 0u || !bridge_closed || g->held_age_periods < (int64_t)hold) return false;
  g->coasting = true;
  ++g->counters.coast_events;
  return true;
}

/* The trip rule, in the precision of the currents and the trip given: off unless the trip is
 * above 0; any i_k above it or below its negative latches, counted once. */
#define CHECK_CURRENT(g, i_A, trip)                                            \
  do {                                                                         \
    if ((trip) > 0 && !(g)->over_current) {                                    \
      for (int k = 0; k < 3; ++k) {                                            \
        if ((i_A)[k] > (trip) || (i_A)[k] < -(trip)) (g)->over_current = true; \
      }                                                                        \
      if ((g)->over_current) ++(g)->counters.over_current_trips;               \
    }                                                                          \
  } while (0)

bool bldc_inv_guard_check_current_f32(bldc_inv_guard* g, const float i_A[3]) {
  CHECK_CURRENT(g, i_A, g->trip_current_f32_A);
  return g->over_current;
}

bool bldc_inv_guard_check_current_f64(bldc_inv_guard* g, const double i_A[3]) {
  CHECK_CURRENT(g, i_A, g->config.trip_current_A);
  return g->over_current;
}

void bldc_inv_guard_reported(bldc_inv_guard* g) { g->watchdog_unreported = false; }

void bldc_inv_guard_clear_latch(bldc_inv_guard* g) { g->over_current = false; }

void bldc_inv_guard_reset(bldc_inv_guard* g) {
  g->watchdog_armed = false;
  g->watchdog_tripped = false;
  g->over_current = false;
  g->held_age_periods = 0;
  g->coasting = false;
}
