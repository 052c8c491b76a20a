#ifndef BLDC_INV_E2E_H
#define BLDC_INV_E2E_H
/* The E2E alive-counter check of one message stream (in the manner of AUTOSAR E2E Profile 5),
 * after the decoder's CRC and data-ID check. Constant time; any context, one stream per
 * receiver, not re-entrant per receiver. */

#include <stdbool.h>
#include <stdint.h>

#include "bldc_inv/protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Only OK and OK_SOME_LOST may be acted on (bldc_inv_e2e_usable). */
typedef enum {
  BLDC_INV_E2E_OK = 0,             /* counter = last + 1 (or the first good frame) */
  BLDC_INV_E2E_OK_SOME_LOST = 1,   /* counter jumped by 2..max_delta: frames lost between */
  BLDC_INV_E2E_REPEATED = 2,       /* same counter as the last accepted frame */
  BLDC_INV_E2E_WRONG_SEQUENCE = 3, /* jumped by more than max_delta, or went back */
  BLDC_INV_E2E_CRC_ERROR = 4,      /* CRC, length or reserved bits: corrupted */
  BLDC_INV_E2E_WRONG_DATA_ID = 5,  /* for another node or message */
  BLDC_INV_E2E_STALE = 6,          /* older than the receiver's max age when checked */
  BLDC_INV_E2E_BAD_NODE_ID = 7     /* the receiver's own node id is invalid */
} bldc_inv_e2e_status;

typedef struct {
  uint8_t max_delta; /* largest counter jump still accepted */
  bool synced;
  uint8_t last_counter;
} bldc_inv_e2e_receiver;

static inline bool bldc_inv_e2e_usable(bldc_inv_e2e_status s) {
  return s == BLDC_INV_E2E_OK || s == BLDC_INV_E2E_OK_SOME_LOST;
}

void bldc_inv_e2e_init(bldc_inv_e2e_receiver* rx, uint8_t max_delta);
/* Forgets the counter: the next good frame synchronises (a new session). */
void bldc_inv_e2e_reset(bldc_inv_e2e_receiver* rx);
/* Classifies one frame from its decode result and counter. A rejected frame never moves the
 * accepted counter, except WRONG_SEQUENCE, which takes the new counter as the reference so the
 * next in-order frame is accepted again. lost (may be NULL) receives the frames skipped by an
 * OK_SOME_LOST jump, else 0. Staleness is the caller's (it knows the clocks). */
bldc_inv_e2e_status bldc_inv_e2e_check(bldc_inv_e2e_receiver* rx, bldc_inv_codec_status decoded,
                                       uint8_t counter, uint8_t* lost);

#ifdef __cplusplus
}
#endif
#endif /* BLDC_INV_E2E_H */
