#include "bldc/config/bench_config.hpp"

namespace bldc::config {

std::string DefaultEmulatorSocket(std::string_view name) {
  if (name == server::kDefaultDriveName) return "/tmp/bldc-plant.sock";
  return "/tmp/bldc-plant-" + std::string(name) + ".sock";
}

core::DriveStateMachineConfig MakeDriveStateMachineConfig(const BenchConfig& c) {
  core::DriveStateMachineConfig cc;
  core::ControlCoreConfig& core = cc.core;
  core.period_s = c.loop.period_us / 1e6;  // division: 100 / 1e6 is exactly the double 1e-4
  core.limits = c.limits.motor;
  const IdentificationSection& id = c.identification;
  core.excitation.mode = id.excitation == "paper" ? core::ExcitationMode::kPaperOpenLoop
                                                  : core::ExcitationMode::kCurrentLimited;
  core.excitation.amplitude_V = id.amplitude_V;
  core.excitation.omega_ref_rad_s = id.omega_ref_rad_s;
  core.excitation.current_limit_A = c.limits.motor.current_limit_A;
  core.excitation.foldback_fraction = id.foldback_fraction;
  core.excitation.recovery_per_s = id.recovery_per_s;
  core.excitation.min_gain = id.min_gain;
  core.excitation.initial_gain = id.initial_gain;
  core.excitation.reversal_fraction = id.reversal_fraction;
  core.excitation.commutation_fraction = id.commutation_fraction;
  core.excitation.current_loop_gain = id.current_loop_gain;
  core.electrical.use_phase = {false, false, false};
  for (const std::int64_t p : id.phases) {
    if (p >= 1 && p <= 3) core.electrical.use_phase[static_cast<std::size_t>(p - 1)] = true;
  }
  core.electrical.min_rcond = id.min_rcond;
  core.mechanical.min_time_s = id.mechanical_min_time_s;
  core.estimator =
      id.estimator == "algebraic" ? core::Estimator::kAlgebraic : core::Estimator::kOutputError;
  core.bounds.max_relative_sigma = id.max_relative_sigma;
  core.fit.sensor.encoder_count_rad = core::EncoderCount_rad(c.sensor.encoder_counts_per_rev);
  cc.refine_after_s = id.refine_after_s;
  core.online = id.online;
  core.online_estimator.excitation_enabled = id.online_excitation;
  core.velocity.zeta = c.gains.velocity.zeta;
  core.velocity.omega_n_rad_s = c.gains.velocity.omega_n_rad_s;
  core.current.zeta = c.gains.current.zeta;
  core.current.omega_n_rad_s = c.gains.current.omega_n_rad_s;
  core.emf_advance_periods = c.gains.emf_advance_periods;
  core.speed_pll_bandwidth_rad_s = c.gains.speed_pll_bandwidth_rad_s;
  const bool lockstep = c.loop.timing.value_or("realtime") == "lockstep";
  core.actuation_delay_periods =
      c.gains.actuation_delay_periods.value_or(static_cast<double>(c.plant.setpoint_delay_periods));
  core.predict_currents = c.gains.predict_currents;
  const ReferenceSection& ref = c.scenario.reference;
  core.reference.kind =
      ref.kind == "constant" ? core::ReferenceKind::kConstant : core::ReferenceKind::kPaper;
  core.reference.constant_rad_s = ref.constant_rad_s;
  core.reference.paper = ref.paper;
  core.reference.repeat_s = ref.repeat_s;
  cc.temperature = c.thermal;
  // Lockstep cannot miss a sample: each cycle waits for its reply (or times out: a fault).
  cc.max_missed_samples = lockstep ? 0 : static_cast<int>(c.loop.drive.max_missed);
  cc.max_late_cycles_per_block = static_cast<int>(c.loop.drive.max_late_per_block);
  cc.over_current_trip_A = c.limits.over_current_trip_A;
  cc.over_speed_trip_rad_s = c.limits.over_speed_trip_rad_s;
  return cc;
}

}  // namespace bldc::config
