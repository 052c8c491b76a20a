/* The test image for the emulated Cortex-M4F: the library's unit tests, the frame vectors
 * (compared with the host's by ctest), then the cost of the two calls on their worst paths and
 * of the guard's current check alone: SysTick ticks (under qemu -icount, a fixed number of
 * ticks per instruction: the ctest script converts them to instructions) and the stack each
 * call used (painted stack). */

#include <stdint.h>
#include <string.h>

#include "bldc_inv/inverter.h"
#include "check.h"
#include "fake_port.h"
#include "semihosting.h"

void test_print(const char* s) { semihosting_write0(s); }

#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)
#define STACK_PAINT 0xA5A5A5A5u
#define STACK_PAINT_BYTES 2048u

static fake_port g_fake;
static bldc_inv g_inv;
static bldc_inv_frame g_frame;
static uint8_t g_counter;

static void fresh(bool trip) {
  bldc_inv_port port;
  fake_port_init(&g_fake, &port);
  bldc_inv_config c;
  bldc_inv_default_config(&c, 1u);
  c.trip_current_A = trip ? 2.0f : 0.0f;
  (void)bldc_inv_init(&g_inv, &c, &port);
  g_counter = 0;
}

static void make_command(bool enable, bool sync) {
  bldc_inv_command m;
  memset(&m, 0, sizeof m);
  m.alive_counter = g_counter++;
  m.enable = enable;
  m.sync_request = sync;
  m.mode = BLDC_INV_MODE_CONTROL;
  m.u_raw[0] = 1234;
  m.u_raw[1] = -1234;
  m.basis_time_us = g_fake.sample.sample_time_us;
  (void)bldc_inv_encode_command(&m, 1u, &g_frame);
}

static void call_on_frame(void) { (void)bldc_inv_on_frame(&g_inv, &g_frame); }
static void call_on_period(void) { bldc_inv_on_period(&g_inv); }

/* The guard alone: its dearest call, a current check that trips on the last phase, in float
 * (as inverter.c makes it) and in double (as the emulator's power stage does). */
static bldc_inv_guard g_guard;
static const float kTripF32_A[3] = {0.5f, -0.5f, -3.0f};
static const double kTripF64_A[3] = {0.5, -0.5, -3.0};
static void call_guard_current_f32(void) {
  (void)bldc_inv_guard_check_current_f32(&g_guard, kTripF32_A);
}
static void call_guard_current_f64(void) {
  (void)bldc_inv_guard_check_current_f64(&g_guard, kTripF64_A);
}

/* Runs fn once and prints its SysTick ticks and the stack it used below the caller's. */
__attribute__((noinline)) static void measure(const char* name, void (*fn)(void)) {
  uint32_t sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  volatile uint32_t* const lo = (volatile uint32_t*)(sp - STACK_PAINT_BYTES);
  for (volatile uint32_t* p = lo; p < (volatile uint32_t*)sp; ++p) *p = STACK_PAINT;
  SYST_RVR = 0x00FFFFFFu;
  SYST_CVR = 0u;
  SYST_CSR = 5u; /* processor clock, enabled, no interrupt */
  const uint32_t t0 = SYST_CVR;
  fn();
  const uint32_t t1 = SYST_CVR;
  SYST_CSR = 0u;
  volatile uint32_t* p = lo;
  while (p < (volatile uint32_t*)sp && *p == STACK_PAINT) ++p;
  test_print("M ");
  test_print(name);
  test_print(" ticks ");
  test_print_u32((t0 - t1) & 0x00FFFFFFu);
  test_print(" stack ");
  test_print_u32(sp - (uint32_t)(uintptr_t)p);
  test_print("\n");
}

/* 1000 turns of a two-instruction loop: the ticks per instruction of this run. */
static void calibration_2000_insns(void) {
  uint32_t n = 1000u;
  __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
}

static void measure_costs(void) {
  measure("calibration_2000_insns", calibration_2000_insns);
  fresh(false); /* a set-point: decode, watchdog check, bridge */
  make_command(true, false);
  measure("on_frame_setpoint", call_on_frame);
  fresh(false); /* a sync request: decode and a Feedback */
  make_command(false, true);
  measure("on_frame_sync", call_on_frame);
  fresh(false); /* a period: one Feedback */
  bldc_inv_on_period(&g_inv); /* the first Heartbeat is out of the way */
  g_fake.now_us += 100u;
  g_fake.sample.sample_time_us += 100u;
  measure("on_period_feedback", call_on_period);
  /* The worst period: an over-current trip (Feedback, Fault), the watchdog trip (a second
   * Fault) and a Heartbeat, all at once. */
  fresh(true);
  make_command(true, false);
  call_on_frame();
  g_fake.now_us += 20001u + 100000u;
  g_fake.sample.sample_time_us += 100u;
  g_fake.sample.i_A[2] = -3.0f;
  measure("on_period_worst", call_on_period);
  test_print("frames sent by the worst period: ");
  test_print_u32((uint32_t)g_fake.n_sent);
  test_print("\nsizeof(bldc_inv) ");
  test_print_u32((uint32_t)sizeof(bldc_inv));
  test_print("\n");
  const bldc_inv_guard_config guard = {3u, 20000000, 2.0};
  bldc_inv_guard_init(&g_guard, &guard);
  measure("guard_current_f32_trip", call_guard_current_f32);
  bldc_inv_guard_init(&g_guard, &guard);
  measure("guard_current_f64_trip", call_guard_current_f64);
}

int main(void) {
  const int failed = run_inverter_tests();
  test_print("BEGIN VECTORS\n");
  print_frame_vectors();
  test_print("END VECTORS\n");
  measure_costs();
  return failed == 0 ? 0 : 1;
}
