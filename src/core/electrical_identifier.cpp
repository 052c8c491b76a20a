#include "bldc/core/electrical_identifier.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace bldc::core {

ElectricalIdentifier::ElectricalIdentifier(const ElectricalIdentifierConfig& config) noexcept
    : config_(config) {}

void ElectricalIdentifier::Reset() noexcept {
  phase_ = {};
  gram_.setZero();
  rhs_.setZero();
  t0_s_ = 0.0;
  t_prev_s_ = 0.0;
  samples_ = 0;
}

void ElectricalIdentifier::Update(double t_s, const PhaseArray& i_A, double omega_rad_s,
                                  const PhaseArray& e, const PhaseArray& u_held_V) noexcept {
  if (samples_ == 0) {
    // t = 0: every integral and every regressor is zero; only the previous values are kept.
    t0_s_ = t_s;
    for (std::size_t k = 0; k < 3; ++k) {
      phase_[k].prev_i = i_A[k];
      phase_[k].prev_we = omega_rad_s * e[k];
    }
    samples_ = 1;
    return;
  }
  const double t = t_s - t0_s_;
  const double t_prev = t_prev_s_;
  const double dt = t - t_prev;
  if (!(dt > 0.0)) return;
  const double half_dt = 0.5 * dt;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!config_.use_phase[k]) continue;
    PhaseSums& s = phase_[k];
    const double we = omega_rad_s * e[k];
    s.int_i += half_dt * (s.prev_i + i_A[k]);
    s.int_t_i += half_dt * (t_prev * s.prev_i + t * i_A[k]);
    s.int_t_we += half_dt * (t_prev * s.prev_we + t * we);
    s.int_t_u += u_held_V[k] * 0.5 * (t * t - t_prev * t_prev);  // exact for a held voltage
    const Eigen::Vector3d p(t * i_A[k] - s.int_i, s.int_t_i, -s.int_t_we);
    const double q = s.int_t_u;
    gram_.noalias() += half_dt * (s.prev_p * s.prev_p.transpose() + p * p.transpose());
    rhs_.noalias() += half_dt * (s.prev_p * s.prev_q + p * q);
    s.prev_p = p;
    s.prev_q = q;
    s.prev_i = i_A[k];
    s.prev_we = we;
  }
  t_prev_s_ = t;
  ++samples_;
}

ElectricalEstimate ElectricalIdentifier::Solve() const noexcept {
  ElectricalEstimate out;
  const Eigen::Vector3d diag = gram_.diagonal();
  if (!(diag.minCoeff() > 0.0) || !diag.allFinite()) return out;
  // Jacobi scaling: the regressors differ by orders of magnitude in size, so both the
  // condition number and the solve are taken on D·G·D with unit diagonal.
  const Eigen::Vector3d d = diag.cwiseSqrt().cwiseInverse();
  const Eigen::Matrix3d scaled = d.asDiagonal() * gram_ * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(scaled, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  out.gram_rcond = lambda(2) > 0.0 ? lambda(0) / lambda(2) : 0.0;
  const Eigen::Vector3d gamma = d.asDiagonal() * scaled.ldlt().solve(d.asDiagonal() * rhs_);
  out.L_H = gamma(0);
  out.Rs_Ohm = gamma(1);
  out.ep_Nm_A = gamma(2);
  out.conditioned = gamma.allFinite() && out.gram_rcond > config_.min_rcond;
  return out;
}

}  // namespace bldc::core
