#include "bldc/server/telemetry_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "bldc/rt/clock.hpp"
#include "bldc/server/fault_text.hpp"
#include "bldc/server/lcm_channels.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/drive_state_t.hpp"
#include "bldc_lcm/drive_status_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/link_stats_t.hpp"
#include "bldc_lcm/loop_stats_t.hpp"
#include "bldc_lcm/winding_temperature_t.hpp"

namespace bldc::server {
namespace {

constexpr int kBatch = 20;

template <typename T>
void Put3(T (&dst)[3], const core::PhaseArray& src) {
  for (std::size_t k = 0; k < 3; ++k) dst[k] = src[k];
}

}  // namespace

struct TelemetryEncoder::Impl {
  DriveServerConfig cfg;
  DriveChannels channels{cfg.name};
  FaultSettings fault_settings = FaultSettingsOf(cfg);
  lcm::LCM* lcm;
  bldc_lcm::drive_samples_t batch{};
  std::int64_t decimation = 1;
  bool control_seen = false;  // this control stage's start estimate was published
  // The block of `decimation` cycles (sequence / decimation) of the last on-line estimate
  // published: one per block, at its first stepped cycle.
  std::int64_t online_block = -1;

  // The latest record, for the status and link statistics.
  CycleRecord last{};
  bool have_last = false;
  CommandCounters commands{};
  std::int64_t mode_since = 0;
  core::DriveState previous_state = core::DriveState::kIdle;
  std::chrono::steady_clock::time_point next_status{}, next_link{}, next_loop{}, next_winding{};
  core::WindingTemperatureEstimate winding_published{};  // the estimate published last

  Impl(const DriveServerConfig& c, lcm::LCM* l) : cfg(c), lcm(l) {
    decimation = std::max<std::int64_t>(
        1, std::llround(1.0 / (cfg.state_rate_Hz * cfg.controller.core.period_s)));
  }

  template <typename M>
  void Publish(const std::string& channel, const M& msg) {
    if (lcm) lcm->publish(channel, &msg);
  }

  void PublishBatch() {
    if (batch.count == 0) return;
    batch.utime = rt::RealtimeNowUs();
    Publish(channels.samples, batch);
    batch.count = 0;
  }

  void AddToBatch(const CycleRecord& r) {
    const int n = batch.count;
    if (n == 0) {
      batch.first_sample_utime = r.sample_utime;
      batch.first_sequence = r.sequence;
    }
    const core::StepTelemetry& t = r.telemetry;
    batch.mode[n] = static_cast<std::int8_t>(r.state);
    batch.t_s[n] = t.measurement.t_s;
    batch.stage_time_s[n] = t.stage_time_s;
    Put3(batch.i_A[n], t.measurement.i_A);
    batch.omega_rad_s[n] = t.measurement.omega_rad_s;
    batch.theta_rad[n] = t.measurement.theta_rad;
    Put3(batch.u_V[n], r.u_V);
    Put3(batch.u_applied_V[n], t.measurement.u_applied_V);
    batch.u_applied_valid[n] = t.measurement.u_applied_valid;
    batch.omega_control_rad_s[n] = t.omega_control_rad_s;
    batch.omega_ref_rad_s[n] = t.reference.omega_rad_s;
    batch.domega_ref_rad_s2[n] = t.reference.domega_rad_s2;
    Put3(batch.i_ref_A[n], t.i_ref_A);
    batch.ip_A[n] = t.ip_A;
    batch.dip_dt_A_s[n] = t.dip_dt_A_s;
    batch.tau_u_A[n] = t.tau_u_A;
    batch.velocity_integral_rad[n] = t.velocity_integral_rad;
    Put3(batch.current_integral_As[n], t.current_integral_As);
    batch.Rs_Ohm[n] = t.estimate.params.Rs_Ohm;
    batch.L_H[n] = t.estimate.params.L_H;
    batch.ep_Nm_A[n] = t.estimate.params.ep_Nm_A;
    batch.J_kgm2[n] = t.estimate.params.J_kgm2;
    batch.excitation_gain[n] = t.excitation_gain;
    batch.saturation_mask[n] = static_cast<std::int8_t>(t.saturation_mask);
    batch.wake_latency_us[n] = r.wake_latency_us;
    batch.compute_us[n] = r.compute_us;
    batch.count = static_cast<std::int16_t>(n + 1);
    if (batch.count == kBatch) PublishBatch();
  }

  void PublishState(const CycleRecord& r) {
    const core::StepTelemetry& t = r.telemetry;
    bldc_lcm::drive_state_t m{};
    m.utime = rt::RealtimeNowUs();
    m.sample_utime = r.sample_utime;
    m.sequence = r.sequence;
    m.mode = static_cast<std::int8_t>(r.state);
    m.fault_code = static_cast<std::int16_t>(r.fault.code);
    m.stage_time_s = t.stage_time_s;
    m.omega_rad_s = t.measurement.omega_rad_s;
    m.omega_ref_rad_s = t.reference.omega_rad_s;
    m.omega_error_rad_s = m.omega_rad_s - m.omega_ref_rad_s;
    Put3(m.i_A, t.measurement.i_A);
    Put3(m.i_ref_A, t.i_ref_A);
    Put3(m.u_V, r.u_V);
    m.ip_A = t.ip_A;
    m.Rs_Ohm = t.estimate.params.Rs_Ohm;
    m.L_H = t.estimate.params.L_H;
    m.ep_Nm_A = t.estimate.params.ep_Nm_A;
    m.J_kgm2 = t.estimate.params.J_kgm2;
    m.electrical_conditioned = t.estimate.electrical_conditioned;
    m.mechanical_conditioned = t.estimate.mechanical_conditioned;
    Publish(channels.state, m);
  }

  /// An identified_params_t of the cycle's sample with these parameters and their σ; the
  /// estimator's own fields are the caller's.
  static bldc_lcm::identified_params_t IdentifiedMessage(const CycleRecord& r,
                                                         const core::MotorParams& p,
                                                         const core::MotorParams& sigma) {
    bldc_lcm::identified_params_t m{};
    m.utime = rt::RealtimeNowUs();
    m.sample_utime = r.sample_utime;
    m.sample_t_s = r.telemetry.measurement.t_s;
    m.Rs_Ohm = p.Rs_Ohm;
    m.L_H = p.L_H;
    m.ep_Nm_A = p.ep_Nm_A;
    m.J_kgm2 = p.J_kgm2;
    m.Rs_sigma_Ohm = sigma.Rs_Ohm;
    m.L_sigma_H = sigma.L_H;
    m.ep_sigma_Nm_A = sigma.ep_Nm_A;
    m.J_sigma_kgm2 = sigma.J_kgm2;
    return m;
  }

  void PublishIdentified(const CycleRecord& r) {
    const core::IdentifiedParams& e = r.telemetry.estimate;
    bldc_lcm::identified_params_t m = IdentifiedMessage(r, e.params, e.sigma);
    m.ep_over_J = e.ep_over_J;
    m.electrical_conditioned = e.electrical_conditioned;
    m.mechanical_conditioned = e.mechanical_conditioned;
    m.gram_rcond = e.gram_rcond;
    m.estimator = static_cast<std::int8_t>(e.source);
    m.fit_compute_s = e.compute_s;
    m.fit_iterations = e.fit_iterations;
    m.refine_status = r.refined ? static_cast<std::int8_t>(r.refine_status)
                                : bldc_lcm::identified_params_t::REFINE_NONE;
    Publish(channels.identified, m);
  }

  void PublishOnline(const CycleRecord& r) {
    const core::OnlineEstimate& e = r.telemetry.online;
    bldc_lcm::identified_params_t m = IdentifiedMessage(r, e.params, e.sigma);
    m.ep_over_J = e.params.ep_Nm_A / e.params.J_kgm2;
    m.electrical_conditioned = m.mechanical_conditioned = e.plausible;
    m.estimator = bldc_lcm::identified_params_t::ESTIMATOR_ONLINE;
    m.refine_status = bldc_lcm::identified_params_t::REFINE_NONE;
    m.tau_load_Nm = e.tau_load_Nm;
    m.tau_load_sigma_Nm = e.tau_load_sigma_Nm;
    for (std::size_t k = 0; k < core::kOnlineParams; ++k) {
      m.online_state[k] = static_cast<std::int8_t>(e.state[k]);
    }
    Publish(channels.identified, m);
  }

  void PublishStatus() {
    bldc_lcm::drive_status_t m{};
    m.utime = rt::RealtimeNowUs();
    m.mode_since_sequence = mode_since;
    m.mode = static_cast<std::int8_t>(last.state);
    m.previous_mode = static_cast<std::int8_t>(previous_state);
    m.fault_code = static_cast<std::int16_t>(last.fault.code);
    m.fault_name = std::string(core::ToString(last.fault.code));
    m.fault_reason = last.fault.code == core::FaultCode::kNone
                         ? std::string()
                         : DescribeFault(last.fault, fault_settings);
    m.fault_value = last.fault.value;
    m.power_stage_enabled = last.power_enabled;
    m.last_applied_command_seq = last.last_applied_command_seq;
    m.driver = cfg.driver_name;
    m.name = cfg.name;
    m.commands_received = commands.received;
    m.commands_undecodable = commands.undecodable;
    Publish(channels.status, m);
  }

  void PublishLink() {
    const drivers::LinkHealth& h = last.link;
    bldc_lcm::link_stats_t m{};
    m.utime = rt::RealtimeNowUs();
    m.driver = cfg.driver_name;
    m.connected = h.connected;
    m.enabled = h.enabled;
    m.commands_sent = static_cast<std::int64_t>(h.commands_sent);
    m.samples_received = static_cast<std::int64_t>(h.samples_received);
    m.timeouts = static_cast<std::int64_t>(h.timeouts);
    m.protocol_errors = static_cast<std::int64_t>(h.protocol_errors);
    m.round_trip_last_us = h.round_trip_last_us;
    m.round_trip_max_us = h.round_trip_max_us;
    m.round_trip_mean_us = h.round_trip_mean_us;
    m.e2e_failures = static_cast<std::int64_t>(h.e2e_failures);
    m.frames_lost = static_cast<std::int64_t>(h.frames_lost);
    m.frames_ignored = static_cast<std::int64_t>(h.frames_ignored);
    m.peer_faults = static_cast<std::int64_t>(h.peer_faults);
    m.coasted_samples = static_cast<std::int64_t>(h.coasted_samples);
    m.stalls_absorbed = static_cast<std::int64_t>(h.stalls_absorbed);
    m.stall_held_total_ms = h.stall_held_total_ms;
    m.stall_held_max_ms = h.stall_held_max_ms;
    m.heartbeats = static_cast<std::int64_t>(h.heartbeats);
    m.peer_state = static_cast<std::int8_t>(h.peer_state);
    m.bus_state = static_cast<std::int8_t>(h.bus_state);
    m.bus_error_frames = static_cast<std::int64_t>(h.bus_error_frames);
    m.bus_off_events = static_cast<std::int64_t>(h.bus_off_events);
    m.tx_error_count = h.tx_error_count;
    m.rx_error_count = h.rx_error_count;
    Publish(channels.link_stats, m);
  }

  void PublishLoop(const report::LoopTiming& l, const rt::RealtimeReport& rt) {
    bldc_lcm::loop_stats_t m{};
    m.utime = rt::RealtimeNowUs();
    m.period_us = l.period_us;
    m.timing = l.timing;
    m.cycles = l.cycles;
    m.overruns = l.overruns;
    m.missed_slots = l.missed_slots;
    m.wake_latency_p50_us = l.wake_latency_us.p50;
    m.wake_latency_p99_us = l.wake_latency_us.p99;
    m.wake_latency_p999_us = l.wake_latency_us.p999;
    m.wake_latency_max_us = l.wake_latency_us.max;
    m.compute_p50_us = l.compute_us.p50;
    m.compute_p99_us = l.compute_us.p99;
    m.compute_max_us = l.compute_us.max;
    m.telemetry_dropped = l.telemetry_dropped;
    m.rt_priority = static_cast<std::int16_t>(rt.fifo_granted ? cfg.realtime.priority : 0);
    m.cpu = static_cast<std::int16_t>(rt.cpu_pinned ? cfg.realtime.cpu : -1);
    m.memory_locked = rt.memory_locked;
    Publish(channels.loop_stats, m);
  }

  void PublishWinding(const CycleRecord& r) {
    const core::WindingTemperatureEstimate& w = r.winding;
    bldc_lcm::winding_temperature_t m{};
    m.utime = rt::RealtimeNowUs();
    m.valid = w.valid;
    m.Rs_Ohm = w.Rs_Ohm;
    m.reference_Rs_Ohm = w.reference_Rs_Ohm;
    m.reference_C = cfg.controller.temperature.reference_C;
    m.rise_K = w.rise_K;
    m.temperature_C = w.temperature_C;
    m.sigma_K = w.sigma_K;
    m.current_limit_factor = w.current_limit_factor;
    m.current_limit_A = r.current_limit_A;
    m.foldback_C = cfg.controller.temperature.foldback_C;
    m.trip_C = cfg.controller.temperature.trip_C;
    m.over_temperature = w.over_temperature;
    Publish(channels.winding_temperature, m);
    winding_published = w;
  }

  void Add(const CycleRecord& r) {
    const core::WindingTemperatureEstimate& w = r.winding;
    if (!have_last || w.valid != winding_published.valid || w.Rs_Ohm != winding_published.Rs_Ohm ||
        w.reference_Rs_Ohm != winding_published.reference_Rs_Ohm ||
        w.current_limit_factor != winding_published.current_limit_factor) {
      PublishWinding(r);
    }
    if (r.state_changed || !have_last) {
      previous_state = have_last ? last.state : core::DriveState::kIdle;
      mode_since = r.sequence;
    }
    last = r;
    have_last = true;
    if (r.state_changed) PublishStatus();
    if (r.state != core::DriveState::kControl) control_seen = false;
    if (!r.stepped) return;

    AddToBatch(r);
    if (r.sequence % decimation == 0) PublishState(r);
    if (r.state == core::DriveState::kIdentify && r.sequence % decimation == 0) {
      PublishIdentified(r);
    }
    // The estimate each control stage starts on, and the refined one when it arrives (applied
    // or not).
    const bool control = r.state == core::DriveState::kControl;
    if ((control && !control_seen) || r.refined) PublishIdentified(r);
    if (control) control_seen = true;
    // The on-line estimate at the state rate, beside those: one per block of cycles, so that a
    // block whose tick was not stepped (real time) or carried another message still has one.
    const std::int64_t block = r.sequence / decimation;
    if (control && block != online_block &&
        r.telemetry.online.state[0] != core::OnlineState::kOff) {
      online_block = block;
      PublishOnline(r);
    }
  }
};

TelemetryEncoder::TelemetryEncoder(const DriveServerConfig& config, lcm::LCM* lcm)
    : impl_(std::make_unique<Impl>(config, lcm)) {}

TelemetryEncoder::~TelemetryEncoder() = default;

void TelemetryEncoder::Add(const CycleRecord& rec) { impl_->Add(rec); }

void TelemetryEncoder::SetCommandCounters(const CommandCounters& counters) {
  impl_->commands = counters;
}

void TelemetryEncoder::Periodic(std::chrono::steady_clock::time_point now,
                                const rt::RealtimeReport& rt,
                                const std::function<report::LoopTiming()>& loop_timing) {
  Impl& s = *impl_;
  if (!s.have_last) return;
  if (now >= s.next_status) {
    s.PublishStatus();
    s.next_status = now + std::chrono::milliseconds(100);
  }
  if (now >= s.next_winding) {
    s.PublishWinding(s.last);
    s.next_winding = now + std::chrono::milliseconds(100);
  }
  if (now >= s.next_link) {
    s.PublishLink();
    s.next_link = now + std::chrono::milliseconds(100);
  }
  if (now >= s.next_loop) {
    s.PublishLoop(loop_timing(), rt);
    s.next_loop = now + std::chrono::seconds(1);
  }
}

void TelemetryEncoder::Finish(const report::LoopTiming& loop, const rt::RealtimeReport& rt) {
  Impl& s = *impl_;
  s.PublishBatch();
  if (s.have_last) {
    s.PublishStatus();
    s.PublishLink();
  }
  s.PublishLoop(loop, rt);
}

}  // namespace bldc::server
