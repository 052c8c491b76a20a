#include "bldc/report/run_summary.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace bldc::report {

std::vector<TrackingWindow> PaperTrackingWindows() {
  return {TrackingWindow{0.15, 0.25}, TrackingWindow{0.40, 0.50}, TrackingWindow{0.60, 1.0}};
}

SummaryAccumulator::SummaryAccumulator()
    : windows_(PaperTrackingWindows()), sum_sq_(windows_.size(), 0.0) {}

void SummaryAccumulator::Add(bool control, double stage_time_s, double omega_rad_s,
                             double omega_ref_rad_s, const core::PhaseArray& u_V,
                             const core::PhaseArray& i_A) {
  for (std::size_t k = 0; k < 3; ++k) {
    peak_u_V_ = std::max(peak_u_V_, std::abs(u_V[k]));
    peak_i_A_ = std::max(peak_i_A_, std::abs(i_A[k]));
    if (control) peak_i_control_A_ = std::max(peak_i_control_A_, std::abs(i_A[k]));
  }
  ++samples_;
  if (!control) return;
  const double err = omega_rad_s - omega_ref_rad_s;
  for (std::size_t s = 0; s < windows_.size(); ++s) {
    TrackingWindow& w = windows_[s];
    // The 1e-9 guard puts a sample that falls on a window edge (t = k·Ts) on the side the
    // exact arithmetic would, whatever the round-off of t.
    if (stage_time_s >= w.from_s - 1e-9 && stage_time_s < w.to_s - 1e-9) {
      sum_sq_[s] += err * err;
      w.max_abs_rad_s = std::max(w.max_abs_rad_s, std::abs(err));
      ++w.samples;
    }
  }
}

std::vector<TrackingWindow> SummaryAccumulator::Windows() const {
  std::vector<TrackingWindow> out = windows_;
  for (std::size_t s = 0; s < out.size(); ++s) {
    if (out[s].samples > 0) {
      out[s].rms_rad_s = std::sqrt(sum_sq_[s] / static_cast<double>(out[s].samples));
    }
  }
  return out;
}

void TakeTracking(const SummaryAccumulator& acc, RunSummary& summary) {
  summary.tracking = acc.Windows();
  summary.peak_abs_u_V = acc.peak_abs_u_V();
  summary.peak_abs_i_A = acc.peak_abs_i_A();
  summary.peak_abs_i_control_A = acc.peak_abs_i_control_A();
}

std::array<double, 4> RelativeErrors(const core::MotorParams& e, const core::MotorParams& t) {
  return {e.Rs_Ohm / t.Rs_Ohm - 1.0, e.L_H / t.L_H - 1.0, e.ep_Nm_A / t.ep_Nm_A - 1.0,
          e.J_kgm2 / t.J_kgm2 - 1.0};
}

namespace {
nlohmann::json ParamsJson(const core::MotorParams& p) {
  return {{"Rs_Ohm", p.Rs_Ohm}, {"L_H", p.L_H}, {"ep_Nm_A", p.ep_Nm_A}, {"J_kgm2", p.J_kgm2}};
}
}  // namespace

nlohmann::json ToJson(const RunSummary& s) {
  nlohmann::json ident = {{"estimated", ParamsJson(s.estimate.params)},
                          {"ep_over_J", s.estimate.ep_over_J},
                          {"gram_rcond", s.estimate.gram_rcond},
                          {"electrical_conditioned", s.estimate.electrical_conditioned},
                          {"mechanical_conditioned", s.estimate.mechanical_conditioned},
                          {"duration_s", s.identification_s},
                          {"estimator", std::string(core::ToString(s.estimate.source))},
                          {"fit_compute_s", s.estimate.compute_s},
                          {"fit_iterations", s.estimate.fit_iterations}};
  const bool has_sigma = s.estimate.sigma.Rs_Ohm > 0.0;
  ident["sigma"] = has_sigma ? ParamsJson(s.estimate.sigma) : nlohmann::json(nullptr);
  ident["algebraic"] = s.algebraic ? ParamsJson(*s.algebraic) : nlohmann::json(nullptr);
  ident["true"] = s.true_params ? ParamsJson(*s.true_params) : nlohmann::json(nullptr);
  nlohmann::json tracking = nlohmann::json::array();
  for (const TrackingWindow& w : s.tracking) {
    const auto error = [&w](double v) { return w.reached() ? nlohmann::json(v) : nullptr; };
    tracking.push_back({{"from_s", w.from_s},
                        {"to_s", w.to_s},
                        {"rms_rad_s", error(w.rms_rad_s)},
                        {"max_abs_rad_s", error(w.max_abs_rad_s)},
                        {"samples", w.samples}});
  }
  nlohmann::json faults = nlohmann::json::array();
  for (const FaultRecord& f : s.faults) {
    faults.push_back({{"name", f.name}, {"reason", f.reason}, {"value", f.value}, {"t_s", f.t_s}});
  }
  const LoopTiming& l = s.loop;
  return {
      {"mode", s.mode},
      {"identification", ident},
      {"tracking", tracking},
      {"tracking_on_true_speed", s.tracking_on_true_speed},
      {"peaks",
       {{"abs_u_V", s.peak_abs_u_V},
        {"abs_i_A", s.peak_abs_i_A},
        {"abs_i_control_A", s.peak_abs_i_control_A}}},
      {"loop",
       {{"period_us", l.period_us},
        {"timing", l.timing},
        {"cycles", l.cycles},
        {"overruns", l.overruns},
        {"missed_slots", l.missed_slots},
        {"telemetry_dropped", l.telemetry_dropped},
        {"samples_published", l.samples_published},
        {"wake_latency_us",
         {{"p50", l.wake_latency_us.p50},
          {"p99", l.wake_latency_us.p99},
          {"p999", l.wake_latency_us.p999},
          {"max", l.wake_latency_us.max}}},
        {"compute_us",
         {{"p50", l.compute_us.p50}, {"p99", l.compute_us.p99}, {"max", l.compute_us.max}}}}},
      {"link",
       {{"driver", s.link.driver},
        {"commands_sent", s.link.commands_sent},
        {"samples_received", s.link.samples_received},
        {"timeouts", s.link.timeouts},
        {"protocol_errors", s.link.protocol_errors},
        {"e2e_failures", s.link.e2e_failures},
        {"frames_lost", s.link.frames_lost},
        {"coasted_samples", s.link.coasted_samples},
        {"stalls_absorbed", s.link.stalls_absorbed},
        {"stall_held_total_ms", s.link.stall_held_total_ms},
        {"stall_held_max_ms", s.link.stall_held_max_ms},
        {"round_trip_mean_us", s.link.round_trip_mean_us},
        {"round_trip_max_us", s.link.round_trip_max_us}}},
      {"commands", {{"received", s.commands.received}, {"undecodable", s.commands.undecodable}}},
      {"faults", faults},
      {"winding",
       {{"valid", s.winding.valid},
        {"Rs_Ohm", s.winding.Rs_Ohm},
        {"reference_Rs_Ohm", s.winding.reference_Rs_Ohm},
        {"rise_K", s.winding.rise_K},
        {"temperature_C", s.winding.temperature_C},
        {"sigma_K", s.winding.sigma_K},
        {"current_limit_factor", s.winding.current_limit_factor},
        {"over_temperature", s.winding.over_temperature}}},
  };
}

std::string FormatSummaryTable(const RunSummary& s) {
  std::string out;
  const core::MotorParams& e = s.estimate.params;
  out += fmt::format("\n  parameter        true          identified     error      sigma   ({})\n",
                     core::ToString(s.estimate.source));
  const auto row = [&](const char* name, double truth, double est, bool has_truth, double sd) {
    const std::string sigma = sd > 0.0 ? fmt::format("{:8.4f} %", 100.0 * sd / est) : "       —";
    if (has_truth) {
      out += fmt::format("  {:<12} {:12.6g}   {:12.6g}   {:+8.4f} %  {}\n", name, truth, est,
                         100.0 * (est / truth - 1.0), sigma);
    } else {
      out += fmt::format("  {:<12} {:>12}   {:12.6g}   {:>10}  {}\n", name, "-", est, "", sigma);
    }
  };
  const core::MotorParams& sd = s.estimate.sigma;
  const core::MotorParams t = s.true_params.value_or(core::MotorParams{0, 0, 0, 0});
  const bool has = s.true_params.has_value();
  row("Rs   [Ohm]", t.Rs_Ohm, e.Rs_Ohm, has, sd.Rs_Ohm);
  row("L    [H]", t.L_H, e.L_H, has, sd.L_H);
  row("ep   [Nm/A]", t.ep_Nm_A, e.ep_Nm_A, has, sd.ep_Nm_A);
  row("J    [kgm2]", t.J_kgm2, e.J_kgm2, has, sd.J_kgm2);
  out += fmt::format("\n  control window [s]    rms |w - w*| [rad/s]   max [rad/s]   ({} speed)\n",
                     s.tracking_on_true_speed ? "true" : "measured");
  for (const TrackingWindow& w : s.tracking) {
    if (w.reached()) {
      out += fmt::format("  [{:.2f}, {:.2f})          {:10.4f}            {:10.4f}\n", w.from_s,
                         w.to_s, w.rms_rad_s, w.max_abs_rad_s);
    } else {
      out += fmt::format("  [{:.2f}, {:.2f})          {:>10}            {:>10}   (not reached)\n",
                         w.from_s, w.to_s, "—", "—");
    }
  }
  out += fmt::format("\n  peak |u| = {:.2f} V, peak |i| = {:.2f} A (control stage {:.2f} A)\n",
                     s.peak_abs_u_V, s.peak_abs_i_A, s.peak_abs_i_control_A);
  if (s.winding.valid) {
    out += fmt::format(
        "  winding {:.1f} C ({:+.1f} K +- {:.1f} K from Rs {:.5g} Ohm / Rs0 {:.5g} Ohm), current "
        "limit x {:.3f}{}\n",
        s.winding.temperature_C, s.winding.rise_K, s.winding.sigma_K, s.winding.Rs_Ohm,
        s.winding.reference_Rs_Ohm, s.winding.current_limit_factor,
        s.winding.over_temperature ? " OVER TEMPERATURE" : "");
  }
  const LoopTiming& l = s.loop;
  if (l.timing != "in-process") {
    out += fmt::format(
        "  loop: {} at {:.0f} us, {} cycles, {} overruns, wake latency p50/p99/p99.9/max "
        "{:.1f}/{:.1f}/{:.1f}/{:.1f} us, compute p50/p99/max {:.1f}/{:.1f}/{:.1f} us, "
        "{} telemetry samples dropped\n",
        l.timing, l.period_us, l.cycles, l.overruns, l.wake_latency_us.p50, l.wake_latency_us.p99,
        l.wake_latency_us.p999, l.wake_latency_us.max, l.compute_us.p50, l.compute_us.p99,
        l.compute_us.max, l.telemetry_dropped);
  }
  if (!s.link.driver.empty()) {
    out += fmt::format(
        "  link: {}, {} commands, {} samples, {} timeouts, {} protocol errors, {} E2E failures, "
        "{} frames lost, {} samples coasted, round trip mean/max {:.1f}/{:.1f} us\n",
        s.link.driver, s.link.commands_sent, s.link.samples_received, s.link.timeouts,
        s.link.protocol_errors, s.link.e2e_failures, s.link.frames_lost, s.link.coasted_samples,
        s.link.round_trip_mean_us, s.link.round_trip_max_us);
    if (s.link.driver == "emulator") {
      out += fmt::format(
          "  host stalls absorbed by the emulator: {} ({:.1f} ms held in all, longest {:.1f} "
          "ms)\n",
          s.link.stalls_absorbed, s.link.stall_held_total_ms, s.link.stall_held_max_ms);
    }
  }
  if (s.commands.received > 0) {
    out += fmt::format("  commands: {} received, {} undecodable (dropped)\n", s.commands.received,
                       s.commands.undecodable);
  }
  for (const FaultRecord& f : s.faults) {
    out += fmt::format("  FAULT {} at t = {:.4f} s: {} (value {})\n", f.name, f.t_s, f.reason,
                       f.value);
  }
  return out;
}

}  // namespace bldc::report
