#include "bldc/replay/identification_log.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <stdexcept>

#include "bldc/server/lcm_channels.hpp"
#include "bldc_lcm/drive_samples_t.hpp"
#include "bldc_lcm/identified_params_t.hpp"
#include "bldc_lcm/plant_params_t.hpp"

namespace bldc::replay {

namespace {

using Samples = bldc_lcm::drive_samples_t;

template <typename M>
M Decode(const lcm::LogEvent& ev, const std::string& path, const char* type) {
  M msg;
  if (msg.decode(ev.data, 0, ev.datalen) < 0) {
    throw std::runtime_error(fmt::format(
        "{}: event {} on {} does not decode as bldc_lcm::{} (a log of other message types?)", path,
        ev.eventnum, ev.channel, type));
  }
  return msg;
}

core::PhaseArray Phase(const double (&a)[3]) { return {a[0], a[1], a[2]}; }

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
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(path + ": no such file");
  }
  if (std::filesystem::file_size(path, ec) == 0) throw std::runtime_error(path + ": empty file");
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": cannot be opened as an LCM log");

  IdentificationLog out;
  std::map<std::string, std::int64_t> channels;
  std::vector<std::int64_t> stage_start_utime;
  std::vector<OwnedEstimate> estimates;
  bool in_stage = false;
  std::int8_t previous_mode = -1;
  for (const lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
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
          LoggedSample s;
          s.t_s = m.t_s[k];
          s.stage_time_s = m.stage_time_s[k];
          s.i_A = Phase(m.i_A[k]);
          s.omega_rad_s = m.omega_rad_s[k];
          s.theta_rad = m.theta_rad[k];
          s.u_V = Phase(m.u_V[k]);
          s.u_applied_V = Phase(m.u_applied_V[k]);
          s.u_applied_valid = m.u_applied_valid[k];
          out.stages.back().samples.push_back(s);
        } else if (in_stage) {
          out.stages.back().ended_in_control = mode == Samples::MODE_CONTROL;
          in_stage = false;
        }
        previous_mode = mode;
      }
    } else if (ev->channel == kIdentified) {
      const auto m = Decode<bldc_lcm::identified_params_t>(*ev, path, "identified_params_t");
      core::IdentifiedParams e;
      e.params = {m.Rs_Ohm, m.L_H, m.ep_Nm_A, m.J_kgm2};
      e.ep_over_J = m.ep_over_J;
      e.gram_rcond = m.gram_rcond;
      e.electrical_conditioned = m.electrical_conditioned;
      e.mechanical_conditioned = m.mechanical_conditioned;
      e.source = m.estimator == bldc_lcm::identified_params_t::ESTIMATOR_OUTPUT_ERROR
                     ? core::Estimator::kOutputError
                     : core::Estimator::kAlgebraic;
      e.sigma = {m.Rs_sigma_Ohm, m.L_sigma_H, m.ep_sigma_Nm_A, m.J_sigma_kgm2};
      e.compute_s = m.fit_compute_s;
      e.fit_iterations = m.fit_iterations;
      estimates.push_back({m.sample_utime, e});
    } else if (ev->channel == kPlantParams) {
      const auto m = Decode<bldc_lcm::plant_params_t>(*ev, path, "plant_params_t");
      out.true_params = core::MotorParams{m.Rs_Ohm, m.L_H, m.ep_Nm_A, m.J_kgm2};
    }
  }
  if (out.events == 0) {
    throw std::runtime_error(path + ": no LCM events (not an LCM log, or empty)");
  }
  if (out.sample_messages == 0) {
    std::string have;
    for (const auto& [name, count] : channels) {
      have += fmt::format("{}{} ({})", have.empty() ? "" : ", ", name, count);
    }
    throw std::runtime_error(
        fmt::format("{}: no {} messages, which replay needs (the log has: {}; another drive's: "
                    "--name NAME)",
                    path, kSamples, have));
  }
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
  if (!steps.empty()) {
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    out.period_s = sorted[sorted.size() / 2];
  }
  if (out.period_s > 0.0) {
    for (LoggedStage& st : out.stages) {
      for (std::size_t n = 1; n < st.samples.size(); ++n) {
        const double dt = st.samples[n].t_s - st.samples[n - 1].t_s;
        if (dt > 1.5 * out.period_s) {
          st.gaps += static_cast<std::int64_t>(std::llround(dt / out.period_s)) - 1;
        }
      }
    }
  }
  return out;
}

}  // namespace bldc::replay
