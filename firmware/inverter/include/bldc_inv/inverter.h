#ifndef BLDC_INV_INVERTER_H
#define BLDC_INV_INVERTER_H
/* The inverter's half of the drive <-> inverter CAN FD protocol (docs/inverter_protocol.md):
 * Command intake with the E2E check, the set-point lifetime and the coast, the command
 * watchdog, the latched over-current trip and its reset, the sync-request probe, the Feedback,
 * Heartbeat and Fault frames, and the state the Heartbeat reports. Portable C11: no heap, no
 * OS, no libm; the hardware is reached only through the bldc_inv_port it is given. The
 * protections' rules are bldc_inv/guard.h's, fed the measured currents, the port's clock
 * (µs × 1000) and the set-point's age in periods from its basis time.
 *
 * Driven by two calls:
 *   bldc_inv_on_frame   once per received CAN frame;
 *   bldc_inv_on_period  once per control period, after the period's sample was taken (ADC
 *                       done), before the next PWM update.
 * bldc_inv_service does the time-driven part of on_period alone (watchdog, Heartbeat): only a
 * host that has no periods while idle (the emulator's lockstep mode) needs it.
 *
 * Interrupt context: the calls share the inverter's state and are not re-entrant. Call them
 * from one priority level so that none preempts another: e.g. on_frame and on_period both from
 * the control-period interrupt (drain the CAN receive FIFO first, then on_period), or the CAN
 * receive interrupt at the same NVIC priority as the period interrupt. None blocks, allocates
 * or loops over anything but one frame's bytes.
 *
 * Cost (Cortex-M4F at -Os, measured under qemu: docs/inverter_firmware.md): on_frame one
 * Command decode (CRC over 16 bytes) and at most one Feedback encode and send; on_period one
 * port read, one Feedback encode (CRC over 32 bytes) and send, and at most two more frames
 * (a Fault, a Heartbeat) when due. Stack: see the size report of the firmware build. */

#include <stdbool.h>
#include <stdint.h>

#include "bldc_inv/e2e.h"
#include "bldc_inv/guard.h"
#include "bldc_inv/protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The newest sample of the power stage, taken at the end of a period, with the bridge state
 * that drove that period: the port knows it, the library does not (a set-point given to
 * set_bridge drives the bridge from the next PWM update on, and a stage may hold it longer
 * still), so the Feedback reports what the port says was applied, not the newest set-point. */
typedef struct {
  bool bridge_closed;      /* the bridge over the period this sample ends */
  float u_V[3];            /* the phase voltages applied over that period [V]; 0 when open */
  float i_A[3];            /* phase currents [A] */
  float theta_rad;         /* electrical rotor angle [rad], [0, 2pi) */
  float omega_rad_s;       /* electrical speed [rad/s] */
  float bus_V;             /* DC bus voltage [V] */
  uint32_t sample_time_us; /* the inverter's free-running clock at sampling [us], wraps */
  uint32_t hw_fault_bits;  /* the stage's own faults (BLDC_INV_STATUS_HW_FAULT), else 0 */
} bldc_inv_sample;

/* What the bridge does until the next call that changes it. */
typedef struct {
  bool closed;        /* false: all switches off, the phases float (no current, coast) */
  float u_V[3];       /* phase voltages to hold while closed [V]; 0 when open */
  uint8_t drive_mode; /* the drive's mode of the latest set-point (BLDC_INV_MODE_*) */
} bldc_inv_bridge;

/* The hardware seam. Every function is called from within the library's calls, so in their
 * interrupt context; none may block. */
typedef struct {
  void* ctx;
  /* Queues one frame for transmission; false when it was refused (queue full, bus-off). */
  bool (*send)(void* ctx, const bldc_inv_frame* frame);
  /* A monotonic clock [us] (64 bits: it never wraps in service). */
  uint64_t (*now_us)(void* ctx);
  /* Applies the bridge state from the next PWM update on. */
  void (*set_bridge)(void* ctx, const bldc_inv_bridge* bridge);
  /* The newest sample (the one the current period ended with) and what drove that period. */
  void (*read_sample)(void* ctx, bldc_inv_sample* out);
} bldc_inv_port;

typedef struct {
  uint8_t node_id;           /* 0..BLDC_INV_MAX_NODE_ID */
  uint32_t period_us;        /* the control period [us], > 0 */
  uint32_t hold_periods;     /* set-point lifetime [periods]; 0: held until the next */
  uint32_t watchdog_us;      /* no set-point for longer opens the bridge; 0: none */
  float trip_current_A;      /* |i_k| above it trips and latches; 0: none */
  uint32_t heartbeat_us;     /* Heartbeat period [us]; 0: none */
  uint8_t command_max_delta; /* largest Command counter jump still accepted */
} bldc_inv_config;

/* Fills the protocol's defaults for node_id: 100 us period, 3 hold periods, 20 ms watchdog,
 * no trip, 100 ms Heartbeat, counter jumps up to 2. */
void bldc_inv_default_config(bldc_inv_config* c, uint8_t node_id);

/* Counters; they wrap at 2^32. Those of the protections (setpoints, stale_setpoints, coast_*,
 * watchdog_trips, over_current_trips) are the guard's, copied at the end of every call. */
typedef struct {
  uint32_t commands; /* usable Commands (set-points and sync requests) */
  uint32_t sync_requests;
  uint32_t e2e_rejected;    /* this node's Commands that failed the E2E check */
  uint32_t lost_commands;   /* Commands skipped by accepted counter jumps */
  uint32_t setpoints;       /* set-points applied */
  uint32_t stale_setpoints; /* refused: older than the lifetime, or from the future */
  uint32_t coast_events;    /* held set-points that outlived the lifetime: bridge opened */
  uint32_t coast_periods;   /* periods ended with the bridge open for that */
  uint32_t watchdog_trips;
  uint32_t over_current_trips;
  uint32_t feedbacks_sent;
  uint32_t fault_frames_sent;
  uint32_t heartbeats_sent;
  uint32_t send_failures;   /* frames the port refused */
  uint32_t encode_failures; /* samples that did not fit the Feedback (not sent) */
} bldc_inv_counters;

/* All state; the caller owns the storage (static or on its stack), the library never
 * allocates. Members are private: read them through the functions below. */
typedef struct {
  bldc_inv_config config;
  bldc_inv_port port;
  bldc_inv_e2e_receiver command_rx;
  bldc_inv_counters counters;
  bldc_inv_bridge bridge; /* as last set */
  float reported_u_V[3];  /* the port's, for the newest sample; 0 from a trip on */
  bool reported_bridge_on;
  uint32_t latest_sample_time_us; /* of the newest sample */
  uint32_t hw_fault_bits;         /* of the newest sample */
  bldc_inv_guard guard;           /* lifetime, watchdog, over-current latch */
  uint64_t start_us;
  uint64_t next_heartbeat_us;
  uint32_t reported_fault_bits;
  uint8_t feedback_counter;
  uint8_t heartbeat_counter;
  uint8_t fault_counter;
} bldc_inv;

typedef enum {
  BLDC_INV_INIT_OK = 0,
  BLDC_INV_INIT_BAD_CONFIG = 1, /* node id, period or a port function missing */
} bldc_inv_init_status;

/* Takes the config and the port (copied), opens the bridge and reads the first sample. The
 * first Heartbeat is due at once. Not from an interrupt that may preempt the other calls. */
bldc_inv_init_status bldc_inv_init(bldc_inv* inv, const bldc_inv_config* config,
                                   const bldc_inv_port* port);

/* What bldc_inv_on_frame did with a frame. */
typedef enum {
  BLDC_INV_RX_IGNORED = 0,  /* not this node's Command (a hardware filter drops these) */
  BLDC_INV_RX_REJECTED = 1, /* failed the E2E check (CRC, data ID, counter): not acted on */
  BLDC_INV_RX_SYNC = 2,     /* a sync request: answered with a Feedback of the newest sample */
  BLDC_INV_RX_SETPOINT = 3, /* a set-point, applied to the bridge */
  BLDC_INV_RX_STALE = 4     /* an enabling set-point older than its lifetime: refused */
} bldc_inv_rx;

/* One received frame. A set-point first runs the watchdog check (a set-point after too long a
 * gap still trips it), then is applied; a disabling one also clears the over-current latch
 * (the drive's fault reset). Cost: one decode; a sync request adds one Feedback. */
bldc_inv_rx bldc_inv_on_frame(bldc_inv* inv, const bldc_inv_frame* frame);

/* One control period, its sample taken: the over-current check, the Feedback of the sample
 * (with the voltage applied over the period it ends), a Fault frame for each new status bit,
 * the set-point lifetime (coast), the watchdog and the Heartbeat when due. */
void bldc_inv_on_period(bldc_inv* inv);

/* The watchdog check and the Heartbeat alone (a host with no periods while idle). */
void bldc_inv_service(bldc_inv* inv);

/* The link is gone (bus-off, interface lost): the bridge opens, the watchdog is disarmed and
 * the over-current latch cleared, as at start. */
void bldc_inv_link_lost(bldc_inv* inv);

/* Status bits the next Feedback carries (BLDC_INV_STATUS_*). */
uint32_t bldc_inv_status_bits(const bldc_inv* inv);
/* The state the Heartbeat reports. */
bldc_inv_state bldc_inv_get_state(const bldc_inv* inv);
/* When the next time-driven action is due (watchdog trip or Heartbeat) [us]; UINT64_MAX when
 * none is. For a host that sleeps until then. */
uint64_t bldc_inv_next_deadline_us(const bldc_inv* inv);
static inline const bldc_inv_counters* bldc_inv_get_counters(const bldc_inv* inv) {
  return &inv->counters;
}
static inline const bldc_inv_bridge* bldc_inv_get_bridge(const bldc_inv* inv) {
  return &inv->bridge;
}
/* The protections' state (watchdog trip, over-current latch: bldc_inv/guard.h). */
static inline const bldc_inv_guard* bldc_inv_get_guard(const bldc_inv* inv) { return &inv->guard; }

#ifdef __cplusplus
}
#endif
#endif /* BLDC_INV_INVERTER_H */
