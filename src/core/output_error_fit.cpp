#include "bldc/core/output_error_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace bldc::core {

Invalid ValidateOutputErrorConfig(const OutputErrorConfig& c) {
  if (c.max_iterations < 1) return Refuse("max_iterations", "must be >= 1, got ", c.max_iterations);
  if (c.weight_rounds < 1) return Refuse("weight_rounds", "must be >= 1, got ", c.weight_rounds);
  if (c.min_substeps < 1) return Refuse("min_substeps", "must be >= 1, got ", c.min_substeps);
  if (!std::isfinite(c.sensor.encoder_count_rad) || c.sensor.encoder_count_rad < 0.0) {
    return Refuse("sensor.encoder_count_rad", "must be finite and >= 0, got ",
                  c.sensor.encoder_count_rad);
  }
  return {};
}

std::string_view ToString(FitStatus s) noexcept {
  switch (s) {
    case FitStatus::kConverged:
      return "converged";
    case FitStatus::kIterationLimit:
      return "iteration_limit";
    case FitStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

namespace {

// The unknowns, in fit order: Rs, L, ep, J, τL, i1(0), i2(0), i3(0), ω(0), θ(0).
constexpr int kUnknowns = 10;
constexpr int kChannels = 5;  // i1, i2, i3, ω, θ
constexpr double kExactAngleSigma_rad = 1e-5;
using Vector = Eigen::Matrix<double, kUnknowns, 1>;
using Matrix = Eigen::Matrix<double, kUnknowns, kUnknowns>;

struct Unknowns {
  MotorParams p;
  WindowNuisance n;
};

Unknowns FromVector(const Vector& v) {
  return Unknowns{MotorParams{v[0], v[1], v[2], v[3]},
                  WindowNuisance{MotorState{{v[5], v[6], v[7]}, v[8], v[9]}, v[4]}};
}

Vector ToVector(const MotorParams& p, const WindowNuisance& n) {
  Vector v;
  v << p.Rs_Ohm, p.L_H, p.ep_Nm_A, p.J_kgm2, n.tau_load_Nm, n.x0.i_A[0], n.x0.i_A[1], n.x0.i_A[2],
      n.x0.omega_rad_s, n.x0.theta_rad;
  return v;
}

// The model's outputs at every sample, row k = [i1, i2, i3, ω, θ], simulated from x0 with the
// window's voltages held over each interval (RK4, at least min_substeps steps per interval and
// steps no longer than an eighth of the electrical time constant L/Rs).
void Simulate(std::span<const WindowSample> w, const Unknowns& x, int min_substeps,
              Eigen::MatrixXd& out) {
  const auto n = static_cast<Eigen::Index>(w.size());
  out.resize(n, kChannels);
  MotorStateVector s = ToVector(x.n.x0);
  auto put = [&](Eigen::Index k) {
    for (Eigen::Index c = 0; c < kChannels; ++c) out(k, c) = s[static_cast<std::size_t>(c)];
  };
  put(0);
  const double tau_e_s = x.p.L_H / x.p.Rs_Ohm;
  for (std::size_t k = 1; k < w.size(); ++k) {
    const double dt = w[k].t_s - w[k - 1].t_s;
    const int steps = std::clamp(static_cast<int>(std::ceil(8.0 * dt / tau_e_s)), min_substeps, 64);
    const double h = dt / steps;
    const PhaseArray& u = w[k].u_V;
    for (int j = 0; j < steps; ++j) {
      const MotorStateVector k1 = MotorDerivatives(x.p, s, u, x.n.tau_load_Nm);
      MotorStateVector tmp{};
      for (std::size_t c = 0; c < s.size(); ++c) tmp[c] = s[c] + 0.5 * h * k1[c];
      const MotorStateVector k2 = MotorDerivatives(x.p, tmp, u, x.n.tau_load_Nm);
      for (std::size_t c = 0; c < s.size(); ++c) tmp[c] = s[c] + 0.5 * h * k2[c];
      const MotorStateVector k3 = MotorDerivatives(x.p, tmp, u, x.n.tau_load_Nm);
      for (std::size_t c = 0; c < s.size(); ++c) tmp[c] = s[c] + h * k3[c];
      const MotorStateVector k4 = MotorDerivatives(x.p, tmp, u, x.n.tau_load_Nm);
      for (std::size_t c = 0; c < s.size(); ++c) {
        s[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
      }
    }
    put(static_cast<Eigen::Index>(k));
  }
}

// The measured outputs; the encoder's reading moved to the middle of its count.
Eigen::MatrixXd Measured(std::span<const WindowSample> w, const SensorKnowledge& sensor) {
  Eigen::MatrixXd y(static_cast<Eigen::Index>(w.size()), kChannels);
  for (std::size_t k = 0; k < w.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    y(r, 0) = w[k].i_A[0];
    y(r, 1) = w[k].i_A[1];
    y(r, 2) = w[k].i_A[2];
    y(r, 3) = w[k].omega_rad_s;
    y(r, 4) = w[k].theta_rad + 0.5 * sensor.encoder_count_rad;
  }
  // Unwrap: a step of more than π between samples is a wrap of the reading.
  double turns = 0.0;
  for (Eigen::Index r = 1; r < y.rows(); ++r) {
    const double raw_step = y(r, 4) + turns - y(r - 1, 4);
    turns -= 2.0 * std::numbers::pi * std::round(raw_step / (2.0 * std::numbers::pi));
    y(r, 4) += turns;
  }
  return y;
}

// A quantized angle is compared at its count edges: over an interval in which the reading
// changed, the true angle crossed an edge at a time the samples do not show, so the mean of
// the two readings (each at its count's middle) is the angle halfway along the interval, within
// the interval's span (or one count, when it spans more): residual ((y(k−1) + y(k)) − (ŷ(k−1) +
// ŷ(k)))/2, σ² = min(|ŷ(k) − ŷ(k−1)|, count)²/12. An interval without a change says only that
// no edge was crossed and is not used; nor is the first sample. Unlike a white noise of count/√12
// on every sample, this holds while the rotor moves less than a count per sample, when the
// quantization error is a slow staircase, correlated from sample to sample.
void ToEdgeObservable(Eigen::MatrixXd& m) {
  for (Eigen::Index k = m.rows() - 1; k >= 1; --k) m(k, 4) = 0.5 * (m(k - 1, 4) + m(k, 4));
  if (m.rows() > 0) m(0, 4) = 0.0;
}

// The smallest span an edge's σ is given, in counts: a model that barely moves over an interval
// in which the reading changed must not get an unbounded weight.
constexpr double kMinEdgeSpan_counts = 0.1;

double EdgeSigma(double span_rad, double count_rad) {
  return std::max(std::min(std::abs(span_rad), count_rad), kMinEdgeSpan_counts * count_rad) /
         std::sqrt(12.0);
}

// Weighted residuals and their Jacobian in scaled unknowns v = x / scale.
class Problem {
 public:
  Problem(std::span<const WindowSample> w, const OutputErrorConfig& c, const Vector& scale)
      : w_(w), c_(c), scale_(scale) {}

  // 1/σ per sample and channel (rows: samples).
  Eigen::MatrixXd inv_sigma;

  bool Residuals(const Vector& v, const Eigen::MatrixXd& y, Eigen::VectorXd& r) {
    const Vector x = v.cwiseProduct(scale_);
    if (!(x.head<4>().array() > 0.0).all()) return false;
    Simulate(w_, FromVector(x), c_.min_substeps, sim_);
    ++simulations;
    Eigen::MatrixXd e = y - sim_;
    if (c_.sensor.encoder_count_rad > 0.0) ToEdgeObservable(e);
    e = e.cwiseProduct(inv_sigma);
    r = Eigen::Map<const Eigen::VectorXd>(e.data(), e.size());
    return r.allFinite();
  }

  // Forward differences of the simulated outputs: J(:, j) = ∂r/∂v_j.
  bool Jacobian(const Vector& v, const Eigen::MatrixXd& y, const Eigen::VectorXd& r0,
                Eigen::MatrixXd& jac) {
    jac.resize(r0.size(), kUnknowns);
    Eigen::VectorXd r;
    for (int j = 0; j < kUnknowns; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(v[j]));
      Vector vj = v;
      vj[j] += h;
      if (!Residuals(vj, y, r)) return false;
      jac.col(j) = (r - r0) / h;
    }
    return jac.allFinite();
  }

  // Central differences of the model's outputs, unweighted, for the bound.
  bool Sensitivities(const Vector& v, Eigen::MatrixXd& sens) {
    const auto n = static_cast<Eigen::Index>(w_.size()) * kChannels;
    sens.resize(n, kUnknowns);
    Eigen::MatrixXd plus;
    for (int j = 0; j < kUnknowns; ++j) {
      const double h = 1e-5 * std::max(1.0, std::abs(v[j]));
      Vector a = v, b = v;
      a[j] += h;
      b[j] -= h;
      Simulate(w_, FromVector(a.cwiseProduct(scale_)), c_.min_substeps, plus);
      Simulate(w_, FromVector(b.cwiseProduct(scale_)), c_.min_substeps, sim_);
      Eigen::MatrixXd d = (plus - sim_) / (2.0 * h);
      if (c_.sensor.encoder_count_rad > 0.0) ToEdgeObservable(d);
      sens.col(j) = Eigen::Map<const Eigen::VectorXd>(d.data(), d.size());
    }
    return sens.allFinite();
  }

  const Vector& scale() const { return scale_; }
  int simulations = 0;

 private:
  std::span<const WindowSample> w_;
  const OutputErrorConfig& c_;
  Vector scale_;
  Eigen::MatrixXd sim_;
};

Vector ScaleFor(const MotorParams& p, std::span<const WindowSample> w) {
  double omega_max = 1.0;
  for (const WindowSample& s : w) omega_max = std::max(omega_max, std::abs(s.omega_rad_s));
  Vector scale;
  scale << p.Rs_Ohm, p.L_H, p.ep_Nm_A, p.J_kgm2, p.ep_Nm_A, 1.0, 1.0, 1.0, omega_max, 1.0;
  return scale;
}

// The smallest σ a channel is given, so that a noise-free window keeps finite weights: 1e-9
// of the channel's RMS value (the phases pooled), the angle's count/√12.
struct SigmaFloors {
  double i_A = 0.0;
  double omega_rad_s = 0.0;
  double theta_rad = 0.0;
};

SigmaFloors Floors(const Eigen::MatrixXd& y, const SensorKnowledge& sensor) {
  const auto n = static_cast<double>(y.rows());
  // An exact angle (no count given) is taken as good to 10 µrad (a 19-bit encoder): its
  // information is then finite and the normal equations stay well conditioned.
  return SigmaFloors{1e-9 * std::max(1e-3, std::sqrt(y.leftCols<3>().squaredNorm() / (3.0 * n))),
                     1e-9 * std::max(1e-3, std::sqrt(y.col(3).squaredNorm() / n)),
                     std::max(kExactAngleSigma_rad, sensor.encoder_count_rad / std::sqrt(12.0))};
}

// Per-channel RMS of the unweighted residual y − model (the phases pooled), floored.
ChannelSigma ChannelRms(const Eigen::MatrixXd& y, const Eigen::MatrixXd& model,
                        const SensorKnowledge& sensor) {
  const Eigen::MatrixXd d = y - model;
  const auto n = static_cast<double>(y.rows());
  const SigmaFloors f = Floors(y, sensor);
  const double i = std::max(std::sqrt(d.leftCols<3>().squaredNorm() / (3.0 * n)), f.i_A);
  return ChannelSigma{{i, i, i},
                      std::max(std::sqrt(d.col(3).squaredNorm() / n), f.omega_rad_s),
                      std::max(std::sqrt(d.col(4).squaredNorm() / n), f.theta_rad)};
}

// Diagonal of F⁻¹ for a Fisher information F, inverted after scaling it to a unit diagonal
// (the unknowns differ by orders of magnitude in their information); false when singular.
bool InverseDiagonal(const Matrix& info, Vector& diag) {
  if (!info.allFinite() || !(info.diagonal().array() > 0.0).all()) return false;
  const Vector d = info.diagonal().cwiseSqrt().cwiseInverse();
  const Matrix scaled = d.asDiagonal() * info * d.asDiagonal();
  const Eigen::LDLT<Matrix> ldlt(scaled);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  const Matrix inv = ldlt.solve(Matrix::Identity());
  diag = inv.diagonal().cwiseProduct(d.cwiseProduct(d));
  return diag.allFinite() && (diag.array() >= 0.0).all();
}

// The noise model of the weights: per sample k and channel c,
//   σ_c(k)² = a_c² + b_c²·R_c(k)²,   R_c(k)² = (1/(k+1)) Σ_{m≤k} ŷ_c(m)²,
// an absolute part (a sensor's noise floor) and a part relative to the causal running RMS of
// the signal (the paper's SNR noise), R from the model's simulation ŷ. a and b are fitted to
// the squared residuals (the three phases pooled, as one kind of sensor; weighted least
// squares, each square weighted by 1/σ⁴ of the previous pass), never negative: pure absolute
// noise gives b = 0, pure SNR noise a = 0. The angle keeps a constant σ: the RMS of an
// unwrapped angle means nothing. Every σ is floored as in ChannelRms.
struct VarianceFit {
  double a2 = 0.0;  // a²
  double b2 = 0.0;  // b²
};

VarianceFit FitVariance(const Eigen::VectorXd& d2, const Eigen::VectorXd& r2) {
  VarianceFit f;
  f.a2 = d2.mean();
  Eigen::VectorXd w = Eigen::VectorXd::Ones(d2.size());
  for (int pass = 0; pass < 3; ++pass) {
    // Normal equations of min Σ w (d² − a² − b² R²)².
    const double s0 = w.sum(), s1 = w.dot(r2), s2 = w.dot(r2.cwiseProduct(r2));
    const double t0 = w.dot(d2), t1 = w.dot(d2.cwiseProduct(r2));
    const double det = s0 * s2 - s1 * s1;
    double a2 = det > 0.0 ? (t0 * s2 - t1 * s1) / det : t0 / s0;
    double b2 = det > 0.0 ? (s0 * t1 - s1 * t0) / det : 0.0;
    if (a2 < 0.0) {  // relative only
      a2 = 0.0;
      b2 = s2 > 0.0 ? t1 / s2 : 0.0;
    }
    if (b2 < 0.0) {  // absolute only
      b2 = 0.0;
      a2 = t0 / s0;
    }
    f = VarianceFit{std::max(a2, 0.0), std::max(b2, 0.0)};
    const Eigen::ArrayXd var = f.a2 + f.b2 * r2.array();
    if (!(var > 0.0).all()) break;
    w = var.square().inverse().matrix();
  }
  return f;
}

// The angle's weights at its count edges (ToEdgeObservable) into column 4 of `inv`: σ from the
// model's span of each interval in which the reading changed, scaled up by the residuals'
// RMS in σ when that exceeds 1 (an encoder noisier than its quantization, or a model still far
// off); 0 elsewhere. Returns the RMS σ over the edges (0 without any).
double EdgeWeights(const Eigen::MatrixXd& y, const Eigen::MatrixXd& model, double count_rad,
                   Eigen::MatrixXd& inv) {
  const Eigen::Index n = y.rows();
  inv.col(4).setZero();
  double chi2 = 0.0, sum_var = 0.0;
  int edges = 0;
  for (Eigen::Index k = 1; k < n; ++k) {
    if (!(std::abs(y(k, 4) - y(k - 1, 4)) > 0.5 * count_rad)) continue;
    const double sd = EdgeSigma(model(k, 4) - model(k - 1, 4), count_rad);
    const double res = 0.5 * ((y(k - 1, 4) + y(k, 4)) - (model(k - 1, 4) + model(k, 4)));
    chi2 += (res / sd) * (res / sd);
    sum_var += sd * sd;
    inv(k, 4) = 1.0 / sd;
    ++edges;
  }
  if (edges == 0) return 0.0;
  const double scale = std::max(1.0, std::sqrt(chi2 / edges));
  inv.col(4) /= scale;
  return scale * std::sqrt(sum_var / edges);
}

// 1/σ per sample and channel from the residuals y − model (rows: samples), and each channel's
// RMS σ over the window (the phases pooled) in `summary`.
Eigen::MatrixXd NoiseWeights(const Eigen::MatrixXd& y, const Eigen::MatrixXd& model,
                             const SensorKnowledge& sensor, ChannelSigma& summary) {
  const Eigen::Index n = y.rows();
  const auto nn = static_cast<double>(n);
  const SigmaFloors floors = Floors(y, sensor);
  // Causal running mean square of the model's channels.
  Eigen::MatrixXd r2(n, 4);
  Eigen::Array4d acc = Eigen::Array4d::Zero();
  for (Eigen::Index k = 0; k < n; ++k) {
    acc += model.row(k).head<4>().array().transpose().square();
    r2.row(k) = (acc / static_cast<double>(k + 1)).transpose();
  }
  const Eigen::MatrixXd d = y - model;
  Eigen::VectorXd d2_i(3 * n), r2_i(3 * n);
  for (Eigen::Index c = 0; c < 3; ++c) {
    d2_i.segment(c * n, n) = d.col(c).array().square().matrix();
    r2_i.segment(c * n, n) = r2.col(c);
  }
  const VarianceFit vi = FitVariance(d2_i, r2_i);
  const VarianceFit vw = FitVariance(d.col(3).array().square().matrix(), r2.col(3));
  Eigen::MatrixXd inv(n, kChannels);
  double sum_i = 0.0, sum_w = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    for (Eigen::Index c = 0; c < 3; ++c) {
      const double sd = std::max(std::sqrt(vi.a2 + vi.b2 * r2(k, c)), floors.i_A);
      inv(k, c) = 1.0 / sd;
      sum_i += sd * sd;
    }
    const double sd_w = std::max(std::sqrt(vw.a2 + vw.b2 * r2(k, 3)), floors.omega_rad_s);
    inv(k, 3) = 1.0 / sd_w;
    sum_w += sd_w * sd_w;
  }
  double sd_t = std::max(std::sqrt(d.col(4).squaredNorm() / nn), floors.theta_rad);
  if (sensor.encoder_count_rad > 0.0) {
    sd_t = EdgeWeights(y, model, sensor.encoder_count_rad, inv);
  } else {
    inv.col(4).setConstant(1.0 / sd_t);
  }
  const double i_rms = std::sqrt(sum_i / (3.0 * nn));
  summary = ChannelSigma{{i_rms, i_rms, i_rms}, std::sqrt(sum_w / nn), sd_t};
  return inv;
}

// A start independent of the algebraic estimate: least squares of the integrated model
// equations over the window, all phases together (an equation-error fit; its L is biased low by
// the current noise in its regressor, which the output-error fit then removes):
//   ∫u dt = L·(i − i0) + Rs·∫i dt − ep·∫ω·e(θ) dt                          (each phase)
//   −ep·∫τu dt = J·(ω − ω0) + τL·t                                            (mechanical)
// with ω and θ the measured ones and i0, J·ω0 as free intercepts. Zeros when singular.
MotorParams IntegralStart(std::span<const WindowSample> w, const Eigen::MatrixXd& y) {
  const auto n = static_cast<Eigen::Index>(w.size());
  // Unknowns: L, Rs, ep, and L·i0 per phase.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3 * n, 6);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(3 * n);
  PhaseArray int_u{}, int_i{}, int_we{};
  Eigen::VectorXd int_tau = Eigen::VectorXd::Zero(n);
  double tau_acc = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    if (k > 0) {
      const double dt = w[ku].t_s - w[ku - 1].t_s;
      const PhaseArray e0 = BackEmfShapes(y(k - 1, 4));
      const PhaseArray e1 = BackEmfShapes(y(k, 4));
      for (std::size_t c = 0; c < 3; ++c) {
        const auto cc = static_cast<Eigen::Index>(c);
        int_u[c] += w[ku].u_V[c] * dt;
        int_i[c] += 0.5 * (y(k - 1, cc) + y(k, cc)) * dt;
        int_we[c] += 0.5 * (y(k - 1, 3) * e0[c] + y(k, 3) * e1[c]) * dt;
      }
      const double tau0 = TorqueCurrent(e0, {y(k - 1, 0), y(k - 1, 1), y(k - 1, 2)});
      const double tau1 = TorqueCurrent(e1, {y(k, 0), y(k, 1), y(k, 2)});
      tau_acc += 0.5 * (tau0 + tau1) * dt;
    }
    int_tau[k] = tau_acc;
    for (Eigen::Index c = 0; c < 3; ++c) {
      const Eigen::Index r = c * n + k;
      a(r, 0) = y(k, c);
      a(r, 1) = int_i[static_cast<std::size_t>(c)];
      a(r, 2) = -int_we[static_cast<std::size_t>(c)];
      a(r, 3 + c) = -1.0;
      b[r] = int_u[static_cast<std::size_t>(c)];
    }
  }
  const Eigen::VectorXd el = a.colPivHouseholderQr().solve(b);
  const double L = el[0], Rs = el[1], ep = std::abs(el[2]);
  // Mechanical: −ep·∫τu = J·ω + τL·t − J·ω0, unknowns J, τL, J·ω0.
  Eigen::MatrixXd m(n, 3);
  Eigen::VectorXd rhs(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    m(k, 0) = y(k, 3);
    m(k, 1) = w[static_cast<std::size_t>(k)].t_s - w[0].t_s;
    m(k, 2) = -1.0;
    rhs[k] = -ep * int_tau[k];
  }
  const Eigen::VectorXd me = m.colPivHouseholderQr().solve(rhs);
  MotorParams p{Rs, L, ep, std::abs(me[0])};
  if (!ValidateMotorParams(p).empty()) return MotorParams{0.0, 0.0, 0.0, 0.0};
  return p;
}

}  // namespace

OutputErrorResult FitOutputError(std::span<const WindowSample> window, const MotorParams& start,
                                 const OutputErrorConfig& config) {
  OutputErrorResult out;
  out.params = start;
  // The algebraic ep (and so J) can come out with the wrong sign when ω stays small over the
  // window; the fit starts from the magnitudes.
  if (window.size() < 20 || !ValidateOutputErrorConfig(config).empty()) return out;
  for (std::size_t k = 1; k < window.size(); ++k) {
    if (!(window[k].t_s > window[k - 1].t_s)) return out;
  }
  const Eigen::MatrixXd y = Measured(window, config.sensor);
  if (!y.allFinite()) return out;

  // Two candidate starts, the algebraic estimate (by magnitude) and the integral equation-error
  // fit: the fit starts from the one whose simulation is closer to the measurements, weighing
  // each channel by its RMS value.
  WindowNuisance n0;
  n0.x0 = MotorState{window[0].i_A, window[0].omega_rad_s, y(0, 4)};
  const MotorParams candidates[2] = {MotorParams{std::abs(start.Rs_Ohm), std::abs(start.L_H),
                                                 std::abs(start.ep_Nm_A), std::abs(start.J_kgm2)},
                                     IntegralStart(window, y)};
  const auto rows = static_cast<Eigen::Index>(window.size());
  Eigen::MatrixXd model;
  MotorParams from{0.0, 0.0, 0.0, 0.0};
  double best = std::numeric_limits<double>::infinity();
  ChannelSigma level = ChannelRms(y, Eigen::MatrixXd::Zero(rows, kChannels), config.sensor);
  level.theta_rad = std::max(level.theta_rad, 1.0);
  for (const MotorParams& c : candidates) {
    if (!ValidateMotorParams(c).empty()) continue;
    Simulate(window, Unknowns{c, n0}, config.min_substeps, model);
    const ChannelSigma miss = ChannelRms(y, model, config.sensor);
    const double score = miss.i_A[0] / level.i_A[0] + miss.omega_rad_s / level.omega_rad_s +
                         miss.theta_rad / level.theta_rad;
    if (std::isfinite(score) && score < best) {
      best = score;
      from = c;
    }
  }
  if (!std::isfinite(best)) return out;

  Problem pr(window, config, ScaleFor(from, window));
  Vector v = ToVector(from, n0).cwiseQuotient(pr.scale());
  Eigen::VectorXd r, r_try;
  Eigen::MatrixXd jac;
  Simulate(window, FromVector(v.cwiseProduct(pr.scale())), config.min_substeps, model);
  ChannelSigma sigma;
  pr.inv_sigma = NoiseWeights(y, model, config.sensor, sigma);

  int iterations = 0;
  bool converged = false;
  const int per_round = std::max(1, config.max_iterations / config.weight_rounds);
  for (int round = 0; round < config.weight_rounds; ++round) {
    if (!pr.Residuals(v, y, r)) return out;
    double cost = r.squaredNorm();
    double lambda = 1e-3;
    converged = false;
    const int budget =
        round + 1 == config.weight_rounds ? config.max_iterations - iterations : per_round;
    for (int it = 0; it < budget && !converged; ++it, ++iterations) {
      if (!pr.Jacobian(v, y, r, jac)) return out;
      const Matrix a = jac.transpose() * jac;
      const Vector g = jac.transpose() * r;
      bool accepted = false;
      for (int tries = 0; tries < 12 && !accepted; ++tries) {
        Matrix damped = a;
        damped.diagonal() += lambda * a.diagonal().cwiseMax(1e-12);
        const Vector step = damped.ldlt().solve(-g);
        if (!step.allFinite()) {
          lambda *= 10.0;
          continue;
        }
        const Vector v_try = v + step;
        if (pr.Residuals(v_try, y, r_try) && r_try.squaredNorm() < cost) {
          const double decrease = cost - r_try.squaredNorm();
          v = v_try;
          r = r_try;
          cost = r.squaredNorm();
          lambda = std::max(1e-12, lambda / 3.0);
          accepted = true;
          converged = decrease <= 1e-10 * cost || step.norm() <= 1e-10 * (1.0 + v.norm());
        } else {
          lambda *= 4.0;
        }
      }
      if (!accepted) converged = true;  // no step lowers the cost: a minimum to the round-off
    }
    Simulate(window, FromVector(v.cwiseProduct(pr.scale())), config.min_substeps, model);
    pr.inv_sigma = NoiseWeights(y, model, config.sensor, sigma);
  }

  // Covariance of the unknowns from the Fisher information at the fit, with the noise the
  // residuals show: (JᵀJ)⁻¹ in scaled unknowns.
  if (!pr.Residuals(v, y, r) || !pr.Jacobian(v, y, r, jac)) return out;
  Vector var;
  if (!InverseDiagonal(jac.transpose() * jac, var)) return out;
  const Vector x = v.cwiseProduct(pr.scale());
  const Vector sd = var.cwiseSqrt().cwiseProduct(pr.scale());

  const Unknowns fit = FromVector(x);
  out.status = converged ? FitStatus::kConverged : FitStatus::kIterationLimit;
  out.params = fit.p;
  out.nuisance = fit.n;
  out.sigma = MotorParams{sd[0], sd[1], sd[2], sd[3]};
  out.residual_rms = sigma;
  out.iterations = iterations;
  out.simulations = pr.simulations;
  return out;
}

MotorParams CramerRaoSigma(std::span<const WindowSample> window, const MotorParams& truth,
                           const WindowNuisance& nuisance, std::span<const ChannelSigma> sigma,
                           const OutputErrorConfig& config) {
  const MotorParams none{0.0, 0.0, 0.0, 0.0};
  if (window.size() < 2 || sigma.size() != window.size() || !ValidateMotorParams(truth).empty()) {
    return none;
  }
  Problem pr(window, config, ScaleFor(truth, window));
  const Vector v = ToVector(truth, nuisance).cwiseQuotient(pr.scale());
  Eigen::MatrixXd sens;
  if (!pr.Sensitivities(v, sens)) return none;
  // Rows of `sens` are column-major over (sample, channel): row = channel·N + sample.
  const auto n = static_cast<Eigen::Index>(window.size());
  const double count = config.sensor.encoder_count_rad;
  // The angle's variance per sample: an exact angle's, or at the count edges the true
  // trajectory crosses (ToEdgeObservable; 0 marks an interval without an edge).
  Eigen::VectorXd angle_var =
      Eigen::VectorXd::Constant(n, kExactAngleSigma_rad * kExactAngleSigma_rad);
  if (count > 0.0) {
    Eigen::MatrixXd truth_out;
    Simulate(window, Unknowns{truth, nuisance}, config.min_substeps, truth_out);
    angle_var[0] = 0.0;
    for (Eigen::Index k = 1; k < n; ++k) {
      const bool crossed =
          std::floor(truth_out(k, 4) / count) != std::floor(truth_out(k - 1, 4) / count);
      const double sd = EdgeSigma(truth_out(k, 4) - truth_out(k - 1, 4), count);
      angle_var[k] = crossed ? sd * sd : 0.0;
    }
  }
  Eigen::VectorXd w(n * kChannels);
  for (Eigen::Index k = 0; k < n; ++k) {
    const ChannelSigma& s = sigma[static_cast<std::size_t>(k)];
    const double vt = angle_var[k] > 0.0 ? s.theta_rad * s.theta_rad + angle_var[k] : 0.0;
    for (Eigen::Index c = 0; c < 3; ++c) {
      const double si = s.i_A[static_cast<std::size_t>(c)];
      w[c * n + k] = si > 0.0 ? 1.0 / (si * si) : 0.0;
    }
    w[3 * n + k] = s.omega_rad_s > 0.0 ? 1.0 / (s.omega_rad_s * s.omega_rad_s) : 0.0;
    w[4 * n + k] = vt > 0.0 ? 1.0 / vt : 0.0;
  }
  Vector var;
  if (!InverseDiagonal(sens.transpose() * w.asDiagonal() * sens, var)) return none;
  const Vector sd = var.cwiseSqrt().cwiseProduct(pr.scale());
  return MotorParams{sd[0], sd[1], sd[2], sd[3]};
}

}  // namespace bldc::core
