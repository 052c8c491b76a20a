#include "bldc/replay/control_log.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <stdexcept>
#include <utility>

#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/plant_samples_t.hpp"
#include "log_events.hpp"

namespace bldc::replay {

namespace {

using Samples = bldc_lcm::drive_samples_t;
using Identified = bldc_lcm::identified_params_t;
using detail::Decode;

core::OnlineEstimate OnlineOf(const Identified& m) {
  core::OnlineEstimate e;
  e.params = {m.Rs_Ohm, m.L_H, m.ep_Nm_A, m.J_kgm2};
  e.sigma = {m.Rs_sigma_Ohm, m.L_sigma_H, m.ep_sigma_Nm_A, m.J_sigma_kgm2};
  e.tau_load_Nm = m.tau_load_Nm;
  e.tau_load_sigma_Nm = m.tau_load_sigma_Nm;
  for (std::size_t k = 0; k < core::kOnlineParams; ++k) {
    e.state[k] = static_cast<core::OnlineState>(m.online_state[k]);
  }
  e.plausible = m.electrical_conditioned;
  return e;
}

// The stage whose samples span t_s, if any (stages in time order).
ControlStage* StageAt(std::vector<ControlStage>& stages, double t_s) {
  const auto it =
      std::upper_bound(stages.begin(), stages.end(), t_s,
                       [](double t, const ControlStage& st) { return t < st.samples.front().t_s; });
  if (it == stages.begin()) return nullptr;
  ControlStage& st = *(it - 1);
  return t_s <= st.samples.back().t_s ? &st : nullptr;
}

}  // namespace

std::optional<TrueSample> ControlLog::TruthAt(double t_s) const {
  if (truth.empty()) return std::nullopt;
  const auto it = std::lower_bound(truth.begin(), truth.end(), t_s,
                                   [](const TrueSample& s, double t) { return s.t_s < t; });
  const double tolerance_s = 0.25 * (period_s > 0.0 ? period_s : 1e-4);
  const TrueSample* best = nullptr;
  if (it != truth.end()) best = &*it;
  if (it != truth.begin() &&
      (best == nullptr || std::abs((it - 1)->t_s - t_s) < std::abs(best->t_s - t_s))) {
    best = &*(it - 1);
  }
  if (best == nullptr || std::abs(best->t_s - t_s) > tolerance_s) return std::nullopt;
  return *best;
}

ControlLog ReadControlLog(const std::string& path, std::string_view drive_name) {
  const server::DriveChannels names(drive_name);
  const std::unique_ptr<lcm::LogFile> log = detail::OpenLog(path);

  ControlLog out;
  std::map<std::string, std::int64_t> channels;
  std::vector<Identified> published;
  std::int8_t previous_mode = -1;
  for (const lcm::LogEvent* ev = log->readNextEvent(); ev != nullptr; ev = log->readNextEvent()) {
    ++out.events;
    ++channels[ev->channel];
    if (ev->channel == names.samples) {
      const auto m = Decode<Samples>(*ev, path, "drive_samples_t");
      ++out.sample_messages;
      for (int n = 0; n < std::clamp<int>(m.count, 0, 20); ++n) {
        const auto k = static_cast<std::size_t>(n);
        const std::int8_t mode = m.mode[k];
        if (mode == Samples::MODE_CONTROL) {
          if (previous_mode != Samples::MODE_CONTROL || m.stage_time_s[k] == 0.0) {
            out.stages.emplace_back();
          }
          out.stages.back().samples.push_back(detail::SampleOf(m, n));
        }
        previous_mode = mode;
      }
    } else if (ev->channel == names.identified) {
      published.push_back(Decode<Identified>(*ev, path, "identified_params_t"));
    } else if (ev->channel == names.plant_truth) {
      const auto m = Decode<bldc_lcm::plant_samples_t>(*ev, path, "plant_samples_t");
      for (std::size_t k = 0; k < static_cast<std::size_t>(std::clamp<int>(m.count, 0, 20)); ++k) {
        out.truth.push_back(
            {m.t_s[k], {m.Rs_Ohm[k], m.L_H[k], m.ep_Nm_A[k], m.J_kgm2[k]}, m.tau_load_Nm[k]});
      }
    }
  }
  if (out.events == 0) {
    throw std::runtime_error(path + ": no LCM events (not an LCM log, or empty)");
  }
  if (out.sample_messages == 0) throw detail::NoSamples(path, names.samples, channels);
  if (out.stages.empty()) {
    throw std::runtime_error(fmt::format(
        "{}: {} holds no CONTROL sample (did the run reach control?)", path, names.samples));
  }
  // The log holds messages in the order they arrived; the stages and the truth go by time.
  std::stable_sort(out.truth.begin(), out.truth.end(),
                   [](const TrueSample& a, const TrueSample& b) { return a.t_s < b.t_s; });
  for (ControlStage& st : out.stages) {
    std::stable_sort(st.samples.begin(), st.samples.end(),
                     [](const LoggedSample& a, const LoggedSample& b) { return a.t_s < b.t_s; });
  }

  for (const Identified& m : published) {
    ControlStage* st = StageAt(out.stages, m.sample_t_s);
    if (st == nullptr) continue;  // an identification's
    if (m.estimator == Identified::ESTIMATOR_ONLINE) {
      st->online.push_back({m.sample_t_s, OnlineOf(m)});
    } else {
      const bool refined = m.refine_status != Identified::REFINE_NONE;
      st->estimates.push_back({m.sample_t_s, detail::EstimateOf(m), refined,
                               refined && m.refine_status == Identified::REFINE_OK});
    }
  }
  const auto by_time = [](const auto& a, const auto& b) { return a.sample_t_s < b.sample_t_s; };
  std::vector<double> steps;
  for (ControlStage& st : out.stages) {
    std::stable_sort(st.online.begin(), st.online.end(), by_time);
    std::stable_sort(st.estimates.begin(), st.estimates.end(), by_time);
    for (std::size_t n = 1; n < st.samples.size(); ++n) {
      steps.push_back(st.samples[n].t_s - st.samples[n - 1].t_s);
    }
  }
  out.period_s = detail::MedianStep(std::move(steps));
  for (ControlStage& st : out.stages) st.gaps = detail::MissingPeriods(st.samples, out.period_s);
  return out;
}

}  // namespace bldc::replay
