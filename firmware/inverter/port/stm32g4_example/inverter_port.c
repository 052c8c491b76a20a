/* Example port of the inverter library onto an STM32G4: FDCAN1 in FD mode with bit-rate switch,
 * TIM1 centre-aligned PWM on the three half-bridges (MOE off opens the bridge), ADC1 injected
 * conversions of the three phase currents and the bus voltage triggered by TIM1 at the PWM
 * centre, TIM2 as the free-running 1 MHz clock, the encoder on TIM3. A skeleton: the scales
 * and the angle are placeholders for the board's own (docs/inverter_firmware.md).
 *
 * Interrupts: the ADC end-of-injected-conversion interrupt is the control period (4 kHz here).
 * It drains the FDCAN receive FIFO through bldc_inv_on_frame, then calls bldc_inv_on_period;
 * the library runs at that one priority only. */

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "bldc_inv/inverter.h"
#include "stm32g4xx_hal.h"

#define PWM_HZ 4000u
#define PERIOD_US (1000000u / PWM_HZ)
#define NODE_ID 1u
/* Board scales (placeholders): a 12-bit ADC across +-50 A and 0..100 V, encoder counts. */
#define CURRENT_A_PER_COUNT (100.0f / 4096.0f)
#define CURRENT_ZERO_COUNTS 2048.0f
#define BUS_V_PER_COUNT (100.0f / 4096.0f)
#define ENCODER_COUNTS_PER_ELEC_TURN 1024u

typedef struct {
  FDCAN_HandleTypeDef* fdcan;
  uint32_t clock_high; /* extends TIM2's 32 bits to 64 */
  uint32_t clock_last;
  float bus_V; /* of the newest sample: also scales the duty */
  float omega_rad_s;
  uint32_t theta_last_counts;
  bldc_inv_bridge pending; /* as last set: preloaded, in force from the next update event */
  bldc_inv_sample sample;
} g4_port;

static g4_port g_port;
static bldc_inv g_inverter;

static uint32_t dlc_of(uint8_t len) {
  return len <= 8u ? FDCAN_DLC_BYTES_8 : len <= 16u ? FDCAN_DLC_BYTES_16 : FDCAN_DLC_BYTES_32;
}

static bool port_send(void* ctx, const bldc_inv_frame* f) {
  g4_port* p = (g4_port*)ctx;
  FDCAN_TxHeaderTypeDef h;
  memset(&h, 0, sizeof h);
  h.Identifier = f->id;
  h.IdType = FDCAN_STANDARD_ID;
  h.TxFrameType = FDCAN_DATA_FRAME;
  h.DataLength = dlc_of(f->len);
  h.ErrorStateIndicator = FDCAN_ESI_ACTIVE;
  h.BitRateSwitch = FDCAN_BRS_ON;
  h.FDFormat = FDCAN_FD_CAN;
  h.TxEventFifoControl = FDCAN_NO_TX_EVENTS;
  return HAL_FDCAN_AddMessageToTxFifoQ(p->fdcan, &h, f->data) == HAL_OK;
}

static uint64_t port_now_us(void* ctx) {
  g4_port* p = (g4_port*)ctx;
  const uint32_t now = board_tim2_count_us();
  if (now < p->clock_last) ++p->clock_high; /* called at least once per 71 min: every period */
  p->clock_last = now;
  return ((uint64_t)p->clock_high << 32) | now;
}

/* Phase voltage -> compare value: u_k / bus around the centre (no dead-time compensation). */
static uint32_t compare_of(float u_V, float bus_V, uint32_t arr) {
  float duty = bus_V > 1.0f ? 0.5f + u_V / bus_V : 0.5f;
  if (duty < 0.0f) duty = 0.0f;
  if (duty > 1.0f) duty = 1.0f;
  return (uint32_t)(duty * (float)arr);
}

static void port_set_bridge(void* ctx, const bldc_inv_bridge* b) {
  g4_port* p = (g4_port*)ctx;
  p->pending = *b;
  if (!b->closed) {
    board_tim1_outputs(0);
    return;
  }
  const uint32_t arr = board_tim1_period_counts();
  board_tim1_set_compare(compare_of(b->u_V[0], p->bus_V, arr), compare_of(b->u_V[1], p->bus_V, arr),
                         compare_of(b->u_V[2], p->bus_V, arr)); /* preloaded: next update */
  board_tim1_outputs(1);
}

static void port_read_sample(void* ctx, bldc_inv_sample* out) {
  *out = ((const g4_port*)ctx)->sample;
}

/* Start-up, after the HAL has configured the peripherals; false when the library refused. */
bool inverter_port_start(FDCAN_HandleTypeDef* fdcan);
bool inverter_port_start(FDCAN_HandleTypeDef* fdcan) {
  memset(&g_port, 0, sizeof g_port);
  g_port.fdcan = fdcan;
  bldc_inv_port port = {&g_port, port_send, port_now_us, port_set_bridge, port_read_sample};
  bldc_inv_config c;
  bldc_inv_default_config(&c, NODE_ID);
  c.period_us = PERIOD_US;
  c.trip_current_A = 40.0f;
  return bldc_inv_init(&g_inverter, &c, &port) == BLDC_INV_INIT_OK;
}

/* The control period: ADC1 injected conversions done (called from its interrupt). */
void inverter_port_adc_done(void);
void inverter_port_adc_done(void) {
  g4_port* p = &g_port;
  bldc_inv_sample* s = &p->sample;
  /* What drove the period ending now: the set-point written in the previous interrupt, taken
   * over by the update event since (this interrupt's own writes act from the next one). */
  s->bridge_closed = p->pending.closed;
  for (int k = 0; k < 3; ++k) s->u_V[k] = p->pending.closed ? p->pending.u_V[k] : 0.0f;
  for (int k = 0; k < 3; ++k) {
    s->i_A[k] = ((float)board_adc_injected(k + 1) - CURRENT_ZERO_COUNTS) * CURRENT_A_PER_COUNT;
  }
  p->bus_V = (float)board_adc_injected(4) * BUS_V_PER_COUNT;
  s->bus_V = p->bus_V;
  const uint32_t counts = board_tim3_encoder_count() % ENCODER_COUNTS_PER_ELEC_TURN;
  s->theta_rad = (float)counts * (6.2831853f / (float)ENCODER_COUNTS_PER_ELEC_TURN);
  const int32_t step = (int32_t)counts - (int32_t)p->theta_last_counts;
  p->theta_last_counts = counts;
  /* Speed from the angle step per period, unwrapped by half a turn. */
  int32_t d = step;
  if (d > (int32_t)(ENCODER_COUNTS_PER_ELEC_TURN / 2u)) d -= (int32_t)ENCODER_COUNTS_PER_ELEC_TURN;
  if (d < -(int32_t)(ENCODER_COUNTS_PER_ELEC_TURN / 2u)) d += (int32_t)ENCODER_COUNTS_PER_ELEC_TURN;
  s->omega_rad_s = (float)d * (6.2831853f / (float)ENCODER_COUNTS_PER_ELEC_TURN) * (float)PWM_HZ;
  s->sample_time_us = board_tim2_count_us();
  s->hw_fault_bits = 0u; /* e.g. the gate driver's fault pin: BLDC_INV_STATUS_HW_FAULT */

  FDCAN_RxHeaderTypeDef h;
  bldc_inv_frame f;
  while (HAL_FDCAN_GetRxFifoFillLevel(p->fdcan, FDCAN_RX_FIFO0) > 0u &&
         HAL_FDCAN_GetRxMessage(p->fdcan, FDCAN_RX_FIFO0, &h, f.data) == HAL_OK) {
    f.id = h.Identifier;
    f.extended = h.IdType != FDCAN_STANDARD_ID;
    f.fd = h.FDFormat == FDCAN_FD_CAN;
    f.brs = h.BitRateSwitch == FDCAN_BRS_ON;
    f.len = h.DataLength == FDCAN_DLC_BYTES_16   ? 16u
            : h.DataLength == FDCAN_DLC_BYTES_32 ? 32u
                                                 : 8u;
    (void)bldc_inv_on_frame(&g_inverter, &f);
  }
  bldc_inv_on_period(&g_inverter);
}
