#include "log_events.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace bldc::replay::detail {

namespace {
core::PhaseArray Phase(const double (&a)[3]) { return {a[0], a[1], a[2]}; }
}  // namespace

std::unique_ptr<lcm::LogFile> OpenLog(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(path + ": no such file");
  }
  if (std::filesystem::file_size(path, ec) == 0) throw std::runtime_error(path + ": empty file");
  auto log = std::make_unique<lcm::LogFile>(path, "r");
  if (!log->good()) throw std::runtime_error(path + ": cannot be opened as an LCM log");
  return log;
}

LoggedSample SampleOf(const bldc_lcm::drive_samples_t& m, int n) {
  const auto k = static_cast<std::size_t>(n);
  LoggedSample s;
  s.t_s = m.t_s[k];
  s.stage_time_s = m.stage_time_s[k];
  s.i_A = Phase(m.i_A[k]);
  s.omega_rad_s = m.omega_rad_s[k];
  s.theta_rad = m.theta_rad[k];
  s.u_V = Phase(m.u_V[k]);
  s.u_applied_V = Phase(m.u_applied_V[k]);
  s.u_applied_valid = m.u_applied_valid[k];
  return s;
}

core::IdentifiedParams EstimateOf(const bldc_lcm::identified_params_t& m) {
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
  return e;
}

std::runtime_error NoSamples(const std::string& path, const std::string& samples_channel,
                             const std::map<std::string, std::int64_t>& channels) {
  std::string have;
  for (const auto& [name, count] : channels) {
    have += fmt::format("{}{} ({})", have.empty() ? "" : ", ", name, count);
  }
  return std::runtime_error(
      fmt::format("{}: no {} messages, which replay needs (the log has: {}; another drive's: "
                  "--name NAME)",
                  path, samples_channel, have));
}

double MedianStep(std::vector<double> steps) {
  if (steps.empty()) return 0.0;
  const auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return *mid;
}

std::int64_t MissingPeriods(const std::vector<LoggedSample>& samples, double period_s) {
  if (!(period_s > 0.0)) return 0;
  std::int64_t gaps = 0;
  for (std::size_t n = 1; n < samples.size(); ++n) {
    const double dt = samples[n].t_s - samples[n - 1].t_s;
    if (dt > 1.5 * period_s) gaps += static_cast<std::int64_t>(std::llround(dt / period_s)) - 1;
  }
  return gaps;
}

}  // namespace bldc::replay::detail
