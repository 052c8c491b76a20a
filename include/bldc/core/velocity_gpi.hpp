#pragma once
/// Outer GPI velocity loop, equations (30)–(31), computing the DC-equivalent current Ip.

#include "bldc/core/gpi_gains.hpp"
#include "bldc/core/reference.hpp"

namespace bldc::core {

struct VelocityLoopConfig {
  double zeta = 1.0;
  double omega_n_rad_s = 100.0;
  double ip_limit_A = 10.0;  ///< |Ip| clamp; the integrator stops winding up against it
};

struct VelocityLoopOutput {
  double ip_A = 0.0;        ///< Ip, clamped
  double dip_dt_A_s = 0.0;  ///< dIp/dt for the feed-forward (35), from the model, not a difference
  /// dω/dt as the loop's model has it, −(ep/J)·τu + k0·∫eω (the integrator standing for −τL/J)
  /// [rad/s²]
  double domega_model_rad_s2 = 0.0;
  double error_rad_s = 0.0;   ///< eω = ω − ω*
  double integral_rad = 0.0;  ///< ∫eω (the GPI integrator state)
  bool saturated = false;
};

/// Ip = (J/(2·ep))·(dω*/dt − k1·eω − k0·∫eω)   (30), eω = ω − ω*.
/// Ip only needs the ratio ep/J, which is what the mechanical identifier (24) estimates.
/// dIp/dt is formed from the model instead of a numerical difference (which spikes at reference
/// steps): dω/dt ≈ −(ep/J)·τu − τL/J, with τL/J estimated by the integrator as −k0·∫eω, so
///   dIp/dt = (J/(2·ep))·(d²ω*/dt² − k1·(dω̂/dt − dω*/dt) − k0·eω).
/// Anti-windup: the integrator freezes while the clamp is active and eω would deepen it.
/// Single-threaded, noexcept, no allocation.
class VelocityGpi {
 public:
  explicit VelocityGpi(const VelocityLoopConfig& config = {}) noexcept;
  void Reset() noexcept;
  /// The identified ep/J [rad/(s²·A)]; must be > 0 (the caller checks plausibility).
  void SetEpOverJ(double ep_over_J) noexcept { ep_over_J_ = ep_over_J; }
  /// Replaces the |Ip| clamp [A] (a folded-back current limit), from the next step on.
  void SetIpLimit(double ip_limit_A) noexcept { config_.ip_limit_A = ip_limit_A; }
  /// One control period: reference, measured ω, measured τu = Σ e(θk)·ik [A], period dt_s.
  VelocityLoopOutput Step(const ReferenceSample& ref, double omega_rad_s, double tau_u_A,
                          double dt_s) noexcept;
  const GpiGains& gains() const noexcept { return gains_; }
  double integral_rad() const noexcept { return integral_rad_; }

 private:
  VelocityLoopConfig config_;
  GpiGains gains_;
  double ep_over_J_ = 1.0;
  double integral_rad_ = 0.0;
};

}  // namespace bldc::core
