#include "bldc/core/online_estimator.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "bldc/core/check.hpp"

namespace bldc::core {

double BackEmfShapeIntegral(double theta_rad) noexcept {
  constexpr double kPi = std::numbers::pi;
  constexpr double kE0 = -kPi / 3.0;  // E(−π/6); any constant will do, this centres E on 0
  const double th = WrapToProfileInterval(theta_rad);
  if (th <= kPi / 6.0) return kE0 + 3.0 * th * th / kPi - kPi / 12.0;
  if (th <= 5.0 * kPi / 6.0) return kE0 + (th - kPi / 6.0);
  if (th <= 7.0 * kPi / 6.0) {
    const double d = th - kPi;
    return kE0 + 2.0 * kPi / 3.0 - 3.0 * d * d / kPi + kPi / 12.0;
  }
  return kE0 + 2.0 * kPi / 3.0 - (th - 7.0 * kPi / 6.0);
}

PhaseArray ZeroTorqueShapes(double theta_rad) noexcept {
  const PhaseArray e = BackEmfShapes(theta_rad);
  const double e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];  // >= 2: two phases are flat
  const double along = (e[0] + e[1] + e[2]) / e2;
  PhaseArray z{1.0 - along * e[0], 1.0 - along * e[1], 1.0 - along * e[2]};
  const double peak = std::max({std::abs(z[0]), std::abs(z[1]), std::abs(z[2])});
  for (double& v : z) v /= peak;
  return z;
}

std::string_view ToString(OnlineState s) noexcept {
  switch (s) {
    case OnlineState::kOff:
      return "off";
    case OnlineState::kFrozen:
      return "frozen";
    case OnlineState::kUpdating:
      return "updating";
    case OnlineState::kExciting:
      return "exciting";
    case OnlineState::kImplausible:
      return "implausible";
  }
  return "unknown";
}

Invalid ValidateOnlineEstimatorConfig(const OnlineEstimatorConfig& c) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!(positive(c.electrical_window_s) && c.electrical_window_s <= 1.0)) {
    return Refuse("electrical_window_s", "must be in (0, 1], got ", c.electrical_window_s);
  }
  if (!(non_negative(c.encoder_count_rad) && c.encoder_count_rad < 1.0)) {
    return Refuse("encoder_count_rad", "must be in [0, 1), got ", c.encoder_count_rad);
  }
  if (!positive(c.model_error_V)) {
    return Refuse("model_error_V", "must be > 0, got ", c.model_error_V);
  }
  if (!positive(c.model_error_Nm)) {
    return Refuse("model_error_Nm", "must be > 0, got ", c.model_error_Nm);
  }
  if (!(positive(c.mechanical_window_s) && c.mechanical_window_s <= 1.0)) {
    return Refuse("mechanical_window_s", "must be in (0, 1], got ", c.mechanical_window_s);
  }
  const MotorParams& d = c.drift_per_sqrt_s;
  if (!(non_negative(d.Rs_Ohm) && non_negative(d.L_H) && non_negative(d.ep_Nm_A) &&
        non_negative(d.J_kgm2) && non_negative(c.tau_load_drift_Nm_per_sqrt_s))) {
    return Refuse("drift_per_sqrt_s", "every drift must be finite and >= 0");
  }
  if (!(non_negative(c.Rs_rate_drift_per_s_sqrt_s) && positive(c.max_Rs_rate_sigma_per_s))) {
    return Refuse("Rs_rate_drift_per_s_sqrt_s", "the rate's drift must be >= 0, its cap > 0");
  }
  if (!positive(c.prior_relative_sigma)) {
    return Refuse("prior_relative_sigma", "must be > 0, got ", c.prior_relative_sigma);
  }
  if (!positive(c.information_time_s)) {
    return Refuse("information_time_s", "must be > 0, got ", c.information_time_s);
  }
  const MotorParams& f = c.freeze_above_relative_sigma;
  if (!(positive(f.Rs_Ohm) && positive(f.L_H) && positive(f.ep_Nm_A) && positive(f.J_kgm2))) {
    return Refuse("freeze_above_relative_sigma", "every threshold must be > 0");
  }
  if (!(positive(c.max_relative_sigma) && c.max_relative_sigma >= c.prior_relative_sigma)) {
    return Refuse("max_relative_sigma", "must be >= prior_relative_sigma, got ",
                  c.max_relative_sigma);
  }
  if (!positive(c.max_tau_load_sigma_Nm)) {
    return Refuse("max_tau_load_sigma_Nm", "must be > 0, got ", c.max_tau_load_sigma_Nm);
  }
  if (!(positive(c.excite_rs_above_relative_sigma) && positive(c.excite_j_above_relative_sigma))) {
    return Refuse("excite_rs_above_relative_sigma", "the excitation thresholds must be > 0");
  }
  if (!(non_negative(c.zero_torque_current_A) && non_negative(c.ip_dither_A) &&
        non_negative(c.dither_frequency_rad_s))) {
    return Refuse("zero_torque_current_A",
                  "the excitation's amplitudes and frequency must be >= 0");
  }
  if (!(positive(c.min_ratio) && c.min_ratio < 1.0 && std::isfinite(c.max_ratio) &&
        c.max_ratio > 1.0)) {
    return Refuse("min_ratio",
                  "the plausible range must hold 1: min_ratio in (0, 1), max_ratio > 1");
  }
  if (!(positive(c.change_nis) && c.change_nis > 1.0)) {
    return Refuse("change_nis", "must be > 1, got ", c.change_nis);
  }
  return {};
}

namespace {

OnlineEstimatorConfig Checked(const OnlineEstimatorConfig& c) {
  const std::string error = ValidateOnlineEstimatorConfig(c).Message();
  BLDC_CHECK(error.empty(), error.c_str());
  return c;
}

int PeriodsIn(double window_s, double period_s) {
  return std::max(8, static_cast<int>(std::lround(window_s / period_s)));
}

// Electrical interval weight wn, n = 1..N: 4x(1 − x), x = (n − 1)/(N − 1); 0 at both ends.
double IntervalWeight(int n, int big_n) noexcept {
  if (n < 1 || n > big_n) return 0.0;
  const double x = static_cast<double>(n - 1) / static_cast<double>(big_n - 1);
  return 4.0 * x * (1.0 - x);
}

// Mechanical sample weight vm, m = 0..M: 16x²(1 − x)², x = m/M; 0 outside [0, M], so that vm
// and its first difference vanish at both ends.
double SampleWeight(int m, int big_m) noexcept {
  if (m < 0 || m > big_m) return 0.0;
  const double x = static_cast<double>(m) / static_cast<double>(big_m);
  const double b = x * (1.0 - x);
  return 16.0 * b * b;
}

constexpr double kNoiseRate = 0.02;  // the row noise estimate's weight per row
constexpr std::int64_t kNoiseWarmupRows = 30;
constexpr double kNisRate = 0.3;   // the change detector's weight per block
constexpr double kClipNis = 16.0;  // an innovation beyond 4σ counts as 4σ

// One scalar Kalman update of (x, P) with row phi, value y and noise variance r; parameters
// without `informed` keep a zero gain (Schmidt), the Joseph form keeps P right for that gain.
// Returns the normalized innovation².
template <int N>
double KalmanRow(Eigen::Matrix<double, N, 1>& x, Eigen::Matrix<double, N, N>& p,
                 const Eigen::Matrix<double, N, 1>& phi, double y, double r,
                 const std::array<bool, static_cast<std::size_t>(N)>& informed) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  const Vec p_phi = p * phi;
  const double s = phi.dot(p_phi) + r;
  double nu = y - phi.dot(x);
  const double nis = nu * nu / s;
  if (nis > kClipNis) nu *= std::sqrt(kClipNis / nis);
  Vec k = p_phi / s;
  for (int i = 0; i < N; ++i) {
    if (!informed[static_cast<std::size_t>(i)]) k(i) = 0.0;
  }
  x += k * nu;
  const Mat a = Mat::Identity() - k * phi.transpose();
  p = a * p * a.transpose() + (r * k) * k.transpose();
  p = 0.5 * (p + p.transpose()).eval();
  return nis;
}

// The row noise variance from the innovations: a plain mean over the first rows (the start
// may be a transient), then an exponential one whose samples are clamped to [r/4, 4r], so that
// a change in the parameters does not pass for noise.
template <int N>
void UpdateNoise(double& r, std::int64_t rows, const Eigen::Matrix<double, N, 1>& phi, double nu2,
                 const Eigen::Matrix<double, N, N>& p) noexcept {
  const double sample = std::max(nu2 - phi.dot(p * phi), 0.0);
  if (rows < kNoiseWarmupRows) {
    r += (sample - r) / static_cast<double>(rows + 2);
  } else {
    r += kNoiseRate * (std::clamp(sample, 0.25 * r, 4.0 * r) - r);
  }
}

// Which parameters the recent information pins to a marginal σ below `limit` (each in its
// unit), with a prior of `cap` so that a singular information matrix inverts.
template <int N>
std::array<bool, static_cast<std::size_t>(N)> Informed(
    const Eigen::Matrix<double, N, N>& info, const Eigen::Matrix<double, N, 1>& cap,
    const Eigen::Matrix<double, N, 1>& limit) noexcept {
  Eigen::Matrix<double, N, N> a = info;
  for (int i = 0; i < N; ++i) a(i, i) += 1.0 / (cap(i) * cap(i));
  const Eigen::Matrix<double, N, N> cov = a.inverse();
  std::array<bool, static_cast<std::size_t>(N)> out{};
  for (int i = 0; i < N; ++i) out[static_cast<std::size_t>(i)] = cov(i, i) < limit(i) * limit(i);
  return out;
}

}  // namespace

OnlineEstimator::OnlineEstimator(const OnlineEstimatorConfig& config, double period_s)
    : config_(Checked(config)),
      period_s_(period_s),
      n_e_(PeriodsIn(config_.electrical_window_s, period_s)),
      n_m_(PeriodsIn(config_.mechanical_window_s, period_s)),
      theta_offset_rad_(0.5 * config_.encoder_count_rad) {
  BLDC_CHECK(std::isfinite(period_s) && period_s > 0.0, "OnlineEstimator: period must be > 0");
}

void OnlineEstimator::Start(const MotorParams& start, const MotorParams& sigma) noexcept {
  start_ = start;
  tau_scale_Nm_ = start.ep_Nm_A;  // the torque of 1 A of τu
  running_ = true;
  have_prev_ = false;
  re_ = rm_ = 0.0;
  nis_e_ = nis_m_ = 1.0;
  me_.setZero();
  mm_.setZero();
  informed_e_ = {false, false, false};
  informed_m_ = {false, false};
  xm_(1) = 0.0;
  pm_.setZero();
  pm_(1, 1) = std::pow(config_.max_tau_load_sigma_Nm / tau_scale_Nm_, 2);
  request_ = {};
  estimate_ = {};
  Rebase(start, sigma);
}

void OnlineEstimator::Rebase(const MotorParams& params, const MotorParams& sigma) noexcept {
  const auto rel_var = [&](double s, double v, double v0) {
    const double rel = s > 0.0 ? s / v : config_.prior_relative_sigma;
    return rel * rel * (v / v0) * (v / v0);
  };
  xe_ << params.L_H / start_.L_H, params.Rs_Ohm / start_.Rs_Ohm, params.ep_Nm_A / start_.ep_Nm_A,
      0.0;
  pe_.setZero();
  pe_(0, 0) = rel_var(sigma.L_H, params.L_H, start_.L_H);
  pe_(1, 1) = rel_var(sigma.Rs_Ohm, params.Rs_Ohm, start_.Rs_Ohm);
  pe_(2, 2) = rel_var(sigma.ep_Nm_A, params.ep_Nm_A, start_.ep_Nm_A);
  xm_(0) = params.J_kgm2 / start_.J_kgm2;
  pm_(0, 1) = pm_(1, 0) = 0.0;
  pm_(0, 0) = rel_var(sigma.J_kgm2, params.J_kgm2, start_.J_kgm2);
  Publish();
}

void OnlineEstimator::Stop() noexcept {
  running_ = false;
  request_ = {};
  estimate_.state.fill(OnlineState::kOff);
}

void OnlineEstimator::RestartBlocks(const Measurement& m) noexcept {
  k_e_ = k_m_ = 0;
  y_e_ = d_e_ = b_e_ = c_e_ = PhaseArray{};
  s_e_ = 0.0;
  y_theta_ = t_m_ = v_m_ = 0.0;
  theta0_rad_ = m.theta_rad;
  prev_i_A_ = m.i_A;
  for (std::size_t k = 0; k < 3; ++k) {
    prev_E_[k] = BackEmfShapeIntegral(m.theta_rad + theta_offset_rad_ - kPhaseShift_rad[k]);
  }
  prev_t_s_ = m.t_s;
  have_prev_ = true;
}

void OnlineEstimator::Update(const Measurement& m, const PhaseArray& u_held_V,
                             double tau_u_A) noexcept {
  if (!running_) return;
  const double dt = m.t_s - prev_t_s_;
  if (!have_prev_ || !(dt > 0.5 * period_s_ && dt < 1.5 * period_s_)) {
    RestartBlocks(m);
    return;
  }
  prev_t_s_ = m.t_s;

  // Electrical: this sample ends interval n = k_e_.
  const int n = ++k_e_;
  const double w = IntervalWeight(n, n_e_);
  const double w_next = IntervalWeight(n + 1, n_e_);
  for (std::size_t k = 0; k < 3; ++k) {
    const double e_int = BackEmfShapeIntegral(m.theta_rad + theta_offset_rad_ - kPhaseShift_rad[k]);
    y_e_[k] += w * dt * u_held_V[k];
    b_e_[k] += w * dt * 0.5 * (m.i_A[k] + prev_i_A_[k]);
    c_e_[k] += w * (e_int - prev_E_[k]);
    if (n < n_e_) d_e_[k] += (w - w_next) * m.i_A[k];
    prev_E_[k] = e_int;
  }
  s_e_ += w * dt;
  prev_i_A_ = m.i_A;
  bool closed = false;
  if (n == n_e_) {
    CloseElectricalBlock();
    k_e_ = 0;
    y_e_ = d_e_ = b_e_ = c_e_ = PhaseArray{};
    s_e_ = 0.0;
    closed = true;
  }

  // Mechanical: this is sample j = k_m_ of the block (sample 0 was its start).
  const int j = ++k_m_;
  const double c =
      SampleWeight(j - 1, n_m_) - 2.0 * SampleWeight(j, n_m_) + SampleWeight(j + 1, n_m_);
  const double v = SampleWeight(j, n_m_);
  y_theta_ += c * (m.theta_rad - theta0_rad_);
  t_m_ += v * tau_u_A;
  v_m_ += v;
  if (j == n_m_) {
    CloseMechanicalBlock();
    k_m_ = 0;
    theta0_rad_ = m.theta_rad;
    y_theta_ = t_m_ = v_m_ = 0.0;
    closed = true;
  }
  if (closed) Publish();
}

void OnlineEstimator::CloseElectricalBlock() noexcept {
  if (!(s_e_ > 0.0)) return;
  const double block_s = n_e_ * period_s_;
  // Prediction: Rs moves at its rate while it is updated (a frozen Rs is held), then the
  // random walks, each up to its cap.
  if (informed_e_[1]) {
    Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
    f(1, 3) = block_s;
    xe_ = f * xe_;
    pe_ = f * pe_ * f.transpose();
  }
  const Eigen::Vector3d drift(config_.drift_per_sqrt_s.L_H, config_.drift_per_sqrt_s.Rs_Ohm,
                              config_.drift_per_sqrt_s.ep_Nm_A);
  const double cap2 = config_.max_relative_sigma * config_.max_relative_sigma;
  for (int i = 0; i < 3; ++i) {
    if (pe_(i, i) < cap2) pe_(i, i) = std::min(cap2, pe_(i, i) + drift(i) * drift(i) * block_s);
  }
  const double rate_cap2 = config_.max_Rs_rate_sigma_per_s * config_.max_Rs_rate_sigma_per_s;
  const double rate_drift = config_.Rs_rate_drift_per_s_sqrt_s;
  if (pe_(3, 3) < rate_cap2) {
    pe_(3, 3) = std::min(rate_cap2, pe_(3, 3) + rate_drift * rate_drift * block_s);
  }
  std::array<Eigen::Vector4d, 3> phi;
  std::array<double, 3> y{};
  for (std::size_t k = 0; k < 3; ++k) {
    phi[k] << d_e_[k] * start_.L_H / s_e_, b_e_[k] * start_.Rs_Ohm / s_e_,
        -c_e_[k] * start_.ep_Nm_A / s_e_, 0.0;
    y[k] = y_e_[k] / s_e_;
  }
  if (re_ <= 0.0) {
    // The first block only measures the rows' noise, at the start estimate.
    double sum = 0.0;
    for (std::size_t k = 0; k < 3; ++k) sum += std::pow(y[k] - phi[k].dot(xe_), 2);
    re_ = std::max(sum / 3.0, config_.model_error_V * config_.model_error_V);
    return;
  }
  me_ *= std::exp(-block_s / config_.information_time_s);
  for (const Eigen::Vector4d& row : phi) {
    const Eigen::Vector3d r3 = row.head<3>();
    me_ += r3 * r3.transpose() / re_;
  }
  informed_e_ = Informed<3>(me_, Eigen::Vector3d::Constant(config_.max_relative_sigma),
                            Eigen::Vector3d(config_.freeze_above_relative_sigma.L_H,
                                            config_.freeze_above_relative_sigma.Rs_Ohm,
                                            config_.freeze_above_relative_sigma.ep_Nm_A));
  for (std::size_t i = 0; i < 3; ++i) {
    if (estimate_.state[i == 0   ? kOnlineL
                        : i == 1 ? kOnlineRs
                                 : kOnlineEp] == OnlineState::kImplausible) {
      informed_e_[i] = false;
    }
  }
  // Rs's rate is learnt when Rs is.
  const std::array<bool, 4> informed{informed_e_[0], informed_e_[1], informed_e_[2],
                                     informed_e_[1] && rate_drift > 0.0};
  double nis_sum = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double nu = y[k] - phi[k].dot(xe_);
    const Eigen::Matrix4d p_before = pe_;
    nis_sum += KalmanRow<4>(xe_, pe_, phi[k], y[k], re_, informed);
    UpdateNoise<4>(re_, estimate_.electrical_rows + static_cast<std::int64_t>(k), phi[k], nu * nu,
                   p_before);
    re_ = std::max(re_, config_.model_error_V * config_.model_error_V);
  }
  nis_e_ += kNisRate * (nis_sum / 3.0 - nis_e_);
  if (nis_e_ > config_.change_nis) {
    // A run of large innovations: something changed; reopen what the data can see.
    for (int i = 0; i < 3; ++i) {
      if (informed_e_[static_cast<std::size_t>(i)]) pe_(i, i) = std::max(pe_(i, i), 0.01);
    }
    nis_e_ = 1.0;
  }
  estimate_.electrical_rows += 3;
}

void OnlineEstimator::CloseMechanicalBlock() noexcept {
  if (!(v_m_ > 0.0)) return;
  const double block_s = n_m_ * period_s_;
  const double cap_j2 = config_.max_relative_sigma * config_.max_relative_sigma;
  const double cap_t = config_.max_tau_load_sigma_Nm / tau_scale_Nm_;
  const double drift_j = config_.drift_per_sqrt_s.J_kgm2;
  const double drift_t = config_.tau_load_drift_Nm_per_sqrt_s / tau_scale_Nm_;
  if (pm_(0, 0) < cap_j2) pm_(0, 0) = std::min(cap_j2, pm_(0, 0) + drift_j * drift_j * block_s);
  if (pm_(1, 1) < cap_t * cap_t) {
    pm_(1, 1) = std::min(cap_t * cap_t, pm_(1, 1) + drift_t * drift_t * block_s);
  }
  const double ep = start_.ep_Nm_A * xe_(2);
  const Eigen::Vector2d phi(y_theta_ * start_.J_kgm2 / (period_s_ * period_s_ * v_m_),
                            tau_scale_Nm_);
  const double y = -ep * t_m_ / v_m_;
  if (rm_ <= 0.0) {
    rm_ = std::max(std::pow(y - phi.dot(xm_), 2), config_.model_error_Nm * config_.model_error_Nm);
    return;
  }
  mm_ *= std::exp(-block_s / config_.information_time_s);
  mm_ += phi * phi.transpose() / rm_;
  // τL's σ is absolute: informed when pinned within a tenth of its cap.
  informed_m_ =
      Informed<2>(mm_, Eigen::Vector2d(config_.max_relative_sigma, cap_t),
                  Eigen::Vector2d(config_.freeze_above_relative_sigma.J_kgm2, 0.1 * cap_t));
  if (estimate_.state[kOnlineJ] == OnlineState::kImplausible) informed_m_[0] = false;
  const double nu = y - phi.dot(xm_);
  const Eigen::Matrix2d p_before = pm_;
  const double nis = KalmanRow<2>(xm_, pm_, phi, y, rm_, informed_m_);
  UpdateNoise<2>(rm_, estimate_.mechanical_rows, phi, nu * nu, p_before);
  rm_ = std::max(rm_, config_.model_error_Nm * config_.model_error_Nm);
  nis_m_ += kNisRate * (nis - nis_m_);
  if (nis_m_ > config_.change_nis) {
    // J first: a load step leaves the innovations as large, but reopening τL too would let
    // it absorb a J step (the two tell apart only as the acceleration varies).
    if (informed_m_[0]) pm_(0, 0) = cap_j2;
    if (informed_m_[1]) pm_(1, 1) = std::max(pm_(1, 1), 4.0 * pm_(1, 1));
    nis_m_ = 1.0;
  }
  ++estimate_.mechanical_rows;
}

void OnlineEstimator::Publish() noexcept {
  OnlineEstimate& e = estimate_;
  e.params = {start_.Rs_Ohm * xe_(1), start_.L_H * xe_(0), start_.ep_Nm_A * xe_(2),
              start_.J_kgm2 * xm_(0)};
  e.sigma = {start_.Rs_Ohm * std::sqrt(pe_(1, 1)), start_.L_H * std::sqrt(pe_(0, 0)),
             start_.ep_Nm_A * std::sqrt(pe_(2, 2)), start_.J_kgm2 * std::sqrt(pm_(0, 0))};
  e.tau_load_Nm = tau_scale_Nm_ * xm_(1);
  e.tau_load_sigma_Nm = tau_scale_Nm_ * std::sqrt(pm_(1, 1));
  if (!running_) return;

  const std::array<double, 4> ratio{xe_(1), xe_(0), xe_(2), xm_(0)};
  const std::array<double, 4> rel_sigma{
      std::sqrt(pe_(1, 1)) / xe_(1), std::sqrt(pe_(0, 0)) / xe_(0), std::sqrt(pe_(2, 2)) / xe_(2),
      std::sqrt(pm_(0, 0)) / xm_(0)};
  const std::array<bool, kOnlineParams> informed{informed_e_[1], informed_e_[0], informed_e_[2],
                                                 informed_m_[0], informed_m_[1]};
  // A request starts when σ / value exceeds the threshold and holds until it is below half
  // of it: the recent information decays over information_time_s, so a request that stopped
  // as soon as the data pinned the parameter would flicker.
  const auto hold = [](bool on, bool allowed, double rel, double want) {
    return allowed && (on ? rel > 0.5 * want : rel > want);
  };
  const bool rs_on = hold(request_.zero_torque_A > 0.0,
                          config_.excitation_enabled && config_.zero_torque_current_A > 0.0,
                          rel_sigma[kOnlineRs], config_.excite_rs_above_relative_sigma);
  const bool j_on =
      hold(request_.ip_dither_A > 0.0, config_.excitation_enabled && config_.ip_dither_A > 0.0,
           rel_sigma[kOnlineJ], config_.excite_j_above_relative_sigma);
  request_.zero_torque_A = rs_on ? config_.zero_torque_current_A : 0.0;
  request_.ip_dither_A = j_on ? config_.ip_dither_A : 0.0;
  request_.dither_frequency_rad_s = j_on ? config_.dither_frequency_rad_s : 0.0;

  e.plausible = true;
  for (std::size_t i = 0; i < kOnlineParams; ++i) {
    const bool out_of_range =
        i < 4 && !(ratio[i] >= config_.min_ratio && ratio[i] <= config_.max_ratio);
    if (out_of_range) {
      e.state[i] = OnlineState::kImplausible;
      if (e.plausible) e.implausible_param = static_cast<std::uint8_t>(i);
      e.plausible = false;
      continue;
    }
    const bool exciting = (i == kOnlineRs || i == kOnlineL) ? rs_on : i == kOnlineJ && j_on;
    e.state[i] = exciting      ? OnlineState::kExciting
                 : informed[i] ? OnlineState::kUpdating
                               : OnlineState::kFrozen;
  }
}

}  // namespace bldc::core
