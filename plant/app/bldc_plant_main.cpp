/// bldc-plant: the emulator process. The SUNDIALS motor behind an AF_UNIX socket for one drive
/// at a time, or as a virtual CAN FD inverter on a SocketCAN interface (--can-if), lockstep or
/// real time, with its true state published on LCM. Thin: parsing, wiring and reporting; the
/// loops live in EmulatorServer and CanInverterServer.

#include <fmt/core.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <span>
#include <stdexcept>

#include "bldc/rt/cpu_latency_guard.hpp"
#include "bldc/rt/stop_flag.hpp"
#include "bldc/transport/can_socket_bus.hpp"
#include "bldc/wire/can_inverter_protocol.hpp"
#include "can_inverter_server.hpp"
#include "emulator_server.hpp"
#include "plant_app_options.hpp"
#include "truth_publisher.hpp"

namespace app = bldc::plant::app;

int main(int argc, char** argv) {
  const app::ParseOutcome parsed = app::ParsePlantAppOptions(argc, argv);
  if (parsed.exit_code >= 0) {
    if (!parsed.message.empty()) {
      std::fputs(parsed.message.c_str(), parsed.exit_code == 0 ? stdout : stderr);
      std::fputc('\n', parsed.exit_code == 0 ? stdout : stderr);
    }
    return parsed.exit_code;
  }
  const app::PlantAppOptions& o = parsed.options;
  if (!bldc::rt::InstallStopSignalHandlers()) {
    std::perror("bldc-plant: cannot install SIGINT/SIGTERM handlers");
    return 1;
  }

  std::unique_ptr<app::TruthQueue> queue;
  std::unique_ptr<app::TruthPublisher> publisher;
  std::unique_ptr<app::EmulatorServer> server;
  std::unique_ptr<bldc::transport::SocketCanBus> can_bus;
  std::unique_ptr<app::CanInverterServer> inverter;
  const bool on_can = !o.can_interface.empty();
  try {
    if (o.lcm) {
      queue = std::make_unique<app::TruthQueue>();
      app::PlantParamsInfo info;
      info.name = o.name;
      info.params = o.params;
      info.period_us = o.period_us;
      info.timing = bldc::core::ToString(o.timing);
      info.noise_mode = o.noise ? "snr" : "none";
      info.snr_db = o.snr_db;
      info.seed = static_cast<std::int64_t>(o.seed);
      info.tau_load_Nm = o.load_Nm;
      publisher = std::make_unique<app::TruthPublisher>(o.lcm_url, info, *queue);
    }
    if (on_can) {
      const std::uint32_t command_id = bldc::wire::InverterCanId(
          bldc::wire::InverterMessage::kCommand, static_cast<std::uint8_t>(o.node_id));
      can_bus = std::make_unique<bldc::transport::SocketCanBus>(
          o.can_interface, std::span<const std::uint32_t>(&command_id, 1));
      if (!can_bus->FdEnabled()) {
        fmt::print(stderr,
                   "bldc-plant: {} does not carry CAN FD frames (MTU 16); the inverter "
                   "protocol needs CAN FD: ip link set {} mtu 72 (vcan) or ... fd on\n",
                   o.can_interface, o.can_interface);
        return 1;
      }
      inverter = std::make_unique<app::CanInverterServer>(o, *can_bus, queue.get());
    } else {
      server = std::make_unique<app::EmulatorServer>(o, queue.get());
    }
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "bldc-plant: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "bldc-plant: {}\n", e.what());
    return on_can ? 1 : 2;
  }
  if (!o.quiet) fmt::print(stderr, "bldc-plant: {}\n", app::DescribeOptions(o));
  // Before the loop thread pins itself / raises its priority, so this thread inherits neither.
  if (publisher) publisher->Start();
  // In real time the emulator wakes every period too: keep the CPUs out of deep idle states.
  std::unique_ptr<bldc::rt::CpuLatencyGuard> latency_guard;
  if (o.timing == bldc::core::Timing::kRealtime) {
    latency_guard = std::make_unique<bldc::rt::CpuLatencyGuard>(0);
  }
  const int code = on_can ? inverter->Run() : server->Run();
  if (publisher) publisher->Stop();
  if (!o.quiet) {
    fmt::print(stderr, "{}\n", on_can ? inverter->SummaryLine() : server->SummaryLine());
  }
  return code;
}
