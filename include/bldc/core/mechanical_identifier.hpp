#pragma once
/// Algebraic on-line identifier of the mechanical parameter ep/J, equations (19)–(24).

namespace bldc::core {

struct MechanicalIdentifierConfig {
  /// The estimate is flagged conditioned only after this much data [s] (the ratio (24) is
  /// 0/0 at t = 0 and dominated by the first samples just after).
  double min_time_s = 5e-3;
};

struct MechanicalEstimate {
  double ep_over_J = 0.0;    ///< (ep/J)^ of (24) [N·m/(A·kg·m²)] = [rad/(s²·A)]
  double denominator = 0.0;  ///< ∫D² of (24), the excitation energy of the regressor
  bool conditioned = false;  ///< enough time, ∫D² > 0 and a finite ratio
};

/// With τu = Σk e(θk)·ik, (4) reads dω/dt = −(ep/J)·τu − τL/J (19). One differentiation removes
/// the constant load (20); multiplying by t² and integrating twice by parts gives (21)–(23):
///   N(t) = −2·∫∫ω + 4·∫t·ω − t²·ω,   D(t) = ∫t²·τu − 2·∫∫t·τu,   N = (ep/J)·D,
/// (NOTES.md: the extracted text lost the minus sign in D), and the least-squares ratio (24):
///   (ep/J)^ = ∫₀ᵗ N·D / ∫₀ᵗ D².
/// ∫∫ is the iterated integral. Running trapezoidal sums, O(1) work, no allocation.
class MechanicalIdentifier {
 public:
  explicit MechanicalIdentifier(const MechanicalIdentifierConfig& config = {}) noexcept;

  void Reset() noexcept;

  /// Adds one sample: absolute time t_abs_s (the first call after Reset() is the origin),
  /// measured ω and τu = Σ e(θk)·ik [A]. Samples not after the previous one are ignored.
  void Update(double t_abs_s, double omega_rad_s, double tau_u_A) noexcept;

  MechanicalEstimate Solve() const noexcept;

 private:
  MechanicalIdentifierConfig config_;
  double t0_s_ = 0.0, t_prev_s_ = 0.0;
  int samples_ = 0;
  double prev_w_ = 0.0, prev_tau_ = 0.0;
  double int_w_ = 0.0, int2_w_ = 0.0, int_t_w_ = 0.0;             // ∫ω, ∫∫ω, ∫t·ω
  double int_t2_tau_ = 0.0, int_t_tau_ = 0.0, int2_t_tau_ = 0.0;  // ∫t²τu, ∫tτu, ∫∫tτu
  double prev_n_ = 0.0, prev_d_ = 0.0;
  double sum_nd_ = 0.0, sum_dd_ = 0.0;  // ∫N·D, ∫D²
};

}  // namespace bldc::core
