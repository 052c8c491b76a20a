#ifndef BLDC_INV_TEST_FAKE_PORT_H
#define BLDC_INV_TEST_FAKE_PORT_H
/* A port that records: the frames sent, the bridge as last set, a settable clock and sample.
 * Unless hold_applied is set, a sample reports the bridge as last set as what drove its period
 * (a stage without delay); with it, the sample's own bridge_closed and u_V are reported. */

#include "bldc_inv/inverter.h"

#define FAKE_PORT_MAX_FRAMES 32

typedef struct {
  uint64_t now_us;
  bldc_inv_sample sample;
  bldc_inv_bridge bridge;
  int bridge_calls;
  bldc_inv_frame sent[FAKE_PORT_MAX_FRAMES];
  int n_sent;
  bool refuse_sends;
  bool hold_applied;
} fake_port;

void fake_port_init(fake_port* p, bldc_inv_port* port);
/* Frames of one message type sent since the last clear, and the newest of them (an all-zero
 * frame when there is none). */
int fake_port_count(const fake_port* p, uint32_t base_id);
const bldc_inv_frame* fake_port_last(const fake_port* p, uint32_t base_id);
void fake_port_clear(fake_port* p);

#endif
