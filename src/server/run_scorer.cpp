#include "bldc/server/run_scorer.hpp"

#include <fmt/core.h>

#include <cmath>
#include <string>

#include "bldc/rt/latency_histogram.hpp"
#include "bldc/server/fault_text.hpp"

namespace bldc::server {
namespace {

const char* TimingName(Timing t) { return t == Timing::kRealtime ? "realtime" : "lockstep"; }

/// Sample time between progress lines [s].
constexpr double kProgressInterval_s = 0.1;

}  // namespace

struct RunScorer::Impl {
  DriveServerConfig cfg;
  FaultSettings fault_settings = FaultSettingsOf(cfg);
  std::FILE* log;
  report::SummaryAccumulator acc;
  report::RunSummary summary;
  bool control_seen = false;
  core::Fault first_fault{};
  drivers::LinkHealth last_link{};
  std::int64_t records = 0;
  std::int64_t samples = 0;  // stepped records: the samples put into BLDC_DRIVE_SAMPLES
  rt::LatencyHistogram wake_hist, compute_hist;
  double next_progress_t_s = 0.0;
  double first_t_s = std::nan("");

  Impl(const DriveServerConfig& c, std::optional<core::MotorParams> truth, std::FILE* l)
      : cfg(c), log(l) {
    summary.mode = cfg.driver_name;
    summary.true_params = truth;
    summary.tracking_on_true_speed = true;
    summary.loop.period_us = cfg.controller.core.period_s * 1e6;
    summary.loop.timing = TimingName(cfg.timing);
    if (cfg.initial_command) summary.identification_s = cfg.initial_command->identification_s;
  }

  void Progress(const CycleRecord& r) {
    const core::StepTelemetry& t = r.telemetry;
    const core::MotorParams& e = t.estimate.params;
    std::fprintf(log,
                 "[drive] t=%7.3f s %-8s w=%8.2f w*=%8.2f rad/s  Rs=%.4f L=%.4e ep=%.4f J=%.4e\n",
                 t.measurement.t_s, std::string(core::ToString(r.state)).c_str(),
                 r.has_truth ? r.truth.omega_rad_s : t.measurement.omega_rad_s,
                 t.reference.omega_rad_s, e.Rs_Ohm, e.L_H, e.ep_Nm_A, e.J_kgm2);
  }

  void Add(const CycleRecord& r) {
    ++records;
    last_link = r.link;
    summary.winding = r.winding;
    if (r.state_changed && r.state == core::DriveState::kFault &&
        first_fault.code == core::FaultCode::kNone) {
      first_fault = r.fault;
      const std::string why = DescribeFault(r.fault, fault_settings);
      // The time of the newest sample when it tripped (the telemetry of a cycle that trips is
      // not stepped, so its measurement is empty).
      summary.faults.push_back(
          {std::string(core::ToString(r.fault.code)), why, r.fault.value, r.sample_t_s});
      std::fprintf(log, "[drive] FAULT %s: %s\n", std::string(core::ToString(r.fault.code)).c_str(),
                   why.c_str());
    }
    if (cfg.timing == Timing::kRealtime) {
      wake_hist.Add(static_cast<std::int64_t>(r.wake_latency_us * 1e3F));
    }
    compute_hist.Add(static_cast<std::int64_t>(r.compute_us * 1e3F));
    if (!r.stepped) return;

    ++samples;
    const core::StepTelemetry& t = r.telemetry;
    const bool control = r.state == core::DriveState::kControl;
    if (control && !control_seen) {
      control_seen = true;
      summary.estimate = t.estimate;
    } else if (control && t.estimate.source == core::Estimator::kOutputError &&
               summary.estimate.source != core::Estimator::kOutputError) {
      summary.algebraic = summary.estimate.params;  // the refined estimate replaced it
      summary.estimate = t.estimate;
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
        next_progress_t_s += kProgressInterval_s;
      }
    }
  }

  report::LoopTiming Loop(const LoopCounters& c) const {
    report::LoopTiming l = summary.loop;
    l.cycles = records;
    l.overruns = c.overruns;
    l.missed_slots = c.missed_slots;
    l.telemetry_dropped = c.telemetry_dropped;
    l.samples_published = samples;
    if (cfg.timing == Timing::kRealtime) {
      l.wake_latency_us = {wake_hist.PercentileUs(50), wake_hist.PercentileUs(99),
                           wake_hist.PercentileUs(99.9), wake_hist.MaxUs()};
    }
    l.compute_us = {compute_hist.PercentileUs(50), compute_hist.PercentileUs(99),
                    compute_hist.PercentileUs(99.9), compute_hist.MaxUs()};
    return l;
  }

  void Finish(const LoopCounters& c) {
    summary.loop = Loop(c);
    const drivers::LinkHealth& h = last_link;
    report::LinkSummary& k = summary.link;
    k.driver = cfg.driver_name;
    k.commands_sent = static_cast<std::int64_t>(h.commands_sent);
    k.samples_received = static_cast<std::int64_t>(h.samples_received);
    k.timeouts = static_cast<std::int64_t>(h.timeouts);
    k.protocol_errors = static_cast<std::int64_t>(h.protocol_errors);
    k.e2e_failures = static_cast<std::int64_t>(h.e2e_failures);
    k.frames_lost = static_cast<std::int64_t>(h.frames_lost);
    k.coasted_samples = static_cast<std::int64_t>(h.coasted_samples);
    k.stalls_absorbed = static_cast<std::int64_t>(h.stalls_absorbed);
    k.stall_held_total_ms = h.stall_held_total_ms;
    k.stall_held_max_ms = h.stall_held_max_ms;
    k.round_trip_mean_us = h.round_trip_mean_us;
    k.round_trip_max_us = h.round_trip_max_us;
    report::TakeTracking(acc, summary);
    if (c.telemetry_dropped > 0) {
      summary.faults.push_back(
          {"telemetry_dropped",
           fmt::format("{} cycle records lost: the publisher fell behind", c.telemetry_dropped),
           static_cast<double>(c.telemetry_dropped), 0.0});
    }
  }
};

RunScorer::RunScorer(const DriveServerConfig& config, std::optional<core::MotorParams> truth,
                     std::FILE* log)
    : impl_(std::make_unique<Impl>(config, truth, log)) {}

RunScorer::~RunScorer() = default;

void RunScorer::Add(const CycleRecord& rec) { impl_->Add(rec); }

report::LoopTiming RunScorer::Loop(const LoopCounters& counters) const {
  return impl_->Loop(counters);
}

void RunScorer::Finish(const LoopCounters& counters) { impl_->Finish(counters); }

const report::RunSummary& RunScorer::Summary() const { return impl_->summary; }

const core::Fault& RunScorer::FirstFault() const { return impl_->first_fault; }

}  // namespace bldc::server
