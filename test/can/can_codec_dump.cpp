// Test-only: encodes a fixed set of inverter frames with known values and prints them as
// candump -L lines to <out>.log and the values each frame carries to <out>.json, for
// test/can/dbc_check.py to decode with cantools against drivers/can/bldc_inverter.dbc.

#include <cstdio>
#include <string>

#include "bldc/wire/can_inverter_protocol.hpp"

namespace {

using namespace bldc::wire;

void PrintFrame(std::FILE* log, const CanFrame& f, int index) {
  std::fprintf(log, "(%d.000000) vcan0 %03X##%d", index + 1, static_cast<unsigned>(f.id),
               f.brs ? 1 : 0);
  for (std::size_t k = 0; k < f.len; ++k) std::fprintf(log, "%02X", f.data[k]);
  std::fprintf(log, "\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: can_codec_dump <output prefix>\n");
    return 2;
  }
  const std::string prefix = argv[1];
  std::FILE* log = std::fopen((prefix + ".log").c_str(), "w");
  std::FILE* json = std::fopen((prefix + ".json").c_str(), "w");
  if (log == nullptr || json == nullptr) {
    std::fprintf(stderr, "can_codec_dump: cannot write %s.log / .json\n", prefix.c_str());
    return 1;
  }
  std::fprintf(json, "[\n");
  int index = 0;
  const auto emit = [&](const CanFrame& f, const std::string& values) {
    PrintFrame(log, f, index);
    std::fprintf(json, "%s  {\"id\": %u, \"values\": {%s}}", index == 0 ? "" : ",\n",
                 static_cast<unsigned>(f.id), values.c_str());
    ++index;
  };
  char buf[1024];
  for (std::uint8_t node : {std::uint8_t{0}, std::uint8_t{5}, std::uint8_t{15}}) {
    CanFrame f{};
    InverterCommand c{};
    c.alive_counter = static_cast<std::uint8_t>(17 + node);
    c.enable = node != 5;
    c.sync_request = node == 5;
    c.mode = static_cast<DriveModeCode>(node % 4);
    c.u_V = {12.34, -200.5, 0.01 * node};
    c.basis_time_us = 0xF000'0000u + 12345u * node;  // past 2^31: unsigned in the DBC too
    if (Encode(c, node, f) != CanCodecStatus::kOk) return 1;
    InverterCommand d{};
    if (Decode(f, node, d) != CanCodecStatus::kOk) return 1;
    std::snprintf(buf, sizeof(buf),
                  "\"Cmd_Counter\": %u, \"Cmd_Enable\": %d, \"Cmd_SyncRequest\": %d, \"Cmd_Mode\": "
                  "%u, \"Cmd_Ua\": %.6f, "
                  "\"Cmd_Ub\": %.6f, \"Cmd_Uc\": %.6f, \"Cmd_BasisTime\": %u, \"Cmd_Crc\": %u",
                  d.alive_counter, d.enable ? 1 : 0, d.sync_request ? 1 : 0,
                  static_cast<unsigned>(d.mode), d.u_V[0], d.u_V[1], d.u_V[2], d.basis_time_us,
                  static_cast<unsigned>(f.data[0] | (f.data[1] << 8)));
    emit(f, buf);

    InverterFeedback m{};
    m.alive_counter = static_cast<std::uint8_t>(200 + node);
    m.bridge_enabled = true;
    m.i_A = {1.25, -3.5, 2.25 + node};
    m.theta_rad = 1.0 + 0.3 * node;
    m.omega_rad_s = -523.599 + node;
    m.bus_V = 48.0 + node;
    m.u_V = {-11.11, 22.22, 0.5};
    m.status = 0x80000001u + node;
    m.sample_time_us = 4'000'000'000u + node;
    if (Encode(m, node, f) != CanCodecStatus::kOk) return 1;
    InverterFeedback e{};
    if (Decode(f, node, e) != CanCodecStatus::kOk) return 1;
    std::snprintf(
        buf, sizeof(buf),
        "\"Fb_Counter\": %u, \"Fb_BridgeEnabled\": %d, \"Fb_Ia\": %.6f, \"Fb_Ib\": %.6f, "
        "\"Fb_Ic\": %.6f, \"Fb_Theta\": %.9f, \"Fb_Omega\": %.6f, \"Fb_BusVoltage\": %.6f, "
        "\"Fb_Ua\": %.6f, \"Fb_Ub\": %.6f, \"Fb_Uc\": %.6f, \"Fb_Status\": %u, "
        "\"Fb_SampleTime\": %u, \"Fb_Crc\": %u",
        e.alive_counter, e.bridge_enabled ? 1 : 0, e.i_A[0], e.i_A[1], e.i_A[2], e.theta_rad,
        e.omega_rad_s, e.bus_V, e.u_V[0], e.u_V[1], e.u_V[2], e.status, e.sample_time_us,
        static_cast<unsigned>(f.data[0] | (f.data[1] << 8)));
    emit(f, buf);

    if (Encode(InverterHeartbeat{static_cast<std::uint8_t>(node + 1), 2, 86'400'000u + node}, node,
               f) != CanCodecStatus::kOk) {
      return 1;
    }
    std::snprintf(
        buf, sizeof(buf), "\"Hb_Counter\": %u, \"Hb_State\": 2, \"Hb_Uptime\": %u, \"Hb_Crc\": %u",
        node + 1u, 86'400'000u + node, static_cast<unsigned>(f.data[0] | (f.data[1] << 8)));
    emit(f, buf);

    if (Encode(InverterFault{static_cast<std::uint8_t>(node + 2), 0x00C0FFEEu + node}, node, f) !=
        CanCodecStatus::kOk) {
      return 1;
    }
    std::snprintf(buf, sizeof(buf), "\"Flt_Counter\": %u, \"Flt_Bits\": %u, \"Flt_Crc\": %u",
                  node + 2u, 0x00C0FFEEu + node,
                  static_cast<unsigned>(f.data[0] | (f.data[1] << 8)));
    emit(f, buf);
  }
  std::fprintf(json, "\n]\n");
  std::fclose(log);
  std::fclose(json);
  return 0;
}
