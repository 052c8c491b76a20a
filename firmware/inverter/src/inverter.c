#include "bldc_inv/inverter.h"

#include <string.h>

void bldc_inv_default_config(bldc_inv_config* c, uint8_t node_id) {
  memset(c, 0, sizeof *c);
  c->node_id = node_id;
  c->period_us = 100u;
  c->hold_periods = 3u;
  c->watchdog_us = 20000u;
  c->trip_current_A = 0.0f;
  c->heartbeat_us = 100000u;
  c->command_max_delta = 2u;
}

static void set_bridge(bldc_inv* inv, bool closed, const float u_V[3], uint8_t mode) {
  inv->bridge.closed = closed;
  for (int k = 0; k < 3; ++k) inv->bridge.u_V[k] = closed ? u_V[k] : 0.0f;
  inv->bridge.drive_mode = mode;
  inv->port.set_bridge(inv->port.ctx, &inv->bridge);
}

static void open_bridge(bldc_inv* inv) {
  static const float kZero[3] = {0.0f, 0.0f, 0.0f};
  set_bridge(inv, false, kZero, inv->bridge.drive_mode);
}

static void send(bldc_inv* inv, const bldc_inv_frame* f) {
  if (!inv->port.send(inv->port.ctx, f)) ++inv->counters.send_failures;
}

/* The guard's clock: the port's µs in ns (exact below 2^63 ns). */
static int64_t to_ns(uint64_t t_us) { return (int64_t)(t_us * 1000u); }

/* The protections' counters, as the guard counts them (the low 32 bits). */
static void copy_guard_counters(bldc_inv* inv) {
  const bldc_inv_guard_counters* g = bldc_inv_guard_get_counters(&inv->guard);
  inv->counters.setpoints = (uint32_t)g->setpoints;
  inv->counters.stale_setpoints = (uint32_t)g->stale_setpoints;
  inv->counters.coast_events = (uint32_t)g->coast_events;
  inv->counters.coast_periods = (uint32_t)g->coast_periods;
  inv->counters.watchdog_trips = (uint32_t)g->watchdog_trips;
  inv->counters.over_current_trips = (uint32_t)g->over_current_trips;
}

bldc_inv_init_status bldc_inv_init(bldc_inv* inv, const bldc_inv_config* config,
                                   const bldc_inv_port* port) {
  if (config->node_id > BLDC_INV_MAX_NODE_ID || config->period_us == 0u || port->send == 0 ||
      port->now_us == 0 || port->set_bridge == 0 || port->read_sample == 0 ||
      !(config->trip_current_A >= 0.0f)) {
    return BLDC_INV_INIT_BAD_CONFIG;
  }
  memset(inv, 0, sizeof *inv);
  inv->config = *config;
  inv->port = *port;
  bldc_inv_e2e_init(&inv->command_rx, config->command_max_delta);
  bldc_inv_guard_config guard;
  guard.hold_periods = config->hold_periods;
  guard.watchdog_ns = to_ns(config->watchdog_us);
  guard.trip_current_A = (double)config->trip_current_A;
  bldc_inv_guard_init(&inv->guard, &guard);
  inv->bridge.drive_mode = BLDC_INV_MODE_IDLE;
  open_bridge(inv);
  bldc_inv_sample s;
  inv->port.read_sample(inv->port.ctx, &s);
  inv->latest_sample_time_us = s.sample_time_us;
  inv->hw_fault_bits = s.hw_fault_bits;
  inv->start_us = inv->port.now_us(inv->port.ctx);
  inv->next_heartbeat_us = inv->start_us;
  return BLDC_INV_INIT_OK;
}

uint32_t bldc_inv_status_bits(const bldc_inv* inv) {
  uint32_t bits = inv->hw_fault_bits & BLDC_INV_STATUS_HW_FAULT;
  if (bldc_inv_guard_watchdog_bit(&inv->guard)) bits |= BLDC_INV_STATUS_WATCHDOG;
  if (bldc_inv_guard_over_current(&inv->guard)) bits |= BLDC_INV_STATUS_OVER_CURRENT;
  return bits;
}

bldc_inv_state bldc_inv_get_state(const bldc_inv* inv) {
  if (bldc_inv_status_bits(inv) != 0u) return BLDC_INV_STATE_FAULT;
  return inv->reported_bridge_on ? BLDC_INV_STATE_RUNNING : BLDC_INV_STATE_READY;
}

uint64_t bldc_inv_next_deadline_us(const bldc_inv* inv) {
  uint64_t t = UINT64_MAX;
  const int64_t watchdog_ns = bldc_inv_guard_watchdog_deadline_ns(&inv->guard);
  if (watchdog_ns != INT64_MAX) t = ((uint64_t)watchdog_ns + 999u) / 1000u; /* first µs after */
  if (inv->config.heartbeat_us > 0u && inv->next_heartbeat_us < t) t = inv->next_heartbeat_us;
  return t;
}

/* The Feedback of the newest sample s with the reported voltage and bridge. */
static void send_feedback(bldc_inv* inv, const bldc_inv_sample* s) {
  bldc_inv_feedback m;
  m.alive_counter = inv->feedback_counter;
  m.bridge_on = inv->reported_bridge_on;
  for (int k = 0; k < 3; ++k) {
    m.i_A[k] = s->i_A[k];
    m.u_V[k] = inv->reported_u_V[k];
  }
  m.theta_rad = s->theta_rad;
  m.omega_rad_s = s->omega_rad_s;
  m.bus_V = s->bus_V;
  m.status = bldc_inv_status_bits(inv);
  m.sample_time_us = s->sample_time_us;
  bldc_inv_frame f;
  if (bldc_inv_encode_feedback(&m, inv->config.node_id, &f) != BLDC_INV_CODEC_OK) {
    ++inv->counters.encode_failures; /* a value beyond its field (|i| > 327 A): not sent */
    return;
  }
  ++inv->feedback_counter;
  send(inv, &f);
  ++inv->counters.feedbacks_sent;
  bldc_inv_guard_reported(&inv->guard); /* the bit has reached the drive once */
}

/* A Fault frame when a status bit is set that was not set at the last check. */
static void report_faults(bldc_inv* inv) {
  const uint32_t bits = bldc_inv_status_bits(inv);
  if ((bits & ~inv->reported_fault_bits) != 0u) {
    bldc_inv_fault m;
    m.alive_counter = inv->fault_counter++;
    m.fault_bits = bits;
    bldc_inv_frame f;
    (void)bldc_inv_encode_fault(&m, inv->config.node_id, &f); /* cannot fail: node checked */
    send(inv, &f);
    ++inv->counters.fault_frames_sent;
  }
  inv->reported_fault_bits = bits;
}

/* True when the watchdog tripped now: no set-point for longer than watchdog_us. */
static bool check_watchdog(bldc_inv* inv, uint64_t now_us) {
  if (!bldc_inv_guard_check_watchdog(&inv->guard, to_ns(now_us))) return false;
  open_bridge(inv);
  return true;
}

static void heartbeat(bldc_inv* inv, uint64_t now_us) {
  if (inv->config.heartbeat_us == 0u || now_us < inv->next_heartbeat_us) return;
  bldc_inv_heartbeat m;
  m.alive_counter = inv->heartbeat_counter++;
  m.state = (uint8_t)bldc_inv_get_state(inv);
  m.uptime_ms = (uint32_t)((now_us - inv->start_us) / 1000u);
  bldc_inv_frame f;
  (void)bldc_inv_encode_heartbeat(&m, inv->config.node_id, &f);
  send(inv, &f);
  ++inv->counters.heartbeats_sent;
  const uint64_t next = inv->next_heartbeat_us + inv->config.heartbeat_us;
  inv->next_heartbeat_us = next > now_us ? next : now_us;
}

void bldc_inv_service(bldc_inv* inv) {
  const uint64_t now_us = inv->port.now_us(inv->port.ctx);
  if (check_watchdog(inv, now_us)) report_faults(inv);
  heartbeat(inv, now_us);
  copy_guard_counters(inv);
}

/* The set-point's age in periods at the newest sample: the unsigned difference of the two
 * clocks, rounded to the nearest period (halves up). A basis from the future is a huge age. */
static uint32_t age_periods(const bldc_inv* inv, uint32_t basis_time_us) {
  const uint32_t age_us = inv->latest_sample_time_us - basis_time_us;
  const uint32_t p = inv->config.period_us;
  uint32_t q = age_us / p;
  if (2u * (uint64_t)(age_us % p) >= p) ++q;
  return q;
}

static bldc_inv_rx on_setpoint(bldc_inv* inv, const bldc_inv_command* c, uint64_t now_us) {
  if (check_watchdog(inv, now_us)) report_faults(inv);
  /* A basis from the future is a huge age (never negative): stale unless hold_periods is 0. */
  const bldc_inv_guard_verdict verdict = bldc_inv_guard_setpoint(
      &inv->guard, c->enable, (int64_t)age_periods(inv, c->basis_time_us), to_ns(now_us));
  if (verdict == BLDC_INV_GUARD_STALE) return BLDC_INV_RX_STALE;
  if (!c->enable) bldc_inv_guard_clear_latch(&inv->guard); /* the drive's fault reset */
  const bool closed =
      verdict == BLDC_INV_GUARD_CLOSE && (inv->hw_fault_bits & BLDC_INV_STATUS_HW_FAULT) == 0u;
  float u_V[3];
  for (int k = 0; k < 3; ++k) u_V[k] = (float)c->u_raw[k] * BLDC_INV_VOLT_SCALE_V;
  set_bridge(inv, closed, u_V, c->mode);
  return BLDC_INV_RX_SETPOINT;
}

bldc_inv_rx bldc_inv_on_frame(bldc_inv* inv, const bldc_inv_frame* frame) {
  if (frame->extended || frame->id != bldc_inv_can_id(BLDC_INV_MSG_COMMAND, inv->config.node_id)) {
    return BLDC_INV_RX_IGNORED;
  }
  bldc_inv_command c;
  memset(&c, 0, sizeof c);
  const bldc_inv_codec_status decoded = bldc_inv_decode_command(frame, inv->config.node_id, &c);
  /* A sync request starts a new session: the drive's counter restarts with it. */
  if (decoded == BLDC_INV_CODEC_OK && c.sync_request) bldc_inv_e2e_reset(&inv->command_rx);
  uint8_t lost = 0;
  const bldc_inv_e2e_status e2e =
      bldc_inv_e2e_check(&inv->command_rx, decoded, c.alive_counter, &lost);
  if (!bldc_inv_e2e_usable(e2e)) {
    ++inv->counters.e2e_rejected;
    return BLDC_INV_RX_REJECTED;
  }
  inv->counters.lost_commands += lost;
  ++inv->counters.commands;
  if (c.sync_request) {
    ++inv->counters.sync_requests;
    bldc_inv_sample s;
    inv->port.read_sample(inv->port.ctx, &s);
    send_feedback(inv, &s); /* the newest sample, unchanged: answers the probe */
    return BLDC_INV_RX_SYNC;
  }
  const bldc_inv_rx rx = on_setpoint(inv, &c, inv->port.now_us(inv->port.ctx));
  copy_guard_counters(inv);
  return rx;
}

void bldc_inv_on_period(bldc_inv* inv) {
  bldc_inv_sample s;
  inv->port.read_sample(inv->port.ctx, &s);
  inv->latest_sample_time_us = s.sample_time_us;
  inv->hw_fault_bits = s.hw_fault_bits;
  bldc_inv_guard_period(&inv->guard);

  /* What the period that ended at this sample had applied, as the port saw it. */
  bool on = s.bridge_closed;
  const bool latched = bldc_inv_guard_check_current_f32(&inv->guard, s.i_A);
  if (latched || (s.hw_fault_bits & BLDC_INV_STATUS_HW_FAULT) != 0u) {
    if (inv->bridge.closed) open_bridge(inv);
    on = false; /* reported as open from the trip on */
  }
  inv->reported_bridge_on = on;
  for (int k = 0; k < 3; ++k) inv->reported_u_V[k] = on ? s.u_V[k] : 0.0f;
  send_feedback(inv, &s);
  report_faults(inv);

  /* The coming period: a held set-point past its lifetime opens the bridge (not latched). */
  if (bldc_inv_guard_check_lifetime(&inv->guard, inv->bridge.closed)) open_bridge(inv);
  bldc_inv_service(inv); /* copies the guard's counters */
}

void bldc_inv_link_lost(bldc_inv* inv) {
  open_bridge(inv);
  bldc_inv_guard_reset(&inv->guard);
}
