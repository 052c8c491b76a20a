/* The inverter library's unit tests: codec, E2E receiver and the inverter's state machine
 * against a recording fake port (the guard's own are in guard_test.c). Built for the host and
 * for the Cortex-M4F image. */

#include "bldc_inv/inverter.h"

#include <string.h>

#include "bldc_inv/e2e.h"
#include "bldc_inv/protocol.h"
#include "check.h"
#include "fake_port.h"

#define NODE 5u

static uint16_t u16_at(const bldc_inv_frame* f, uint32_t at) {
  return (uint16_t)(f->data[at] | (f->data[at + 1u] << 8));
}
static uint32_t u32_at(const bldc_inv_frame* f, uint32_t at) {
  return (uint32_t)f->data[at] | ((uint32_t)f->data[at + 1u] << 8) |
         ((uint32_t)f->data[at + 2u] << 16) | ((uint32_t)f->data[at + 3u] << 24);
}
static bool crc_ok(const bldc_inv_frame* f, bldc_inv_message m) {
  return bldc_inv_crc16(bldc_inv_data_id(m, NODE), f->data + 2, f->len - 2u) == u16_at(f, 0);
}

/* The drive's end, by hand. */
typedef struct {
  uint8_t counter;
  uint32_t basis_time_us;
} drive;

static bldc_inv_frame command(drive* d, float ua, bool enable, bool sync, uint32_t basis_age_us) {
  bldc_inv_command c;
  memset(&c, 0, sizeof c);
  c.alive_counter = d->counter++;
  c.enable = enable;
  c.sync_request = sync;
  c.mode = BLDC_INV_MODE_IDENTIFY;
  c.u_raw[0] = (int16_t)(ua * 100.0f);
  c.u_raw[1] = (int16_t)(-ua * 100.0f);
  c.basis_time_us = d->basis_time_us - basis_age_us;
  bldc_inv_frame f;
  (void)bldc_inv_encode_command(&c, NODE, &f);
  return f;
}

typedef struct {
  fake_port fake;
  bldc_inv inv;
  drive drv;
} bench;

static void bench_init(bench* b, const bldc_inv_config* c) {
  bldc_inv_port port;
  fake_port_init(&b->fake, &port);
  memset(&b->drv, 0, sizeof b->drv);
  CHECK(bldc_inv_init(&b->inv, c, &port) == BLDC_INV_INIT_OK);
}

/* One emulated period: the clock and the sample move on, then on_period. */
static void period(bench* b) {
  b->fake.now_us += 100u;
  b->fake.sample.sample_time_us += 100u;
  bldc_inv_on_period(&b->inv);
  b->drv.basis_time_us = b->fake.sample.sample_time_us;
}

static void test_the_command_codec_round_trips_and_rejects_every_corruption(void) {
  drive d = {7u, 1234u};
  bldc_inv_frame f = command(&d, 12.34f, true, false, 0);
  CHECK(f.id == 0x105u && f.len == 16u && f.fd && !f.extended);
  bldc_inv_command c;
  CHECK(bldc_inv_decode_command(&f, NODE, &c) == BLDC_INV_CODEC_OK);
  CHECK(c.alive_counter == 7u && c.enable && !c.sync_request);
  CHECK(c.u_raw[0] == 1234 && c.u_raw[1] == -1234 && c.basis_time_us == 1234u);
  CHECK(bldc_inv_decode_command(&f, 6u, &c) == BLDC_INV_CODEC_WRONG_ID);
  CHECK(bldc_inv_decode_command(&f, 16u, &c) == BLDC_INV_CODEC_BAD_NODE_ID);
  bldc_inv_frame g = f;
  g.data[7] ^= 0x10u;
  CHECK(bldc_inv_decode_command(&g, NODE, &c) == BLDC_INV_CODEC_CRC_ERROR);
  g = f;
  g.len = 12u;
  CHECK(bldc_inv_decode_command(&g, NODE, &c) == BLDC_INV_CODEC_BAD_LENGTH);
  g = f;
  g.fd = false;
  CHECK(bldc_inv_decode_command(&g, NODE, &c) == BLDC_INV_CODEC_WRONG_ID);
  g = f; /* a reserved bit with a valid CRC */
  g.data[3] |= 0x80u;
  const uint16_t crc =
      bldc_inv_crc16(bldc_inv_data_id(BLDC_INV_MSG_COMMAND, NODE), g.data + 2, 14u);
  g.data[0] = (uint8_t)crc;
  g.data[1] = (uint8_t)(crc >> 8);
  CHECK(bldc_inv_decode_command(&g, NODE, &c) == BLDC_INV_CODEC_BAD_FIELD);
  /* The data ID: node 6's Command re-addressed to node 5's ID fails the CRC. */
  bldc_inv_command m;
  memset(&m, 0, sizeof m);
  CHECK(bldc_inv_encode_command(&m, 6u, &g) == BLDC_INV_CODEC_OK);
  g.id = 0x105u;
  CHECK(bldc_inv_decode_command(&g, NODE, &c) == BLDC_INV_CODEC_CRC_ERROR);
}

static void test_the_crc_is_ccitt_false_over_the_data_id_then_the_bytes(void) {
  /* CRC-16/CCITT-FALSE of "123456789" is 0x29B1; with a data ID prefix of '1','2' it is the
   * CRC of the same nine bytes. */
  const uint8_t rest[] = {'3', '4', '5', '6', '7', '8', '9'};
  CHECK(bldc_inv_crc16((uint16_t)('1' | ('2' << 8)), rest, 7u) == 0x29B1u);
}

static void test_the_feedback_encoder_quantises_wraps_and_refuses_out_of_range(void) {
  bldc_inv_feedback m;
  memset(&m, 0, sizeof m);
  m.i_A[0] = 1.235f;
  m.i_A[1] = -1.235f;
  m.theta_rad = -0.5f * 6.2831853f; /* -pi wraps to pi: half a turn */
  m.omega_rad_s = -12.3456f;
  m.bus_V = 48.0f;
  m.u_V[2] = 327.67f;
  m.status = 0x8u;
  m.sample_time_us = 0xDEADBEEFu;
  bldc_inv_frame f;
  CHECK(bldc_inv_encode_feedback(&m, NODE, &f) == BLDC_INV_CODEC_OK);
  CHECK(f.id == 0x185u && f.len == 32u && crc_ok(&f, BLDC_INV_MSG_FEEDBACK));
  CHECK((int16_t)u16_at(&f, 4) == 124 || (int16_t)u16_at(&f, 4) == 123);
  CHECK((int16_t)u16_at(&f, 6) == -(int16_t)u16_at(&f, 4));
  CHECK(u16_at(&f, 10) == 32768u);
  CHECK((int32_t)u32_at(&f, 12) == -12346);
  CHECK(u16_at(&f, 16) == 4800u);
  CHECK((int16_t)u16_at(&f, 22) == 32767);
  CHECK(u32_at(&f, 24) == 0x8u && u32_at(&f, 28) == 0xDEADBEEFu);
  m.i_A[2] = 400.0f;
  CHECK(bldc_inv_encode_feedback(&m, NODE, &f) == BLDC_INV_CODEC_OUT_OF_RANGE);
  m.i_A[2] = 0.0f;
  m.bus_V = -1.0f;
  CHECK(bldc_inv_encode_feedback(&m, NODE, &f) == BLDC_INV_CODEC_OUT_OF_RANGE);
  m.bus_V = 0.0f;
  volatile float zero = 0.0f;
  m.omega_rad_s = zero / zero; /* NaN */
  CHECK(bldc_inv_encode_feedback(&m, NODE, &f) == BLDC_INV_CODEC_OUT_OF_RANGE);
  m.omega_rad_s = 1.0f / zero; /* +inf */
  CHECK(bldc_inv_encode_feedback(&m, NODE, &f) == BLDC_INV_CODEC_OUT_OF_RANGE);
  CHECK(bldc_inv_encode_feedback(&m, 16u, &f) == BLDC_INV_CODEC_BAD_NODE_ID);
}

static void test_the_e2e_receiver_classifies_counters(void) {
  bldc_inv_e2e_receiver rx;
  bldc_inv_e2e_init(&rx, 2u);
  uint8_t lost = 0;
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 250u, &lost) == BLDC_INV_E2E_OK);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 250u, &lost) == BLDC_INV_E2E_REPEATED);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 251u, &lost) == BLDC_INV_E2E_OK);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 253u, &lost) == BLDC_INV_E2E_OK_SOME_LOST);
  CHECK(lost == 1u);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_CRC_ERROR, 254u, &lost) == BLDC_INV_E2E_CRC_ERROR);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 254u, &lost) == BLDC_INV_E2E_OK);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 3u, &lost) == BLDC_INV_E2E_WRONG_SEQUENCE);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 4u, &lost) == BLDC_INV_E2E_OK);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_WRONG_ID, 5u, &lost) == BLDC_INV_E2E_WRONG_DATA_ID);
  bldc_inv_e2e_reset(&rx);
  CHECK(bldc_inv_e2e_check(&rx, BLDC_INV_CODEC_OK, 100u, &lost) == BLDC_INV_E2E_OK);
}

static void test_a_probe_is_answered_and_a_set_point_closes_the_bridge(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  bench_init(&b, &c);
  CHECK(!b.fake.bridge.closed && b.fake.bridge_calls == 1);
  bldc_inv_service(&b.inv);
  CHECK(fake_port_count(&b.fake, BLDC_INV_HEARTBEAT_BASE_ID) == 1); /* the first at once */
  CHECK(fake_port_last(&b.fake, BLDC_INV_HEARTBEAT_BASE_ID)->data[3] == BLDC_INV_STATE_READY);
  bldc_inv_frame f = command(&b.drv, 0.0f, false, true, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SYNC);
  CHECK(fake_port_count(&b.fake, BLDC_INV_FEEDBACK_BASE_ID) == 1);
  CHECK(!b.fake.bridge.closed);
  f = command(&b.drv, 10.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  CHECK(b.fake.bridge.closed && b.fake.bridge.u_V[0] == 10.0f && b.fake.bridge.u_V[1] == -10.0f);
  CHECK(b.fake.bridge.drive_mode == BLDC_INV_MODE_IDENTIFY);
  period(&b);
  const bldc_inv_frame* fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->len == BLDC_INV_FEEDBACK_BYTES && crc_ok(fb, BLDC_INV_MSG_FEEDBACK));
  CHECK(fb->data[2] == 1u && fb->data[3] == 1u && (int16_t)u16_at(fb, 18) == 1000);
  CHECK(u32_at(fb, 24) == 0u && u32_at(fb, 28) == 100u);
  CHECK(bldc_inv_get_state(&b.inv) == BLDC_INV_STATE_RUNNING);
  CHECK(b.inv.counters.commands == 2u && b.inv.counters.sync_requests == 1u);
}

/* A stage that applies each set-point a period late: the Feedback reports the voltage the
 * port says drove the period, not the newest set-point, and a trip still reports it open. */
static void test_the_feedback_reports_what_the_port_applied_not_the_newest_set_point(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  c.trip_current_A = 20.0f;
  bench_init(&b, &c);
  b.fake.hold_applied = true;
  bldc_inv_frame f = command(&b.drv, 10.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  period(&b); /* the bridge still open over this period */
  const bldc_inv_frame* fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->data[3] == 0u && (int16_t)u16_at(fb, 18) == 0);
  CHECK(bldc_inv_get_state(&b.inv) == BLDC_INV_STATE_READY);
  b.fake.sample.bridge_closed = true; /* now the 10 V set-point drives the stage */
  b.fake.sample.u_V[0] = 10.0f;
  b.fake.sample.u_V[1] = -10.0f;
  f = command(&b.drv, 20.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  period(&b);
  fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->data[3] == 1u && (int16_t)u16_at(fb, 18) == 1000 && (int16_t)u16_at(fb, 20) == -1000);
  CHECK(bldc_inv_get_state(&b.inv) == BLDC_INV_STATE_RUNNING);
  b.fake.sample.i_A[0] = 25.0f; /* over the trip: reported open from the trip on */
  period(&b);
  fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->data[3] == 0u && (int16_t)u16_at(fb, 18) == 0 && !b.fake.bridge.closed);
}

static void test_corrupted_repeated_and_misaddressed_commands_are_never_acted_on(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  bench_init(&b, &c);
  bldc_inv_frame f = command(&b.drv, 1.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_REJECTED); /* a repeat */
  f = command(&b.drv, 50.0f, true, false, 0);
  f.data[9] ^= 1u;
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_REJECTED);
  f.id = 0x106u;
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_IGNORED);
  CHECK(b.fake.bridge.u_V[0] == 1.0f && b.inv.counters.e2e_rejected == 2u);
}

static void test_a_stale_set_point_is_refused_a_late_one_coasts_and_a_disable_never(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE); /* lifetime 3 periods */
  bench_init(&b, &c);
  bldc_inv_frame f = command(&b.drv, 1.0f, true, false, 200u); /* 2 periods old: fine */
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  period(&b); /* now 3 periods old: the bridge opens for the coming period */
  CHECK(b.inv.counters.coast_events == 1u && !b.fake.bridge.closed);
  const bldc_inv_frame* fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->data[3] == 1u && (int16_t)u16_at(fb, 18) == 100); /* it drove the period */
  f = command(&b.drv, 50.0f, true, false, 300u);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_STALE);
  CHECK(!b.fake.bridge.closed && b.inv.counters.stale_setpoints == 1u);
  period(&b);
  fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->data[3] == 0u && u16_at(fb, 18) == 0u && u32_at(fb, 24) == 0u); /* not a fault */
  CHECK(b.inv.counters.coast_periods == 1u);
  f = command(&b.drv, 0.0f, false, false, 100000u); /* a disable, however old */
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  f = command(&b.drv, 2.0f, true, false, 0); /* a fresh one closes it again */
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT && b.fake.bridge.closed);
  /* A basis from the future is a huge age: stale. */
  f = command(&b.drv, 2.0f, true, false, (uint32_t)-100);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_STALE);
}

static void test_the_watchdog_opens_the_bridge_and_sends_one_fault_frame(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  c.watchdog_us = 5000u;
  bench_init(&b, &c);
  bldc_inv_service(&b.inv); /* before any set-point: not armed */
  b.fake.now_us += 100000u;
  bldc_inv_service(&b.inv);
  CHECK(b.inv.counters.watchdog_trips == 0u);
  bldc_inv_frame f = command(&b.drv, 20.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  CHECK(bldc_inv_next_deadline_us(&b.inv) == b.fake.now_us + 5001u);
  b.fake.now_us += 5000u;
  bldc_inv_service(&b.inv);
  CHECK(b.inv.counters.watchdog_trips == 0u && b.fake.bridge.closed);
  fake_port_clear(&b.fake);
  b.fake.now_us += 1u;
  bldc_inv_service(&b.inv);
  bldc_inv_service(&b.inv);
  CHECK(b.inv.counters.watchdog_trips == 1u && !b.fake.bridge.closed);
  CHECK(fake_port_count(&b.fake, BLDC_INV_FAULT_BASE_ID) == 1);
  const bldc_inv_frame* fault = fake_port_last(&b.fake, BLDC_INV_FAULT_BASE_ID);
  CHECK(crc_ok(fault, BLDC_INV_MSG_FAULT) && u32_at(fault, 4) == BLDC_INV_STATUS_WATCHDOG);
  CHECK(bldc_inv_get_state(&b.inv) == BLDC_INV_STATE_FAULT);
  /* The next set-point re-arms it; its Feedback still carries the bit, the one after not. */
  f = command(&b.drv, 20.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT && b.fake.bridge.closed);
  period(&b);
  CHECK(u32_at(fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID), 24) == BLDC_INV_STATUS_WATCHDOG);
  f = command(&b.drv, 20.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  period(&b);
  CHECK(u32_at(fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID), 24) == 0u);
  CHECK(fake_port_count(&b.fake, BLDC_INV_FAULT_BASE_ID) == 1);
  /* A set-point after too long a gap still trips it before it is applied. */
  b.fake.now_us += 6000u;
  f = command(&b.drv, 20.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  CHECK(b.inv.counters.watchdog_trips == 2u && b.fake.bridge.closed);
  CHECK((bldc_inv_status_bits(&b.inv) & BLDC_INV_STATUS_WATCHDOG) != 0u);
}

static void test_an_over_current_trip_latches_until_a_disabling_command(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  c.trip_current_A = 2.0f;
  bench_init(&b, &c);
  bldc_inv_frame f = command(&b.drv, 100.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  b.fake.sample.i_A[1] = -2.5f;
  period(&b);
  CHECK(b.inv.counters.over_current_trips == 1u && !b.fake.bridge.closed);
  const bldc_inv_frame* fb = fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID);
  CHECK(fb->data[3] == 0u && u16_at(fb, 18) == 0u);
  CHECK(u32_at(fb, 24) == BLDC_INV_STATUS_OVER_CURRENT);
  CHECK(fake_port_count(&b.fake, BLDC_INV_FAULT_BASE_ID) == 1);
  b.fake.sample.i_A[1] = 0.0f;
  f = command(&b.drv, 100.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT && !b.fake.bridge.closed);
  period(&b);
  CHECK(fake_port_count(&b.fake, BLDC_INV_FAULT_BASE_ID) == 1); /* per new condition */
  f = command(&b.drv, 0.0f, false, false, 0);                   /* the fault reset */
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  period(&b);
  CHECK(u32_at(fake_port_last(&b.fake, BLDC_INV_FEEDBACK_BASE_ID), 24) == 0u);
  f = command(&b.drv, 5.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT && b.fake.bridge.closed);
}

static void test_heartbeats_follow_their_period_and_the_state(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  c.heartbeat_us = 1000u;
  bench_init(&b, &c);
  for (int k = 0; k < 25; ++k) period(&b); /* 2.5 ms: at 0, 1 and 2 ms */
  CHECK(fake_port_count(&b.fake, BLDC_INV_HEARTBEAT_BASE_ID) == 3);
  const bldc_inv_frame* hb = fake_port_last(&b.fake, BLDC_INV_HEARTBEAT_BASE_ID);
  CHECK(crc_ok(hb, BLDC_INV_MSG_HEARTBEAT) && hb->data[3] == BLDC_INV_STATE_READY);
  CHECK(u32_at(hb, 4) == 2u);
  CHECK(fake_port_count(&b.fake, BLDC_INV_FEEDBACK_BASE_ID) == 25);
}

static void test_a_lost_link_opens_the_bridge_and_clears_the_latch(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE);
  c.trip_current_A = 2.0f;
  bench_init(&b, &c);
  bldc_inv_frame f = command(&b.drv, 10.0f, true, false, 0);
  CHECK(bldc_inv_on_frame(&b.inv, &f) == BLDC_INV_RX_SETPOINT);
  b.fake.sample.i_A[0] = 3.0f;
  period(&b);
  b.fake.sample.i_A[0] = 0.0f;
  bldc_inv_link_lost(&b.inv);
  CHECK(!b.fake.bridge.closed && bldc_inv_status_bits(&b.inv) == 0u);
  CHECK(bldc_inv_next_deadline_us(&b.inv) == b.inv.next_heartbeat_us);
  b.fake.refuse_sends = true;
  period(&b);
  CHECK(b.inv.counters.send_failures >= 1u);
}

static void test_a_bad_config_is_refused(void) {
  bench b;
  bldc_inv_config c;
  bldc_inv_default_config(&c, 16u);
  bldc_inv_port port;
  fake_port_init(&b.fake, &port);
  CHECK(bldc_inv_init(&b.inv, &c, &port) == BLDC_INV_INIT_BAD_CONFIG);
  bldc_inv_default_config(&c, 1u);
  c.period_us = 0u;
  CHECK(bldc_inv_init(&b.inv, &c, &port) == BLDC_INV_INIT_BAD_CONFIG);
  bldc_inv_default_config(&c, 1u);
  port.send = 0;
  CHECK(bldc_inv_init(&b.inv, &c, &port) == BLDC_INV_INIT_BAD_CONFIG);
}

static const test_case kTests[] = {
    {"TheCommandCodecRoundTripsAndRejectsEveryCorruption",
     test_the_command_codec_round_trips_and_rejects_every_corruption},
    {"TheCrcIsCcittFalseOverTheDataIdThenTheBytes",
     test_the_crc_is_ccitt_false_over_the_data_id_then_the_bytes},
    {"TheFeedbackEncoderQuantisesWrapsAndRefusesOutOfRange",
     test_the_feedback_encoder_quantises_wraps_and_refuses_out_of_range},
    {"TheE2eReceiverClassifiesCounters", test_the_e2e_receiver_classifies_counters},
    {"AProbeIsAnsweredAndASetPointClosesTheBridge",
     test_a_probe_is_answered_and_a_set_point_closes_the_bridge},
    {"CorruptedRepeatedAndMisaddressedCommandsAreNeverActedOn",
     test_corrupted_repeated_and_misaddressed_commands_are_never_acted_on},
    {"TheFeedbackReportsWhatThePortAppliedNotTheNewestSetPoint",
     test_the_feedback_reports_what_the_port_applied_not_the_newest_set_point},
    {"AStaleSetPointIsRefusedALateOneCoastsAndADisableNever",
     test_a_stale_set_point_is_refused_a_late_one_coasts_and_a_disable_never},
    {"TheWatchdogOpensTheBridgeAndSendsOneFaultFrame",
     test_the_watchdog_opens_the_bridge_and_sends_one_fault_frame},
    {"AnOverCurrentTripLatchesUntilADisablingCommand",
     test_an_over_current_trip_latches_until_a_disabling_command},
    {"HeartbeatsFollowTheirPeriodAndTheState", test_heartbeats_follow_their_period_and_the_state},
    {"ALostLinkOpensTheBridgeAndClearsTheLatch",
     test_a_lost_link_opens_the_bridge_and_clears_the_latch},
    {"ABadConfigIsRefused", test_a_bad_config_is_refused},
};

static void run_table(const test_case* tests, uint32_t n, uint32_t* passed, uint32_t* failed) {
  for (uint32_t k = 0; k < n; ++k) {
    const int before = g_check_failures;
    tests[k].run();
    if (g_check_failures == before) {
      ++*passed;
    } else {
      ++*failed;
      test_print("FAILED ");
      test_print(tests[k].name);
      test_print("\n");
    }
  }
}

int run_inverter_tests(void) {
  uint32_t passed = 0;
  uint32_t failed = 0;
  run_table(kTests, sizeof kTests / sizeof kTests[0], &passed, &failed);
  run_table(kGuardTests, kGuardTestCount, &passed, &failed);
  test_print_u32(passed);
  test_print(" passed, ");
  test_print_u32(failed);
  test_print(" failed\n");
  return (int)failed;
}
