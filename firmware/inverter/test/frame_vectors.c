/* Frames from fixed inputs, printed one per line, that the host and the Cortex-M4F build must
 * encode bit for bit alike (float rounding, CRC, byte order): the codec over pseudo-random
 * values, then every frame of a scripted run of the inverter. */

#include <string.h>

#include "bldc_inv/inverter.h"
#include "check.h"
#include "fake_port.h"

static uint32_t g_lcg = 12345u;
static uint32_t next_u32(void) {
  g_lcg = g_lcg * 1664525u + 1013904223u;
  return g_lcg;
}
/* A float in (-range, range) with a fine fractional part (exercises the rounding). */
static float next_float(float range) {
  const int32_t r = (int32_t)(next_u32() >> 8) - (1 << 23);
  return (float)r * (range / 8388608.0f);
}

static void print_frame(const char* tag, const bldc_inv_frame* f) {
  test_print("V ");
  test_print(tag);
  test_print(" ");
  test_print_u32(f->id);
  test_print(" ");
  test_print_u32(f->len);
  test_print(" ");
  test_print_hex(f->data, f->len);
  test_print("\n");
}

void print_frame_vectors(void) {
  bldc_inv_frame f;
  for (int k = 0; k < 64; ++k) {
    bldc_inv_feedback m;
    m.alive_counter = (uint8_t)k;
    m.bridge_on = (k & 1) != 0;
    for (int j = 0; j < 3; ++j) {
      m.i_A[j] = next_float(300.0f);
      m.u_V[j] = next_float(300.0f);
    }
    m.theta_rad = next_float(40.0f);
    m.omega_rad_s = next_float(3000.0f);
    m.bus_V = next_float(600.0f) + 600.0f;
    m.status = next_u32() & 0xFu;
    m.sample_time_us = next_u32();
    const uint8_t node = (uint8_t)(k % 16);
    if (bldc_inv_encode_feedback(&m, node, &f) == BLDC_INV_CODEC_OK) print_frame("fb", &f);
    bldc_inv_heartbeat h = {(uint8_t)k, (uint8_t)(k % 4), next_u32()};
    (void)bldc_inv_encode_heartbeat(&h, node, &f);
    print_frame("hb", &f);
    bldc_inv_fault x = {(uint8_t)k, next_u32()};
    (void)bldc_inv_encode_fault(&x, node, &f);
    print_frame("flt", &f);
  }

  /* A scripted run: probe, set-points, a late one that coasts, an over-current trip and its
   * reset, a watchdog trip; every frame the inverter sends, in order. */
  static fake_port fake;
  static bldc_inv inv;
  bldc_inv_port port;
  fake_port_init(&fake, &port);
  bldc_inv_config c;
  bldc_inv_default_config(&c, 3u);
  c.trip_current_A = 20.0f;
  c.watchdog_us = 2000u;
  c.heartbeat_us = 1000u;
  (void)bldc_inv_init(&inv, &c, &port);
  uint8_t counter = 0;
  for (int k = 0; k < 60; ++k) {
    if (k % 7 != 3 && k < 40) {
      bldc_inv_command cmd;
      memset(&cmd, 0, sizeof cmd);
      cmd.alive_counter = counter++;
      cmd.sync_request = k == 0;
      cmd.enable = k > 0 && k != 20;
      cmd.mode = BLDC_INV_MODE_CONTROL;
      for (int j = 0; j < 3; ++j) cmd.u_raw[j] = (int16_t)(next_u32() >> 18);
      cmd.basis_time_us = fake.sample.sample_time_us - (k % 9 == 0 ? 300u : 0u);
      (void)bldc_inv_encode_command(&cmd, 3u, &f);
      (void)bldc_inv_on_frame(&inv, &f);
    }
    fake.now_us += 100u;
    fake.sample.sample_time_us += 100u;
    for (int j = 0; j < 3; ++j) fake.sample.i_A[j] = next_float(k == 15 ? 30.0f : 10.0f);
    fake.sample.theta_rad = (float)k * 0.37f;
    fake.sample.omega_rad_s = next_float(500.0f);
    fake.sample.bus_V = 48.0f + next_float(1.0f);
    bldc_inv_on_period(&inv);
    for (int j = 0; j < fake.n_sent; ++j) print_frame("run", &fake.sent[j]);
    fake_port_clear(&fake);
  }
}
