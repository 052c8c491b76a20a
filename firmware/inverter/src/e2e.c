#include "bldc_inv/e2e.h"

void bldc_inv_e2e_init(bldc_inv_e2e_receiver* rx, uint8_t max_delta) {
  rx->max_delta = max_delta;
  rx->synced = false;
  rx->last_counter = 0;
}

void bldc_inv_e2e_reset(bldc_inv_e2e_receiver* rx) { rx->synced = false; }

bldc_inv_e2e_status bldc_inv_e2e_check(bldc_inv_e2e_receiver* rx, bldc_inv_codec_status decoded,
                                       uint8_t counter, uint8_t* lost) {
  if (lost != 0) *lost = 0;
  switch (decoded) {
    case BLDC_INV_CODEC_OK:
      break;
    case BLDC_INV_CODEC_WRONG_ID:
      return BLDC_INV_E2E_WRONG_DATA_ID;
    case BLDC_INV_CODEC_BAD_NODE_ID:
      return BLDC_INV_E2E_BAD_NODE_ID;
    default: /* length, CRC, reserved bits: the frame is corrupted */
      return BLDC_INV_E2E_CRC_ERROR;
  }
  if (!rx->synced) {
    rx->synced = true;
    rx->last_counter = counter;
    return BLDC_INV_E2E_OK;
  }
  const uint8_t delta = (uint8_t)(counter - rx->last_counter);
  if (delta == 0u) return BLDC_INV_E2E_REPEATED;
  rx->last_counter = counter; /* also on a jump too far: resynchronise on it */
  if (delta > rx->max_delta) return BLDC_INV_E2E_WRONG_SEQUENCE;
  if (delta == 1u) return BLDC_INV_E2E_OK;
  if (lost != 0) *lost = (uint8_t)(delta - 1u);
  return BLDC_INV_E2E_OK_SOME_LOST;
}
