#include "bldc/core/fault.hpp"

#include <array>

namespace bldc::core {
namespace {

using V = FaultValueKind;

constexpr std::array<FaultInfo, 16> kTable{{
    {FaultCode::kLinkLost, "link_lost",
     "the driver reports the link down: emulator socket closed or failed, CAN interface gone or "
     "down, no usable CAN frame for {can_watchdog_ms}",
     "the cycle the driver reports it", "link to the power stage lost (peer closed or link error)",
     V::kNumber, true},
    {FaultCode::kFeedbackTimeout, "feedback_timeout",
     "no fresh sample: lockstep, one reply later than {lockstep_timeout_ms}; real time, more "
     "than {max_missed_samples} consecutive periods",
     "lockstep: the reply timeout; real time: the period after {max_missed_samples} missed ones",
     "no fresh sample for {value} periods (limit {max_missed_samples})", V::kNumber, true},
    {FaultCode::kProtocolError, "protocol_error",
     "a malformed, truncated or out-of-sequence emulator frame", "the cycle it arrives",
     "malformed or out-of-sequence frame from the power stage", V::kNumber, true},
    {FaultCode::kPeerFault, "peer_fault",
     "the power stage reports status bits: its command watchdog (0x1), plant failure (0x2), "
     "an unusable set-point (0x4), its over-current trip (0x8); a CAN Fault frame",
     "the cycle the report arrives", "the power stage reports a fault (status bits 0x{value:x})",
     V::kStatusBits, true},
    {FaultCode::kBusOff, "bus_off", "the CAN controller reports bus-off (error frames)",
     "the next Read or Write", "the CAN controller is bus-off", V::kNumber, true},
    {FaultCode::kE2eFailure, "e2e_failure",
     "{can_max_e2e_failures} consecutive frames of the inverter rejected by the E2E check "
     "(CRC with the data ID, alive counter: corrupted, repeated, out of sequence, misaddressed); "
     "never when that is 0",
     "the cycle of the last rejected frame",
     "consecutive frames from the inverter rejected by the end-to-end check", V::kNumber, true},
    {FaultCode::kNonFiniteMeasurement, "non_finite_measurement",
     "NaN or ±inf in a phase current, the speed, the angle or the sample time",
     "the sample it is in", "non-finite measurement ({value})", V::kNumber, true},
    {FaultCode::kOverCurrent, "over_current",
     "a measured |ik| above {over_current_trip_A}, unless that is 0; the references are "
     "clamped to {current_limit_A}",
     "the sample it is in",
     "phase current {value:.3f} A beyond the trip level {over_current_trip_A:.3f} A", V::kNumber,
     true},
    {FaultCode::kOverSpeed, "over_speed",
     "the measured |ω| above {over_speed_trip_rad_s}, unless that is 0", "the sample it is in",
     "speed {value:.1f} rad/s beyond the trip level {over_speed_trip_rad_s:.1f} rad/s", V::kNumber,
     true},
    {FaultCode::kStuckMeasurement, "stuck_measurement",
     "all three currents, θ and ω bit-identical for {stuck_samples} consecutive fresh samples "
     "while IDENTIFY or CONTROL holds more than {stuck_min_voltage_V} (a frozen ADC, encoder or "
     "link; a loop on frozen data runs the current away in a few ms)",
     "{stuck_samples} samples", "measurement frozen for {value} samples while driving", V::kNumber,
     true},
    {FaultCode::kVoltageCommandOutOfRange, "voltage_command_out_of_range",
     "a computed phase voltage not finite or beyond the bus limit {phase_voltage_limit_V}. A "
     "guard against a defect: the cascade clamps to the limit and an excitation above it is "
     "refused at start (ValidateControlCoreConfig), so no input or configuration reaches it; the "
     "output is zeroed instead of sent",
     "the cycle it is computed",
     "computed phase voltage {value} V beyond the bus limit {phase_voltage_limit_V} V (not sent)",
     V::kNumber, true},
    {FaultCode::kOverTemperature, "over_temperature",
     "in CONTROL, the winding's temperature from the estimate of Rs in use, T0 + (Rs/Rs0 - 1)/α "
     "(Rs0: {winding_reference_Rs_Ohm}, or the first identification's when that is 0), at or "
     "above {winding_trip_C}, unless that is 0; from {winding_foldback_C} on, the current limit "
     "{current_limit_A} has been folded back linearly to {winding_min_current_fraction} of it at "
     "the trip",
     "the cycle after the estimate that reaches it",
     "winding temperature {value:.1f} C from Rs at or above the trip level {winding_trip_C:.1f} C",
     V::kNumber, true},
    {FaultCode::kIdentificationImplausible, "identification_implausible",
     "the estimate at the end of a timed identification is not conditioned, not finite, not "
     "positive or outside the plausibility bounds: control is refused; or the output-error "
     "fit, when it arrives in CONTROL, has a parameter with σ / value above "
     "{max_relative_sigma}: control stops",
     "the end of the identification, or the fit's arrival",
     "identification result refused: {value}", V::kPlausibility, true},
    {FaultCode::kIdentificationInterrupted, "identification_interrupted",
     "the power stage's bridge opened during IDENTIFY (a set-point late or stale: the stage "
     "coasted) more than {max_identification_restarts} times in one identification; each "
     "interruption before that restarts it from that sample with its full duration (the "
     "algebraic method needs no initial conditions)",
     "the interruption after {max_identification_restarts} restarts",
     "identification interrupted {value} times by an open bridge (late set-points coasted; "
     "limit {max_identification_restarts} restarts)",
     V::kNumber, true},
    {FaultCode::kOnlineEstimateImplausible, "online_estimate_implausible",
     "identification.online: the on-line estimate of Rs, L, ep or J left the plausible range "
     "around its value at the control start (a winding far too hot, a payload far off, a "
     "sensor gone wrong); the cascade holds its parameters from that estimate on",
     "the estimator's block that leaves the range (5 ms electrical, 10 ms mechanical)",
     "on-line re-identification refused its estimate: {value}", V::kPlausibility, true},
    {FaultCode::kOverrunBurst, "overrun_burst",
     "real time: more than {max_late_cycles_per_block} of a block of {overrun_block_cycles} "
     "cycles woke one period or more late (the loop cannot keep its period: a starved or "
     "overloaded CPU); never when that limit is 0. A single stall counts once: the power stage "
     "coasts through it "
     "(set-point lifetime, {plant_hold_periods}) and its watchdog trips on a long one",
     "the late cycle after {max_late_cycles_per_block} of a block",
     "{value} of {overrun_block_cycles} cycles woke a period or more late (limit "
     "{max_late_cycles_per_block})",
     V::kNumber, true},
}};

}  // namespace

std::span<const FaultInfo> FaultTable() noexcept { return kTable; }

const FaultInfo* FindFault(FaultCode code) noexcept {
  for (const FaultInfo& f : kTable) {
    if (f.code == code) return &f;
  }
  return nullptr;
}

std::string_view ToString(FaultCode code) noexcept {
  if (code == FaultCode::kNone) return "none";
  const FaultInfo* f = FindFault(code);
  return f ? f->name : "unknown";
}

}  // namespace bldc::core
