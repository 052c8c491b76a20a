#include "bldc/core/fault.hpp"

#include <array>

namespace bldc::core {
namespace {

constexpr std::array<FaultInfo, 14> kTable{{
    {FaultCode::kLinkLost, "link_lost",
     "the driver reports the link down: emulator socket closed or failed, CAN interface gone or "
     "down, no usable CAN frame for --can-watchdog-ms",
     "the cycle the driver reports it", true},
    {FaultCode::kFeedbackTimeout, "feedback_timeout",
     "no fresh sample: lockstep, one reply later than --lockstep-timeout-ms; real time, more "
     "than --max-missed consecutive periods",
     "lockstep: the reply timeout; real time: (max_missed + 1) periods", true},
    {FaultCode::kProtocolError, "protocol_error",
     "a malformed, truncated or out-of-sequence emulator frame", "the cycle it arrives", true},
    {FaultCode::kPeerFault, "peer_fault",
     "the power stage reports status bits: its command watchdog (0x1), plant failure (0x2), "
     "an unusable set-point (0x4), its over-current trip (0x8); a CAN Fault frame",
     "the cycle the report arrives", true},
    {FaultCode::kBusOff, "bus_off", "the CAN controller reports bus-off (error frames)",
     "the next Read or Write", true},
    {FaultCode::kE2eFailure, "e2e_failure",
     "--max-e2e-failures (3) consecutive frames of the inverter rejected by the E2E check "
     "(CRC with the data ID, alive counter: corrupted, repeated, out of sequence, misaddressed)",
     "the cycle of the last rejected frame", true},
    {FaultCode::kNonFiniteMeasurement, "non_finite_measurement",
     "NaN or ±inf in a phase current, the speed, the angle or the sample time",
     "the sample it is in", true},
    {FaultCode::kOverCurrent, "over_current",
     "a measured |ik| above --over-current-trip-A (15 A; the clamp of the references is 10 A)",
     "the sample it is in", true},
    {FaultCode::kOverSpeed, "over_speed", "the measured |ω| above 1000 rad/s",
     "the sample it is in", true},
    {FaultCode::kStuckMeasurement, "stuck_measurement",
     "all three currents, θ and ω bit-identical for 10 consecutive fresh samples while "
     "IDENTIFY or CONTROL holds more than 1 V (a frozen ADC, encoder or link; a loop on frozen "
     "data runs the current away in a few ms)",
     "10 samples", true},
    {FaultCode::kVoltageCommandOutOfRange, "voltage_command_out_of_range",
     "a computed phase voltage not finite or beyond the bus limit (200 V). A guard against a "
     "defect: the cascade clamps to the limit and an excitation above it is refused at start "
     "(ValidateDriveCoreConfig), so no input or configuration reaches it; the output is zeroed "
     "instead of sent",
     "the cycle it is computed", true},
    {FaultCode::kIdentificationImplausible, "identification_implausible",
     "the estimate at the end of a timed identification is not conditioned, not finite, not "
     "positive or outside the plausibility bounds: control is refused",
     "the end of the identification", true},
    {FaultCode::kIdentificationInterrupted, "identification_interrupted",
     "the power stage's bridge opened during IDENTIFY (a set-point late or stale: the stage "
     "coasted) more than 3 times in one identification; each of the first 3 restarts it from "
     "that sample with its full duration (the algebraic method needs no initial conditions)",
     "the 4th interruption", true},
    {FaultCode::kOverrunBurst, "overrun_burst",
     "real time: more than --max-late-per-block (50) of a block of 1000 cycles woke one period "
     "or more late (the loop cannot keep its period: a starved or overloaded CPU). A single "
     "stall counts once: the power stage coasts through it (set-point lifetime, --hold-periods) "
     "and its watchdog trips on a long one",
     "the 51st late cycle", true},
}};

}  // namespace

std::span<const FaultInfo> FaultTable() noexcept { return kTable; }

std::string_view ToString(FaultCode code) noexcept {
  if (code == FaultCode::kNone) return "none";
  for (const FaultInfo& f : kTable) {
    if (f.code == code) return f.name;
  }
  return "unknown";
}

}  // namespace bldc::core
