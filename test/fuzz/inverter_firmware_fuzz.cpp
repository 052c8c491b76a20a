// Fuzz target: the inverter firmware library's frame handler (firmware/inverter,
// bldc_inv_on_frame) with its period call between frames, through a recording port. The input
// is a sequence of steps; each step's first byte picks:
//   low 2 bits 0  a raw frame (id, flags, length, bytes) to on_frame;
//              1  a Command from input values, encoded (so it passes the CRC) to on_frame;
//              2  a period: the clock and the sample move on (currents from the input), then
//                 on_period;
//              3  the clock jumps (watchdog, Heartbeat), then the service call.
// Invariants after every step: every frame the library sent is one of its own three messages,
// of the right length, with a valid E2E CRC; the bridge is closed only with finite voltages
// inside the wire's range, never while the over-current latch or the watchdog holds, nor while
// the guard coasts; after a service call an armed watchdog's deadline lies ahead of the clock;
// the counters never exceed the calls that could have moved them, and the protections' are
// the guard's (bldc_inv/guard.h).

#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "bldc_inv/inverter.h"
#include "fuzz_support.hpp"

namespace {

using bldc::fuzz::ByteReader;

constexpr std::uint8_t kNode = 6;

struct Port {
  std::uint64_t now_us = 0;
  bldc_inv_sample sample{};
  bldc_inv_bridge bridge{};
  bool refuse = false;
  std::uint64_t frames = 0;
};

void Require(bool ok) {
  if (!ok) std::abort();
}

void CheckSent(const bldc_inv_frame& f) {
  std::uint8_t len = 0;
  bldc_inv_message m = BLDC_INV_MSG_FAULT;
  switch (f.id & ~0xFu) {
    case BLDC_INV_FAULT_BASE_ID:
      len = BLDC_INV_FAULT_BYTES;
      m = BLDC_INV_MSG_FAULT;
      break;
    case BLDC_INV_FEEDBACK_BASE_ID:
      len = BLDC_INV_FEEDBACK_BYTES;
      m = BLDC_INV_MSG_FEEDBACK;
      break;
    case BLDC_INV_HEARTBEAT_BASE_ID:
      len = BLDC_INV_HEARTBEAT_BYTES;
      m = BLDC_INV_MSG_HEARTBEAT;
      break;
    default:
      Require(false);  // the inverter sends nothing else
  }
  Require((f.id & 0xFu) == kNode && f.len == len && f.fd && !f.extended);
  const std::uint16_t crc = bldc_inv_crc16(bldc_inv_data_id(m, kNode), f.data + 2, f.len - 2u);
  Require(f.data[0] == (crc & 0xFFu) && f.data[1] == (crc >> 8));
}

bool Send(void* ctx, const bldc_inv_frame* f) {
  auto* p = static_cast<Port*>(ctx);
  CheckSent(*f);
  ++p->frames;
  return !p->refuse;
}
std::uint64_t Now(void* ctx) { return static_cast<Port*>(ctx)->now_us; }
void SetBridge(void* ctx, const bldc_inv_bridge* b) { static_cast<Port*>(ctx)->bridge = *b; }
void ReadSample(void* ctx, bldc_inv_sample* out) { *out = static_cast<Port*>(ctx)->sample; }

/// After a watchdog check at now_us: an armed, untripped watchdog is due later than now.
void RequireWatchdogAhead(const bldc_inv_guard& g, std::uint64_t now_us) {
  const std::int64_t deadline_ns = bldc_inv_guard_watchdog_deadline_ns(&g);
  Require(deadline_ns == INT64_MAX || deadline_ns > static_cast<std::int64_t>(now_us) * 1000);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader in(data, size);
  Port p;
  p.sample.bus_V = 48.0f;
  bldc_inv_config c{};
  bldc_inv_default_config(&c, kNode);
  c.hold_periods = in.Take<std::uint8_t>() % 5u;
  c.watchdog_us = in.Take<std::uint16_t>();
  c.trip_current_A = static_cast<float>(in.Take<std::uint8_t>() % 50u);
  c.heartbeat_us = in.Take<std::uint16_t>();
  const bldc_inv_port port{&p, Send, Now, SetBridge, ReadSample};
  bldc_inv inv{};
  if (bldc_inv_init(&inv, &c, &port) != BLDC_INV_INIT_OK) return 0;
  const bldc_inv_guard* guard = bldc_inv_get_guard(&inv);
  std::uint64_t frames_in = 0;
  std::uint64_t periods = 0;
  for (int step = 0; step < 256 && in.Remaining() > 0; ++step) {
    const auto kind = in.Take<std::uint8_t>();
    switch (kind & 3u) {
      case 0: {
        bldc_inv_frame f{};
        f.id = in.Take<std::uint16_t>() & 0x7FFu;
        const auto flags = in.Take<std::uint8_t>();
        f.extended = (flags & 1u) != 0;
        f.fd = (flags & 2u) == 0;
        f.brs = true;
        f.len = static_cast<std::uint8_t>(in.Take<std::uint8_t>() % (BLDC_INV_FRAME_MAX_BYTES + 1));
        in.TakeBytes(f.data, f.len);
        (void)bldc_inv_on_frame(&inv, &f);
        ++frames_in;
        break;
      }
      case 1: {
        bldc_inv_command m{};
        m.alive_counter = in.Take<std::uint8_t>();
        const auto flags = in.Take<std::uint8_t>();
        m.enable = (flags & 1u) != 0;
        m.sync_request = (flags & 2u) != 0;
        m.mode = static_cast<std::uint8_t>((flags >> 2) % (BLDC_INV_MODE_MAX + 1));
        for (auto& u : m.u_raw) u = in.Take<std::int16_t>();
        m.basis_time_us = inv.latest_sample_time_us - in.Take<std::uint16_t>();
        bldc_inv_frame f{};
        Require(bldc_inv_encode_command(&m, kNode, &f) == BLDC_INV_CODEC_OK);
        const bldc_inv_rx rx = bldc_inv_on_frame(&inv, &f);
        if (rx == BLDC_INV_RX_SETPOINT && m.enable && !bldc_inv_guard_over_current(guard) &&
            inv.hw_fault_bits == 0u) {
          for (int k = 0; k < 3; ++k) {
            Require(p.bridge.u_V[k] == static_cast<float>(m.u_raw[k]) * BLDC_INV_VOLT_SCALE_V);
          }
        }
        ++frames_in;
        break;
      }
      case 2: {
        p.now_us += c.period_us;
        p.sample.sample_time_us += c.period_us;
        for (float& i : p.sample.i_A) i = static_cast<float>(in.Take<std::int16_t>()) * 0.01f;
        p.sample.theta_rad = static_cast<float>(in.Take<std::uint16_t>()) * 1e-3f;
        p.sample.omega_rad_s = static_cast<float>(in.Take<std::int16_t>());
        p.sample.hw_fault_bits = (kind & 0x80u) != 0 ? BLDC_INV_STATUS_HW_FAULT : 0u;
        p.refuse = (kind & 0x40u) != 0;
        bldc_inv_on_period(&inv);
        ++periods;
        RequireWatchdogAhead(*guard, p.now_us);
        break;
      }
      default:
        p.now_us += in.Take<std::uint16_t>() * 16u;
        bldc_inv_service(&inv);
        RequireWatchdogAhead(*guard, p.now_us);
        break;
    }
    if (p.bridge.closed) {
      Require(!bldc_inv_guard_over_current(guard) && !bldc_inv_guard_watchdog_tripped(guard));
      Require(!bldc_inv_guard_coasting(guard));
      for (const float u : p.bridge.u_V) Require(u >= -327.69f && u <= 327.68f);
    } else {
      for (const float u : p.bridge.u_V) Require(u == 0.0f);
    }
    const bldc_inv_counters& n = *bldc_inv_get_counters(&inv);
    Require(n.commands + n.e2e_rejected <= frames_in);
    Require(n.setpoints + n.stale_setpoints + n.sync_requests == n.commands);
    Require(n.feedbacks_sent + n.encode_failures <= periods + n.sync_requests);
    const bldc_inv_guard_counters& g = *bldc_inv_guard_get_counters(guard);
    Require(n.setpoints == g.setpoints && n.stale_setpoints == g.stale_setpoints &&
            n.coast_events == g.coast_events && n.coast_periods == g.coast_periods &&
            n.watchdog_trips == g.watchdog_trips && n.over_current_trips == g.over_current_trips);
    Require(g.coast_periods <= periods && g.over_current_trips <= periods);
  }
  return 0;
}
