#include "bldc/replay/identification_log.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <stdexcept>
#include <utility>

#include "bldc/server/lcm_channels.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/plant_params_t.hpp"
#include "log_events.hpp"

namespace bldc::replay {

namespace {

using Samples = bldc_lcm::drive_samples_t;
using detail::Decode;

struct OwnedEstimate {
  std::int64_t sample_utime;
  core::IdentifiedParams estimate;
};

}  // namespace

IdentificationLog ReadIdentificationLog(const std::string& path, std::string_view drive_name) {
  const server::DriveChannels names(drive_name);
  const std::string& kSamples = names.samples;
  const std::string& kIdentified = names.identified;
  const std::string& kPlantParams = names.plant_params;
  const std::unique_ptr<lcm::LogFile> log = detail::OpenLog(path);

  IdentificationLog out;
  std::map<std::string, std::int64_t> channels;
  std::vector<std::int64_t> stage_start_utime;
  std::vector<OwnedEstimate> estimates;
  bool in_stage = false;
  std::int8_t previous_mode = -1;
  for (const lcm::LogEvent* ev = log->readNextEvent(); ev != nullptr; ev = log->readNextEvent()) {
    ++out.events;
    ++channels[ev->channel];
    if (ev->channel == kSamples) {
      const auto m = Decode<Samples>(*ev, path, "drive_samples_t");
      ++out.sample_messages;
      for (int n = 0; n < std::clamp<int>(m.count, 0, 20); ++n) {
        const auto k = static_cast<std::size_t>(n);
        const std::int8_t mode = m.mode[k];
        if (mode == Samples::MODE_IDENTIFY) {
          if (!in_stage || previous_mode != Samples::MODE_IDENTIFY || m.stage_time_s[k] == 0.0) {
            out.stages.emplace_back();
            stage_start_utime.push_back(m.first_sample_utime);
            in_stage = true;
          }
          out.stages.back().samples.push_back(detail::SampleOf(m, n));
        } else if (in_stage) {
          out.stages.back().ended_in_control = mode == Samples::MODE_CONTROL;
          in_stage = false;
        }
        previous_mode = mode;
      }
    } else if (ev->channel == kIdentified) {
      const auto m = Decode<bldc_lcm::identified_params_t>(*ev, path, "identified_params_t");
      // The on-line estimator's are CONTROL's (bldc-replay --online), not the identification's.
      if (m.estimator == bldc_lcm::identified_params_t::ESTIMATOR_ONLINE) continue;
      estimates.push_back({m.sample_utime, detail::EstimateOf(m)});
    } else if (ev->channel == kPlantParams && !out.true_params) {
      // The first: the truth at the start (a scheduled change publishes the later ones).
      const auto m = Decode<bldc_lcm::plant_params_t>(*ev, path, "plant_params_t");
      out.true_params = core::MotorParams{m.Rs_Ohm, m.L_H, m.ep_Nm_A, m.J_kgm2};
    }
  }
  if (out.events == 0) {
    throw std::runtime_error(path + ": no LCM events (not an LCM log, or empty)");
  }
  if (out.sample_messages == 0) throw detail::NoSamples(path, kSamples, channels);
  if (out.stages.empty()) {
    throw std::runtime_error(fmt::format(
        "{}: {} holds no IDENTIFY sample (was the recording started after identification?)", path,
        kSamples));
  }

  // Each estimate belongs to the stage whose first sample it follows; the stage keeps the last.
  for (const OwnedEstimate& e : estimates) {
    const auto it =
        std::upper_bound(stage_start_utime.begin(), stage_start_utime.end(), e.sample_utime);
    if (it == stage_start_utime.begin()) continue;
    const auto stage = static_cast<std::size_t>(it - stage_start_utime.begin() - 1);
    out.stages[stage].live_estimate = e.estimate;
  }

  std::vector<double> steps;
  for (const LoggedStage& st : out.stages) {
    for (std::size_t n = 1; n < st.samples.size(); ++n) {
      steps.push_back(st.samples[n].t_s - st.samples[n - 1].t_s);
    }
  }
  out.period_s = detail::MedianStep(std::move(steps));
  for (LoggedStage& st : out.stages) st.gaps = detail::MissingPeriods(st.samples, out.period_s);
  return out;
}

}  // namespace bldc::replay
