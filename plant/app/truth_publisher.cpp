#include "truth_publisher.hpp"

#include <chrono>
#include <lcm/lcm-cpp.hpp>
#include <stdexcept>
#include <utility>

#include "bldc/rt/clock.hpp"
#include "bldc_lcm/plant_params_t.hpp"
#include "bldc_lcm/plant_samples_t.hpp"

namespace bldc::plant::app {
namespace {

constexpr int kBatchSize = 20;                              // plant_samples_t's arrays
constexpr std::int64_t kMaxBatchAgeNs = 50 * rt::kNsPerMs;  // a slow lockstep drive
constexpr std::int64_t kParamsPeriodNs = rt::kNsPerS;       // 1 Hz
// A ramp changes the parameters every period: published on a change at most this often.
constexpr std::int64_t kParamsMinIntervalNs = 20 * rt::kNsPerMs;

bool SameParams(const core::MotorParams& a, const core::MotorParams& b) noexcept {
  return a.Rs_Ohm == b.Rs_Ohm && a.L_H == b.L_H && a.ep_Nm_A == b.ep_Nm_A && a.J_kgm2 == b.J_kgm2;
}
constexpr auto kIdleSleep = std::chrono::milliseconds(1);

}  // namespace

struct TruthPublisher::Impl {
  std::unique_ptr<lcm::LCM> owned;
  lcm::LCM& lcm;
  PlantParamsInfo info;
  server::DriveChannels channels{info.name};
  bldc_lcm::plant_samples_t batch{};
  std::int64_t batch_started_ns = 0;
  std::int64_t periods = 0;
  std::int64_t last_params_ns = 0;
  core::MotorParams published{};  // the parameters last published

  Impl(std::unique_ptr<lcm::LCM> own, lcm::LCM& use, PlantParamsInfo i)
      : owned(std::move(own)), lcm(use), info(std::move(i)) {}
};

std::unique_ptr<TruthPublisher::Impl> TruthPublisher::MakeOwning(const std::string& url,
                                                                 PlantParamsInfo info) {
  auto owned = std::make_unique<lcm::LCM>(url);
  lcm::LCM& ref = *owned;
  return std::make_unique<Impl>(std::move(owned), ref, std::move(info));
}

TruthPublisher::TruthPublisher(lcm::LCM& lcm, PlantParamsInfo info, TruthQueue& queue)
    : impl_(std::make_unique<Impl>(nullptr, lcm, std::move(info))), queue_(queue) {}

TruthPublisher::TruthPublisher(const std::string& url, PlantParamsInfo info, TruthQueue& queue)
    : impl_(MakeOwning(url, std::move(info))), queue_(queue) {
  if (!impl_->lcm.good()) {
    throw std::runtime_error("--lcm-url " + url +
                             ": LCM could not start on this provider (no multicast route? "
                             "use --no-lcm to run without telemetry)");
  }
}

TruthPublisher::~TruthPublisher() { Stop(); }

void TruthPublisher::Start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] { Run(); });
}

void TruthPublisher::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void TruthPublisher::Run() {
  Impl& m = *impl_;
  const auto publish_params = [&](std::int64_t now_ns) {
    bldc_lcm::plant_params_t p{};
    p.utime = rt::RealtimeNowUs();
    p.Rs_Ohm = m.info.params.Rs_Ohm;
    p.L_H = m.info.params.L_H;
    p.ep_Nm_A = m.info.params.ep_Nm_A;
    p.J_kgm2 = m.info.params.J_kgm2;
    p.tau_load_Nm = m.info.tau_load_Nm;
    p.period_us = m.info.period_us;
    p.timing = m.info.timing;
    p.noise_mode = m.info.noise_mode;
    p.snr_db = m.info.snr_db;
    p.seed = m.info.seed;
    p.periods = m.periods;
    p.name = m.info.name;
    if (m.lcm.publish(m.channels.plant_params, &p) != 0) ++failures_;
    m.last_params_ns = now_ns;
    m.published = m.info.params;
  };
  const auto flush = [&] {
    if (m.batch.count == 0) return;
    m.batch.utime = rt::RealtimeNowUs();
    if (m.lcm.publish(m.channels.plant_truth, &m.batch) == 0) {
      ++batches_;
    } else {
      ++failures_;
    }
    m.batch = bldc_lcm::plant_samples_t{};
  };
  const auto add = [&](const TruthRecord& r, std::int64_t now_ns) {
    auto& b = m.batch;
    if (b.count > 0 && r.sequence != b.first_sequence + b.count) flush();  // a gap (drops)
    if (b.count == 0) {
      b.first_sequence = r.sequence;
      m.batch_started_ns = now_ns;
    }
    const int k = b.count;
    b.t_s[k] = r.t_s;
    for (std::size_t j = 0; j < 3; ++j) {
      b.i_A[k][j] = r.i_A[j];
      b.u_V[k][j] = r.u_V[j];
    }
    b.omega_rad_s[k] = r.omega_rad_s;
    b.theta_rad[k] = r.theta_rad;
    b.tau_load_Nm[k] = r.tau_load_Nm;
    b.Rs_Ohm[k] = r.params.Rs_Ohm;
    b.L_H[k] = r.params.L_H;
    b.ep_Nm_A[k] = r.params.ep_Nm_A;
    b.J_kgm2[k] = r.params.J_kgm2;
    b.count = static_cast<std::int16_t>(k + 1);
    m.periods = r.sequence + 1;
    m.info.tau_load_Nm = r.tau_load_Nm;
    m.info.params = r.params;
    if (b.count == kBatchSize) flush();
  };

  publish_params(rt::MonotonicNowNs());
  for (;;) {
    const bool stopping = stop_.load();
    TruthRecord r;
    std::int64_t now_ns = rt::MonotonicNowNs();
    while (queue_.TryPop(r)) add(r, now_ns);
    now_ns = rt::MonotonicNowNs();
    if (m.batch.count > 0 && now_ns - m.batch_started_ns > kMaxBatchAgeNs) flush();
    const bool changed = !SameParams(m.info.params, m.published) &&
                         now_ns - m.last_params_ns >= kParamsMinIntervalNs;
    if (changed || now_ns - m.last_params_ns >= kParamsPeriodNs) publish_params(now_ns);
    if (stopping) {
      while (queue_.TryPop(r)) add(r, now_ns);
      flush();
      if (!SameParams(m.info.params, m.published)) publish_params(now_ns);  // the final truth
      return;
    }
    std::this_thread::sleep_for(kIdleSleep);
  }
}

}  // namespace bldc::plant::app
