#include "fake_port.h"

#include <string.h>

static bool fake_send(void* ctx, const bldc_inv_frame* f) {
  fake_port* p = (fake_port*)ctx;
  if (p->refuse_sends) return false;
  if (p->n_sent < FAKE_PORT_MAX_FRAMES) p->sent[p->n_sent++] = *f;
  return true;
}
static uint64_t fake_now(void* ctx) { return ((fake_port*)ctx)->now_us; }
static void fake_set_bridge(void* ctx, const bldc_inv_bridge* b) {
  fake_port* p = (fake_port*)ctx;
  p->bridge = *b;
  ++p->bridge_calls;
}
static void fake_read(void* ctx, bldc_inv_sample* out) {
  const fake_port* p = (const fake_port*)ctx;
  *out = p->sample;
  if (p->hold_applied) return;
  out->bridge_closed = p->bridge.closed;
  for (int k = 0; k < 3; ++k) out->u_V[k] = p->bridge.u_V[k];
}

void fake_port_init(fake_port* p, bldc_inv_port* port) {
  memset(p, 0, sizeof *p);
  p->sample.bus_V = 48.0f;
  port->ctx = p;
  port->send = fake_send;
  port->now_us = fake_now;
  port->set_bridge = fake_set_bridge;
  port->read_sample = fake_read;
}

int fake_port_count(const fake_port* p, uint32_t base_id) {
  int n = 0;
  for (int k = 0; k < p->n_sent; ++k) n += (p->sent[k].id & ~0xFu) == base_id ? 1 : 0;
  return n;
}

const bldc_inv_frame* fake_port_last(const fake_port* p, uint32_t base_id) {
  for (int k = p->n_sent - 1; k >= 0; --k) {
    if ((p->sent[k].id & ~0xFu) == base_id) return &p->sent[k];
  }
  static const bldc_inv_frame kNone; /* id 0, len 0: fails every check on it */
  return &kNone;
}

void fake_port_clear(fake_port* p) { p->n_sent = 0; }
