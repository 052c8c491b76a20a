#ifndef BLDC_INV_GUARD_H
#define BLDC_INV_GUARD_H
/* The inverter's protections (docs/inverter_protocol.md), the one implementation of them:
 *   the set-point lifetime: a set-point that drives the bridge may do so over the hold_periods
 *     periods after the sample it was computed from and no longer. One older than that on
 *     arrival is refused (stale); a held one not renewed in time opens the bridge (coast) until
 *     the next usable set-point. Neither latches nor is a status bit.
 *   the command watchdog: once a set-point has arrived, none for longer than watchdog_ns opens
 *     the bridge and sets the watchdog bit until a set-point arrives again; the bit stays set
 *     until a report carrying it has left (bldc_inv_guard_reported), so the drive learns of it.
 *   the over-current trip: |i_k| > trip_current_A opens the bridge and latches until the
 *     transport's fault reset (bldc_inv_guard_clear_latch) or a reset.
 * Rules only: no port, no frames, no bridge. Each call returns what its caller must do with its
 * bridge; the caller adds its own faults (a gate driver's pin, an integrator failure). Two
 * callers: bldc_inv (inverter.c) on the CAN inverter, PowerStage behind the emulator socket.
 *
 * Time: int64 ns of the caller's monotonic clock. The socket path's clock is ns; inverter.c's µs
 * clock times 1000, exact below 2^63 ns (292 years). Ages: in periods, as the caller counts
 * them (a basis period, or a basis time rounded to periods). Currents: in the caller's
 * precision, one rule for both: the firmware's float samples against the trip rounded to
 * float (exact for a float trip, as bldc_inv_config's; no double arithmetic on a
 * single-precision FPU), the emulator's double plant currents against the trip as configured.
 *
 * Portable C11, no heap, no OS: only <stdint.h> and <stdbool.h>. Interrupt context: the
 * caller's (the calls share the guard's state and are not re-entrant). Cost (Cortex-M4F,
 * measured under qemu: docs/inverter_firmware.md): every call is a handful of compares and
 * stores; the float current check 51 instructions when it trips, the double one (soft-float
 * there) 368. Init converts the trip to float (a libgcc call on such an FPU). */

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint32_t hold_periods; /* set-point lifetime [periods]; 0: held until the next */
  int64_t watchdog_ns;   /* no set-point for longer opens the bridge [ns]; <= 0: none */
  double trip_current_A; /* |i_k| above it trips and latches [A]; <= 0 (or NaN): none */
} bldc_inv_guard_config;

/* Counters; 64 bits, so they never wrap in service. */
typedef struct {
  uint64_t setpoints;       /* set-points accepted */
  uint64_t stale_setpoints; /* refused: older than the lifetime, or from the future */
  uint64_t coast_events;    /* held set-points that outlived the lifetime: bridge opened */
  uint64_t coast_periods;   /* periods stepped with the bridge open for that */
  uint64_t watchdog_trips;
  uint64_t over_current_trips;
} bldc_inv_guard_counters;

/* All state; the caller owns the storage. Members are private: read them through the
 * functions below. */
typedef struct {
  bldc_inv_guard_config config;
  bldc_inv_guard_counters counters;
  int64_t last_setpoint_ns; /* of the newest accepted set-point, plus excused stalls */
  int64_t held_age_periods; /* the held set-point's age at the newest sample */
  bool watchdog_armed;      /* a set-point has arrived since the last reset */
  bool watchdog_tripped;
  bool watchdog_unreported; /* tripped, and no report has carried the bit yet */
  bool over_current;        /* latched */
  bool coasting;            /* the bridge is open because the held set-point outlived it */
  float trip_current_f32_A; /* the trip rounded to float, for the float check */
} bldc_inv_guard;

/* Takes the config (copied); nothing armed, nothing latched, the held age 0. */
void bldc_inv_guard_init(bldc_inv_guard* g, const bldc_inv_guard_config* config);

/* What a set-point may do. */
typedef enum {
  BLDC_INV_GUARD_STALE = 0, /* refused: not applied, and no sign of a timely drive (the watchdog
                               runs on) */
  BLDC_INV_GUARD_OPEN = 1,  /* applied, the bridge open: a disabling one, or the latch holds */
  BLDC_INV_GUARD_CLOSE = 2  /* applied, the bridge may close with its voltages */
} bldc_inv_guard_verdict;

/* A set-point arrived at now_ns, age_periods after the sample it was computed from (negative:
 * from a sample not taken yet). Only an enabling one can be stale: age < 0, or age >=
 * hold_periods when that is not 0. Accepted: counted, the watchdog (re-)armed from now_ns and
 * its trip cleared, the coast ended, its age held. Run bldc_inv_guard_check_watchdog before it
 * where a set-point after too long a gap must still trip. */
bldc_inv_guard_verdict bldc_inv_guard_setpoint(bldc_inv_guard* g, bool enable, int64_t age_periods,
                                               int64_t now_ns);

/* True when the watchdog tripped now (no set-point for longer than watchdog_ns): open the
 * bridge. */
bool bldc_inv_guard_check_watchdog(bldc_inv_guard* g, int64_t now_ns);

/* The caller itself did not run for stall_ns (its time held over it): the armed watchdog does
 * not count that time against the drive. */
void bldc_inv_guard_excuse_ns(bldc_inv_guard* g, int64_t stall_ns);

/* When the watchdog trips if no set-point arrives [ns]; INT64_MAX when it is not armed or has
 * tripped. */
int64_t bldc_inv_guard_watchdog_deadline_ns(const bldc_inv_guard* g);

/* One period stepped: the held set-point is a period older; one the coast kept open over it is
 * counted (coast_periods). Call it once per period, with the coast as it was over that period
 * (before bldc_inv_guard_check_lifetime changes it for the next). */
void bldc_inv_guard_period(bldc_inv_guard* g);

/* The coming period: true when the held set-point, with the bridge closed, has outlived
 * hold_periods at the newest sample: open the bridge (a coast event, not latched). */
bool bldc_inv_guard_check_lifetime(bldc_inv_guard* g, bool bridge_closed);

/* The newest sample's phase currents i_A[3] [A]: true while the over-current latch holds
 * (tripped by these, or before): open the bridge. A current trips when it is above the trip
 * or below its negative (NaN never). _f32 for float samples, _f64 for double ones. */
bool bldc_inv_guard_check_current_f32(bldc_inv_guard* g, const float i_A[3]);
bool bldc_inv_guard_check_current_f64(bldc_inv_guard* g, const double i_A[3]);

/* A report carrying the status has left: the watchdog bit clears unless it still holds. */
void bldc_inv_guard_reported(bldc_inv_guard* g);

/* The transport's fault reset (the CAN inverter's disabling Command): clears the latch. */
void bldc_inv_guard_clear_latch(bldc_inv_guard* g);

/* The drive is gone (link lost, a new connection): the watchdog disarmed, its trip and the
 * latch cleared, the coast ended, the held age 0. A pending watchdog report stays pending. */
void bldc_inv_guard_reset(bldc_inv_guard* g);

/* The watchdog bit of the next report: tripped, or tripped and not reported yet. */
static inline bool bldc_inv_guard_watchdog_bit(const bldc_inv_guard* g) {
  return g->watchdog_tripped || g->watchdog_unreported;
}
static inline bool bldc_inv_guard_watchdog_tripped(const bldc_inv_guard* g) {
  return g->watchdog_tripped;
}
static inline bool bldc_inv_guard_over_current(const bldc_inv_guard* g) { return g->over_current; }
static inline bool bldc_inv_guard_coasting(const bldc_inv_guard* g) { return g->coasting; }
static inline const bldc_inv_guard_counters* bldc_inv_guard_get_counters(const bldc_inv_guard* g) {
  return &g->counters;
}

#ifdef __cplusplus
}
#endif
#endif /* BLDC_INV_GUARD_H */
