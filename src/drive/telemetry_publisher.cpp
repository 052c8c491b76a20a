#include "bldc/drive/telemetry_publisher.hpp"

#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <stdexcept>
#include <thread>

#include "bldc/rt/clock.hpp"
#include "bldc_lcm/command_reply_t.hpp"
#include "bldc_lcm/drive_command_t.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/drive_state_t.hpp"
#include "bldc_lcm/drive_status_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/link_stats_t.hpp"
#include "bldc_lcm/loop_stats_t.hpp"

namespace bldc::drive {

namespace {
/// Commands LCM may queue for the publisher thread before it handles them (LCM's default is 30).
constexpr int kCommandQueueCapacity = 1000;
constexpr int kBatch = 20;

template <typename T>
void Put3(T (&dst)[3], const core::PhaseArray& src) {
  for (std::size_t k = 0; k < 3; ++k) dst[k] = src[k];
}

const char* TimingName(Timing t) { return t == Timing::kRealtime ? "realtime" : "lockstep"; }
}  // namespace

struct TelemetryPublisher::Impl {
  DriveServerConfig cfg;
  std::optional<core::MotorParams> truth;
  std::unique_ptr<lcm::LCM> lcm;
  std::function<void(const core::DriveCommand&)> sink;
  std::int64_t last_accepted_seq = -1;
  CommandGate gate{cfg.command_limits};
  std::int64_t samples_published = 0;
  std::int64_t log_window_start_us = 0;
  int log_lines = 0;
  std::int64_t log_suppressed = 0;

  bldc_lcm::drive_samples_t batch{};
  std::int64_t decimation = 1;
  std::int64_t records = 0;

  // Latest view, for status / progress / statistics.
  CycleRecord last{};
  bool have_last = false;
  std::int64_t mode_since = 0;
  core::DriveState previous_state = core::DriveState::kIdle;
  std::chrono::steady_clock::time_point next_status{}, next_link{}, next_loop{};

  report::SummaryAccumulator acc;
  report::RunSummary summary;
  bool control_seen = false;
  core::Fault first_fault{};
  rt::LatencyHistogram wake_hist, compute_hist;
  double next_progress_t_s = 0.0;
  double first_t_s = std::nan("");

  explicit Impl(const DriveServerConfig& c, std::optional<core::MotorParams> t) : cfg(c), truth(t) {
    decimation = std::max<std::int64_t>(
        1, std::llround(1.0 / (cfg.state_rate_Hz * cfg.controller.core.period_s)));
    summary.mode = cfg.driver_name;
    summary.true_params = truth;
    summary.tracking_on_true_speed = true;
    summary.loop.period_us = cfg.controller.core.period_s * 1e6;
    summary.loop.timing = TimingName(cfg.timing);
    if (cfg.initial_command) summary.identification_s = cfg.initial_command->identification_s;
  }

  template <typename M>
  void Publish(const char* channel, const M& msg) {
    if (lcm) lcm->publish(channel, &msg);
  }

  void Reply(std::int64_t seq, std::int8_t command, bool accepted, const std::string& reason) {
    bldc_lcm::command_reply_t r{};
    r.utime = rt::RealtimeNowUs();
    r.seq = seq;
    r.command = command;
    r.accepted = accepted;
    r.reason = reason;
    Publish(kChannelCommandReply, r);
  }

  /// A flood of bad commands must not become a flood on stderr: at most 5 lines a second, then
  /// one line with the count of those not printed.
  void LogRejection(std::int64_t seq, const std::string& reason, std::int64_t now_us) {
    if (now_us - log_window_start_us >= 1'000'000) {
      if (log_suppressed > 0) {
        std::fprintf(stderr, "[drive] ... %lld more commands rejected in the last second\n",
                     static_cast<long long>(log_suppressed));
      }
      log_window_start_us = now_us;
      log_lines = 0;
      log_suppressed = 0;
    }
    if (log_lines < 5) {
      ++log_lines;
      std::fprintf(stderr, "[drive] command %lld rejected: %s\n", static_cast<long long>(seq),
                   reason.c_str());
    } else {
      ++log_suppressed;
    }
  }

  void HandleCommand(const lcm::ReceiveBuffer*, const std::string&,
                     const bldc_lcm::drive_command_t* msg) {
    // An LCM callback: nothing may escape it.
    try {
      const std::int64_t now_us = rt::RealtimeNowUs();
      ValidatedCommand v;
      if (std::string why = gate.Admit(*msg, now_us); !why.empty()) {
        v.reason = std::move(why);
      } else {
        v = gate.Gate(ValidateCommand(*msg, cfg.command_limits, last_accepted_seq), now_us);
      }
      if (v.accepted) {
        last_accepted_seq = msg->seq;
        if (v.action == CommandAction::kArm) {
          v.reason = fmt::format("armed for {} s", cfg.command_limits.arm_window_s);
        } else if (sink) {
          sink(v.command);
        }
      }
      Reply(msg->seq, msg->command, v.accepted, v.reason);
      if (!v.accepted) LogRejection(msg->seq, v.reason, now_us);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[drive] command handling failed: %s\n", e.what());
    }
  }

  void PublishBatch() {
    if (batch.count == 0) return;
    batch.utime = rt::RealtimeNowUs();
    Publish(kChannelSamples, batch);
    batch.count = 0;
  }

  void AddToBatch(const CycleRecord& r) {
    ++samples_published;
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
    Publish(kChannelState, m);
  }

  void PublishIdentified(const CycleRecord& r) {
    const core::IdentifiedParams& e = r.telemetry.estimate;
    bldc_lcm::identified_params_t m{};
    m.utime = rt::RealtimeNowUs();
    m.sample_utime = r.sample_utime;
    m.Rs_Ohm = e.params.Rs_Ohm;
    m.L_H = e.params.L_H;
    m.ep_Nm_A = e.params.ep_Nm_A;
    m.J_kgm2 = e.params.J_kgm2;
    m.ep_over_J = e.ep_over_J;
    m.electrical_conditioned = e.electrical_conditioned;
    m.mechanical_conditioned = e.mechanical_conditioned;
    m.gram_rcond = e.gram_rcond;
    Publish(kChannelIdentified, m);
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
                         : DescribeFault(last.fault, cfg.controller);
    m.fault_value = last.fault.value;
    m.power_stage_enabled = last.power_enabled;
    m.last_applied_command_seq = last.last_applied_command_seq;
    m.driver = cfg.driver_name;
    Publish(kChannelStatus, m);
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
    m.heartbeats = static_cast<std::int64_t>(h.heartbeats);
    m.peer_state = static_cast<std::int8_t>(h.peer_state);
    m.bus_state = static_cast<std::int8_t>(h.bus_state);
    m.bus_error_frames = static_cast<std::int64_t>(h.bus_error_frames);
    m.bus_off_events = static_cast<std::int64_t>(h.bus_off_events);
    m.tx_error_count = h.tx_error_count;
    m.rx_error_count = h.rx_error_count;
    Publish(kChannelLinkStats, m);
  }

  void FillLoop(std::int64_t overruns, std::int64_t missed, std::int64_t dropped) {
    report::LoopTiming& l = summary.loop;
    l.cycles = records;
    l.overruns = overruns;
    l.missed_slots = missed;
    l.telemetry_dropped = dropped;
    l.samples_published = samples_published;
    if (cfg.timing == Timing::kRealtime) {
      l.wake_latency_us = {wake_hist.PercentileUs(50), wake_hist.PercentileUs(99),
                           wake_hist.PercentileUs(99.9), wake_hist.MaxUs()};
    }
    l.compute_us = {compute_hist.PercentileUs(50), compute_hist.PercentileUs(99),
                    compute_hist.PercentileUs(99.9), compute_hist.MaxUs()};
    const drivers::LinkHealth& h = last.link;
    report::LinkSummary& k = summary.link;
    k.driver = cfg.driver_name;
    k.commands_sent = static_cast<std::int64_t>(h.commands_sent);
    k.samples_received = static_cast<std::int64_t>(h.samples_received);
    k.timeouts = static_cast<std::int64_t>(h.timeouts);
    k.protocol_errors = static_cast<std::int64_t>(h.protocol_errors);
    k.e2e_failures = static_cast<std::int64_t>(h.e2e_failures);
    k.frames_lost = static_cast<std::int64_t>(h.frames_lost);
    k.coasted_samples = static_cast<std::int64_t>(h.coasted_samples);
    k.round_trip_mean_us = h.round_trip_mean_us;
    k.round_trip_max_us = h.round_trip_max_us;
  }

  void PublishLoop(const rt::RealtimeReport& rt) {
    const report::LoopTiming& l = summary.loop;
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
    Publish(kChannelLoopStats, m);
  }

  void Progress(const CycleRecord& r) {
    const core::StepTelemetry& t = r.telemetry;
    const core::MotorParams& e = t.estimate.params;
    std::fprintf(stderr,
                 "[drive] t=%7.3f s %-8s w=%8.2f w*=%8.2f rad/s  Rs=%.4f L=%.4e ep=%.4f J=%.4e\n",
                 t.measurement.t_s, std::string(core::ToString(r.state)).c_str(),
                 r.has_truth ? r.truth.omega_rad_s : t.measurement.omega_rad_s,
                 t.reference.omega_rad_s, e.Rs_Ohm, e.L_H, e.ep_Nm_A, e.J_kgm2);
  }

  void Consume(const CycleRecord& r) {
    ++records;
    if (r.state_changed || !have_last) {
      previous_state = have_last ? last.state : core::DriveState::kIdle;
      mode_since = r.sequence;
    }
    last = r;
    have_last = true;
    if (r.state_changed) {
      PublishStatus();
      if (r.state == core::DriveState::kFault && first_fault.code == core::FaultCode::kNone) {
        first_fault = r.fault;
        const std::string why = DescribeFault(r.fault, cfg.controller);
        // The time of the newest sample when it tripped (the telemetry of a cycle that trips
        // is not stepped, so its measurement is empty).
        summary.faults.push_back(
            {std::string(core::ToString(r.fault.code)), why, r.fault.value, r.sample_t_s});
        std::fprintf(stderr, "[drive] FAULT %s: %s\n",
                     std::string(core::ToString(r.fault.code)).c_str(), why.c_str());
      }
    }
    if (r.command_result == core::CommandResult::kRefusedInFault ||
        r.command_result == core::CommandResult::kRefusedImplausible) {
      Reply(r.command_seq, 0, false,
            r.command_result == core::CommandResult::kRefusedInFault
                ? "refused by the control loop: the drive is in FAULT (clear_fault first)"
                : fmt::format("refused by the control loop: {}", core::ToString(r.plausibility)));
    }
    if (cfg.timing == Timing::kRealtime) {
      wake_hist.Add(static_cast<std::int64_t>(r.wake_latency_us * 1e3F));
    }
    compute_hist.Add(static_cast<std::int64_t>(r.compute_us * 1e3F));
    if (!r.stepped) return;

    const core::StepTelemetry& t = r.telemetry;
    AddToBatch(r);
    if (r.sequence % decimation == 0) PublishState(r);
    const bool control = r.state == core::DriveState::kControl;
    if (r.state == core::DriveState::kIdentify && r.sequence % decimation == 0)
      PublishIdentified(r);
    if (control && !control_seen) {
      control_seen = true;
      summary.estimate = t.estimate;
      PublishIdentified(r);
    } else if (!control_seen && r.state == core::DriveState::kIdentify) {
      summary.estimate = t.estimate;
    }
    summary.tracking_on_true_speed = summary.tracking_on_true_speed && r.has_truth;
    acc.Add(control, t.stage_time_s, r.has_truth ? r.truth.omega_rad_s : t.measurement.omega_rad_s,
            t.reference.omega_rad_s, r.u_V, r.has_truth ? r.truth.i_A : t.measurement.i_A);
    if (cfg.progress) {
      if (std::isnan(first_t_s)) first_t_s = t.measurement.t_s;
      if (t.measurement.t_s - first_t_s >= next_progress_t_s - 1e-9) {
        Progress(r);
        next_progress_t_s += 0.1;
      }
    }
  }
};

TelemetryPublisher::TelemetryPublisher(const DriveServerConfig& config,
                                       std::optional<core::MotorParams> truth)
    : impl_(std::make_unique<Impl>(config, truth)) {
  if (config.lcm_enabled) {
    impl_->lcm = std::make_unique<lcm::LCM>(config.lcm_url);
    if (!impl_->lcm->good()) {
      throw std::runtime_error("cannot open LCM at '" + config.lcm_url +
                               "' (is there a multicast route? see README)");
    }
    // LCM drops messages beyond a subscription's queue (30 by default) before they are handled;
    // a burst of commands must reach the gate, which answers every one (the rate limit says no).
    // A lambda, not LCM's member-function overload with &Impl::HandleCommand: g++ 12
    // miscompiles that overload's callback under -fsanitize=vptr (part of the asan preset's
    // -fsanitize=undefined) into a load through a null pointer (tools/sanitizers/README.md).
    impl_->lcm
        ->subscribe<bldc_lcm::drive_command_t>(
            kChannelCommand,
            [impl = impl_.get()](const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                                 const bldc_lcm::drive_command_t* msg) {
              impl->HandleCommand(rbuf, channel, msg);
            })
        ->setQueueCapacity(kCommandQueueCapacity);
  }
}

TelemetryPublisher::~TelemetryPublisher() = default;

void TelemetryPublisher::OnCommand(std::function<void(const core::DriveCommand&)> sink) {
  impl_->sink = std::move(sink);
}

void TelemetryPublisher::Consume(const CycleRecord& rec) { impl_->Consume(rec); }

void TelemetryPublisher::Idle(double timeout_s) {
  if (impl_->lcm) {
    impl_->lcm->handleTimeout(static_cast<int>(std::ceil(timeout_s * 1e3)));
  } else {
    std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
  }
}

void TelemetryPublisher::Periodic(std::int64_t overruns, std::int64_t missed_slots,
                                  std::int64_t dropped, const rt::RealtimeReport& rt) {
  Impl& s = *impl_;
  if (s.lcm) {
    while (s.lcm->handleTimeout(0) > 0) {
    }
  }
  const auto now = std::chrono::steady_clock::now();
  if (!s.have_last) return;
  if (now >= s.next_status) {
    s.PublishStatus();
    s.next_status = now + std::chrono::milliseconds(100);
  }
  if (now >= s.next_link) {
    s.PublishLink();
    s.next_link = now + std::chrono::milliseconds(100);
  }
  if (now >= s.next_loop) {
    s.FillLoop(overruns, missed_slots, dropped);
    s.PublishLoop(rt);
    s.next_loop = now + std::chrono::seconds(1);
  }
}

void TelemetryPublisher::Finish(std::int64_t overruns, std::int64_t missed_slots,
                                std::int64_t dropped, const rt::RealtimeReport& rt) {
  Impl& s = *impl_;
  s.PublishBatch();
  s.FillLoop(overruns, missed_slots, dropped);
  if (s.have_last) {
    s.PublishStatus();
    s.PublishLink();
  }
  s.PublishLoop(rt);
  report::TakeTracking(s.acc, s.summary);
  if (dropped > 0) {
    s.summary.faults.push_back(
        {"telemetry_dropped",
         fmt::format("{} cycle records lost: the publisher fell behind", dropped),
         static_cast<double>(dropped), 0.0});
  }
}

report::RunSummary TelemetryPublisher::Summary() const { return impl_->summary; }
core::Fault TelemetryPublisher::FirstFault() const { return impl_->first_fault; }

}  // namespace bldc::drive
