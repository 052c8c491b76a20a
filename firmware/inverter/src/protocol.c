#include "bldc_inv/protocol.h"

#include <string.h>

/* Little-endian field access. */
static void put_u16(uint8_t* d, uint32_t at, uint16_t v) {
  d[at] = (uint8_t)(v & 0xFFu);
  d[at + 1u] = (uint8_t)(v >> 8);
}
static void put_u32(uint8_t* d, uint32_t at, uint32_t v) {
  for (uint32_t k = 0; k < 4u; ++k) d[at + k] = (uint8_t)(v >> (8u * k));
}
static uint16_t get_u16(const uint8_t* d, uint32_t at) {
  return (uint16_t)((uint32_t)d[at] | ((uint32_t)d[at + 1u] << 8));
}
static uint32_t get_u32(const uint8_t* d, uint32_t at) {
  uint32_t v = 0;
  for (uint32_t k = 0; k < 4u; ++k) v |= (uint32_t)d[at + k] << (8u * k);
  return v;
}

/* Finite without libm: NaN fails x == x, an infinity fails the range check below. */
static bool is_finite(float x) { return x == x && x <= 3.4028235e38f && x >= -3.4028235e38f; }

/* Rounds x to the nearest integer, halves away from zero, for |x| < 2^31 (x - trunc(x) is
 * exact for a float, so there is no double rounding of x + 0.5f). */
static int32_t round_half_away(float x) {
  const int32_t t = (int32_t)x;
  const float frac = x - (float)t;
  if (frac >= 0.5f) return t + 1;
  if (frac <= -0.5f) return t - 1;
  return t;
}

/* value / scale rounded into [lo, hi]; false when non-finite or outside. */
static bool quantize(float value, float scale, float lo, float hi, int32_t* out) {
  if (!is_finite(value)) return false;
  const float q = value / scale;
  /* Compare before the cast: the range is checked on the rounded value's bounds. */
  if (!(q > lo - 0.5f && q < hi + 0.5f)) return false;
  const int32_t r = round_half_away(q);
  if ((float)r < lo || (float)r > hi) return false;
  *out = r;
  return true;
}

static bool quantize_i16(float value, float scale, uint16_t* out) {
  int32_t q = 0;
  if (!quantize(value, scale, -32768.0f, 32767.0f, &q)) return false;
  *out = (uint16_t)(int16_t)q;
  return true;
}

uint32_t bldc_inv_can_id(bldc_inv_message m, uint8_t node_id) {
  if (node_id > BLDC_INV_MAX_NODE_ID) return 0;
  switch (m) {
    case BLDC_INV_MSG_FAULT:
      return BLDC_INV_FAULT_BASE_ID + node_id;
    case BLDC_INV_MSG_COMMAND:
      return BLDC_INV_COMMAND_BASE_ID + node_id;
    case BLDC_INV_MSG_FEEDBACK:
      return BLDC_INV_FEEDBACK_BASE_ID + node_id;
    case BLDC_INV_MSG_HEARTBEAT:
      return BLDC_INV_HEARTBEAT_BASE_ID + node_id;
  }
  return 0;
}

uint16_t bldc_inv_data_id(bldc_inv_message m, uint8_t node_id) {
  return (uint16_t)(BLDC_INV_E2E_DATA_ID_PREFIX | bldc_inv_can_id(m, node_id));
}

static uint16_t crc_step(uint16_t crc, uint8_t b) {
  crc = (uint16_t)(crc ^ ((uint32_t)b << 8));
  for (int k = 0; k < 8; ++k) {
    const uint32_t shifted = (uint32_t)crc << 1;
    crc = (uint16_t)((crc & 0x8000u) != 0u ? shifted ^ 0x1021u : shifted);
  }
  return crc;
}

uint16_t bldc_inv_crc16(uint16_t data_id, const uint8_t* bytes, uint32_t n) {
  uint16_t crc = 0xFFFFu;
  crc = crc_step(crc, (uint8_t)(data_id & 0xFFu));
  crc = crc_step(crc, (uint8_t)(data_id >> 8));
  for (uint32_t k = 0; k < n; ++k) crc = crc_step(crc, bytes[k]);
  return crc;
}

static void begin(bldc_inv_frame* f, bldc_inv_message m, uint8_t node_id, uint8_t len,
                  uint8_t counter) {
  f->id = bldc_inv_can_id(m, node_id);
  f->extended = false;
  f->fd = true;
  f->brs = true;
  f->len = len;
  memset(f->data, 0, sizeof f->data);
  f->data[2] = counter;
}

static void seal(bldc_inv_frame* f, bldc_inv_message m, uint8_t node_id) {
  put_u16(f->data, 0, bldc_inv_crc16(bldc_inv_data_id(m, node_id), f->data + 2, f->len - 2u));
}

static bldc_inv_codec_status check(const bldc_inv_frame* f, bldc_inv_message m, uint8_t node_id,
                                   uint8_t len) {
  if (node_id > BLDC_INV_MAX_NODE_ID) return BLDC_INV_CODEC_BAD_NODE_ID;
  if (f->extended || !f->fd || f->id != bldc_inv_can_id(m, node_id)) {
    return BLDC_INV_CODEC_WRONG_ID;
  }
  if (f->len != len) return BLDC_INV_CODEC_BAD_LENGTH;
  const uint16_t crc = bldc_inv_crc16(bldc_inv_data_id(m, node_id), f->data + 2, len - 2u);
  if (crc != get_u16(f->data, 0)) return BLDC_INV_CODEC_CRC_ERROR;
  return BLDC_INV_CODEC_OK;
}

bldc_inv_codec_status bldc_inv_encode_command(const bldc_inv_command* m, uint8_t node_id,
                                              bldc_inv_frame* out) {
  if (node_id > BLDC_INV_MAX_NODE_ID) return BLDC_INV_CODEC_BAD_NODE_ID;
  if (m->mode > BLDC_INV_MODE_MAX) return BLDC_INV_CODEC_OUT_OF_RANGE;
  begin(out, BLDC_INV_MSG_COMMAND, node_id, BLDC_INV_COMMAND_BYTES, m->alive_counter);
  out->data[3] = (uint8_t)((m->enable ? BLDC_INV_FLAG_ENABLE : 0u) |
                           (m->sync_request ? BLDC_INV_FLAG_SYNC_REQUEST : 0u));
  out->data[4] = m->mode;
  for (uint32_t k = 0; k < 3u; ++k) put_u16(out->data, 6u + 2u * k, (uint16_t)m->u_raw[k]);
  put_u32(out->data, 12, m->basis_time_us);
  seal(out, BLDC_INV_MSG_COMMAND, node_id);
  return BLDC_INV_CODEC_OK;
}

bldc_inv_codec_status bldc_inv_decode_command(const bldc_inv_frame* f, uint8_t node_id,
                                              bldc_inv_command* out) {
  const bldc_inv_codec_status s = check(f, BLDC_INV_MSG_COMMAND, node_id, BLDC_INV_COMMAND_BYTES);
  if (s != BLDC_INV_CODEC_OK) return s;
  const uint8_t flags = f->data[3];
  if ((flags & (uint8_t)~(BLDC_INV_FLAG_ENABLE | BLDC_INV_FLAG_SYNC_REQUEST)) != 0u ||
      f->data[4] > BLDC_INV_MODE_MAX || f->data[5] != 0u) {
    return BLDC_INV_CODEC_BAD_FIELD;
  }
  out->alive_counter = f->data[2];
  out->enable = (flags & BLDC_INV_FLAG_ENABLE) != 0u;
  out->sync_request = (flags & BLDC_INV_FLAG_SYNC_REQUEST) != 0u;
  out->mode = f->data[4];
  for (uint32_t k = 0; k < 3u; ++k) out->u_raw[k] = (int16_t)get_u16(f->data, 6u + 2u * k);
  out->basis_time_us = get_u32(f->data, 12);
  return BLDC_INV_CODEC_OK;
}

bldc_inv_codec_status bldc_inv_encode_feedback(const bldc_inv_feedback* m, uint8_t node_id,
                                               bldc_inv_frame* out) {
  if (node_id > BLDC_INV_MAX_NODE_ID) return BLDC_INV_CODEC_BAD_NODE_ID;
  uint16_t i[3];
  uint16_t u[3];
  for (uint32_t k = 0; k < 3u; ++k) {
    if (!quantize_i16(m->i_A[k], BLDC_INV_CURRENT_SCALE_A, &i[k]) ||
        !quantize_i16(m->u_V[k], BLDC_INV_VOLT_SCALE_V, &u[k])) {
      return BLDC_INV_CODEC_OUT_OF_RANGE;
    }
  }
  if (!is_finite(m->theta_rad)) return BLDC_INV_CODEC_OUT_OF_RANGE;
  /* Whole turns of the angle drop out of the 16-bit count: counts mod 65536. */
  const float turns = m->theta_rad * (1.0f / 6.28318530718f);
  if (!(turns > -8388608.0f && turns < 8388608.0f)) return BLDC_INV_CODEC_OUT_OF_RANGE;
  float frac = turns - (float)(int32_t)turns;
  if (frac < 0.0f) frac += 1.0f;
  const uint16_t theta =
      (uint16_t)((uint32_t)round_half_away(frac * BLDC_INV_THETA_COUNTS_PER_TURN) & 0xFFFFu);
  int32_t omega = 0;
  int32_t bus = 0;
  if (!quantize(m->omega_rad_s, BLDC_INV_OMEGA_SCALE_RAD_S, -2147483648.0f, 2147483520.0f,
                &omega) ||
      !quantize(m->bus_V, BLDC_INV_VOLT_SCALE_V, 0.0f, 65535.0f, &bus)) {
    return BLDC_INV_CODEC_OUT_OF_RANGE;
  }
  begin(out, BLDC_INV_MSG_FEEDBACK, node_id, BLDC_INV_FEEDBACK_BYTES, m->alive_counter);
  out->data[3] = m->bridge_on ? BLDC_INV_FLAG_BRIDGE_ON : 0u;
  for (uint32_t k = 0; k < 3u; ++k) put_u16(out->data, 4u + 2u * k, i[k]);
  put_u16(out->data, 10, theta);
  put_u32(out->data, 12, (uint32_t)omega);
  put_u16(out->data, 16, (uint16_t)bus);
  for (uint32_t k = 0; k < 3u; ++k) put_u16(out->data, 18u + 2u * k, u[k]);
  put_u32(out->data, 24, m->status);
  put_u32(out->data, 28, m->sample_time_us);
  seal(out, BLDC_INV_MSG_FEEDBACK, node_id);
  return BLDC_INV_CODEC_OK;
}

bldc_inv_codec_status bldc_inv_encode_heartbeat(const bldc_inv_heartbeat* m, uint8_t node_id,
                                                bldc_inv_frame* out) {
  if (node_id > BLDC_INV_MAX_NODE_ID) return BLDC_INV_CODEC_BAD_NODE_ID;
  begin(out, BLDC_INV_MSG_HEARTBEAT, node_id, BLDC_INV_HEARTBEAT_BYTES, m->alive_counter);
  out->data[3] = m->state;
  put_u32(out->data, 4, m->uptime_ms);
  seal(out, BLDC_INV_MSG_HEARTBEAT, node_id);
  return BLDC_INV_CODEC_OK;
}

bldc_inv_codec_status bldc_inv_encode_fault(const bldc_inv_fault* m, uint8_t node_id,
                                            bldc_inv_frame* out) {
  if (node_id > BLDC_INV_MAX_NODE_ID) return BLDC_INV_CODEC_BAD_NODE_ID;
  begin(out, BLDC_INV_MSG_FAULT, node_id, BLDC_INV_FAULT_BYTES, m->alive_counter);
  put_u32(out->data, 4, m->fault_bits);
  seal(out, BLDC_INV_MSG_FAULT, node_id);
  return BLDC_INV_CODEC_OK;
}
