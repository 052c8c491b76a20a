#pragma once
/// On-line re-identification in CONTROL: keeps Rs, L, ep, J and the load torque τL current while
/// the cascade runs, each with its standard deviation, and says which it is updating.
///
/// Electrical part, per phase k over a block of N periods (intervals n = 1..N), from (1)–(3)
/// integrated over each period with the voltage held (ZOH) and the back-EMF written through the
/// antiderivative E of e (∫ω·e(θ)dt = ΔE(θ), so the noisy measured ω is never used):
///   Σ wn·Ts·uk,n = L·Σ wn·Δik,n + Rs·Σ wn·Ts·īk,n − ep·Σ wn·ΔEk,n,
/// with a weight wn vanishing at both ends, so that Σ wn·Δik,n = Σ (wn − wn+1)·ik,n holds no
/// single noisy current sample. Mechanical part, (4)–(5) over a block of M periods from the
/// encoder's angle alone (no ω): with vm vanishing at both ends,
///   J·Σ (Δ²v)m·θm / Ts² = −ep·Σ vm·τu,m − τL·Σ vm,   τu = Σk e(θk)·ik   (19),
/// so constant and linear parts of θ drop out exactly. Each block gives one row per phase
/// (electrical) or one row (mechanical) of a linear regression in the parameters relative to
/// their start values. The regression is a Kalman filter with a random-walk parameter model
/// (drift per √s per parameter), its measurement noise estimated from its own innovations.
///
/// Freezing: a parameter updates only while the data of the last information_time_s alone would
/// pin it (their Fisher information's marginal σ below freeze_above_relative_sigma); otherwise
/// its gain is zero (a Schmidt "consider" parameter: held, its uncertainty still counted in the
/// others). So J freezes at constant speed (τL then absorbs Ip), and Rs freezes while the current
/// is too small to tell it from ep·ω. A run of large innovations (a step) reopens the
/// covariance. An excitation is requested for a frozen parameter whose σ exceeds
/// its excitation threshold: a zero-torque current for Rs and L, a dither on Ip for J.
///
/// Single-threaded (the control thread); Update is noexcept, O(1) per sample and never
/// allocates (Eigen fixed-size). Once per block it runs a 3×3 and a 2×2 filter update.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>

#include "bldc/core/invalid.hpp"
#include "bldc/core/measurement.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::core {

/// The antiderivative E(θ) = ∫ e(θ) dθ of the trapezoid (periodic: e has zero mean), so that
/// ∫ ω·e(θ) dt = E(θ(t1)) − E(θ(t0)).
double BackEmfShapeIntegral(double theta_rad) noexcept;

/// A current pattern that makes no torque, (1,1,1) less its projection on e(θk), scaled to a
/// largest |component| of 1: Σk e(θk)·zk = 0, and zk keeps its sign where e(θk) changes its
/// own, so that Rs·ik is told apart from ep·ω·e(θk). The zero-torque excitation is a·z.
PhaseArray ZeroTorqueShapes(double theta_rad) noexcept;

/// What the estimator does with one parameter.
enum class OnlineState : std::uint8_t {
  kOff = 0,         ///< not running (disabled, or not in CONTROL)
  kFrozen = 1,      ///< held: the recent data do not carry information about it
  kUpdating = 2,    ///< updated from the data as they come
  kExciting = 3,    ///< updated, with an injected signal asked for it
  kImplausible = 4  ///< its estimate left [min_ratio, max_ratio] × the start value: held
};

std::string_view ToString(OnlineState s) noexcept;

/// The parameters in the estimator's order (OnlineEstimate::state and the telemetry).
enum OnlineParam : std::uint8_t { kOnlineRs = 0, kOnlineL, kOnlineEp, kOnlineJ, kOnlineTauLoad };
inline constexpr std::size_t kOnlineParams = 5;

struct OnlineEstimatorConfig {
  double electrical_window_s = 0.005;  ///< electrical block length [s]
  /// The encoder's count [rad] (0: an exact angle): a count reads the angle's floor, so the
  /// angle the model uses is the count's middle (a lag of half a count in e(θ) would otherwise
  /// show as a resistance).
  double encoder_count_rad = 0.0;
  /// No row is trusted to better than this [V]: what the model cannot account for (the
  /// encoder's resolution in e(θ), the ZOH's quadrature). It keeps a parameter frozen when
  /// its regressor is too small to be told from that, however quiet the sensors.
  double model_error_V = 0.05;
  /// The same for the mechanical rows [N·m] (friction, cogging).
  double model_error_Nm = 2e-4;
  double mechanical_window_s = 0.01;  ///< mechanical block length [s]
  /// Random-walk drift of each parameter relative to its start value [1/√s]: the Kalman
  /// model's process noise, so how fast the estimate may follow a change (Rs: +30 % in 1 s).
  MotorParams drift_per_sqrt_s{0.02, 0.002, 0.01, 0.02};
  double tau_load_drift_Nm_per_sqrt_s = 0.02;
  /// Rs also has a rate of change in the filter (a winding heats at a rate that itself changes
  /// slowly), so that a ramp is followed without lag: the rate's random walk [1/(s·√s)],
  /// relative to Rs at the start, and the largest σ of the rate [1/s]. 0: no rate.
  double Rs_rate_drift_per_s_sqrt_s = 0.3;
  double max_Rs_rate_sigma_per_s = 1.0;  ///< the same for τL [N·m/√s]
  /// σ / value of a start estimate that comes without σ (the algebraic one).
  double prior_relative_sigma = 0.05;
  /// The recent information that decides freezing decays with this time constant [s].
  double information_time_s = 0.1;
  /// A parameter is frozen while the recent data alone would leave it a σ / value above this:
  /// tighter for the electrical ones, whose rows carry a model error (encoder resolution) that
  /// a weakly informed Rs would otherwise take up.
  MotorParams freeze_above_relative_sigma{0.02, 0.02, 0.02, 0.2};
  /// σ / value never grows beyond this (the random walk stops), so that a frozen parameter's
  /// gain stays bounded when information returns.
  double max_relative_sigma = 0.3;
  /// τL's σ never grows beyond this [N·m].
  double max_tau_load_sigma_Nm = 0.5;
  /// An excitation is asked for a frozen parameter whose σ / value exceeds this.
  double excite_rs_above_relative_sigma = 0.01;
  /// The same for J. A J change at constant speed is invisible and harmless (the loop needs J
  /// only to accelerate), so J is re-checked only when its random walk has grown its σ this far:
  /// a burst of dither every few seconds of constant speed.
  double excite_j_above_relative_sigma = 0.05;
  bool excitation_enabled = true;
  double zero_torque_current_A = 1.5;       ///< amplitude of the zero-torque current (Rs, L)
  double ip_dither_A = 0.1;                 ///< amplitude of the dither on Ip (J)
  double dither_frequency_rad_s = 251.327;  ///< 40 Hz
  /// A plausible estimate stays within [min_ratio, max_ratio] × its start value.
  double min_ratio = 0.55;
  double max_ratio = 1.8;
  /// The mean normalized innovation² of the last rows above which the covariance of the
  /// informed parameters is reopened (a step).
  double change_nis = 4.0;
};

/// Valid (empty), or the first bad field and why.
Invalid ValidateOnlineEstimatorConfig(const OnlineEstimatorConfig& config);

/// The injected signal the estimator asks for (zero: none). The control law adds it within its
/// current and voltage limits.
struct ExcitationRequest {
  double zero_torque_A = 0.0;  ///< a current orthogonal to e(θ): no torque (Rs, L)
  double ip_dither_A = 0.0;    ///< Ip += a·sin(ωd·t) (J)
  double dither_frequency_rad_s = 0.0;
};

/// The estimate with its σ and state (trivially copyable: it travels in the telemetry).
struct OnlineEstimate {
  MotorParams params{0.0, 0.0, 0.0, 0.0};
  MotorParams sigma{0.0, 0.0, 0.0, 0.0};
  double tau_load_Nm = 0.0;
  double tau_load_sigma_Nm = 0.0;
  std::array<OnlineState, kOnlineParams> state{};
  std::int64_t electrical_rows = 0;  ///< rows used since the start
  std::int64_t mechanical_rows = 0;
  /// Every parameter within [min_ratio, max_ratio] of its start value.
  bool plausible = true;
  /// The first parameter out of range (kOnlineRs..kOnlineJ) when not plausible.
  std::uint8_t implausible_param = 0;
};

class OnlineEstimator {
 public:
  /// config must be valid (ValidateOnlineEstimatorConfig; aborts otherwise); period_s is the
  /// nominal control period.
  OnlineEstimator(const OnlineEstimatorConfig& config, double period_s);

  /// Starts from `start` (the estimate control runs on) with σ `sigma` (0: prior_relative_sigma)
  /// and τL = 0 (uncertain). The start values are the plausibility range's reference.
  void Start(const MotorParams& start, const MotorParams& sigma) noexcept;
  /// Moves the estimate to a better one from elsewhere (the output-error fit), keeping the
  /// plausibility reference; σ 0: prior_relative_sigma.
  void Rebase(const MotorParams& params, const MotorParams& sigma) noexcept;
  /// Not running: every state kOff, no request.
  void Stop() noexcept;

  /// One sample: the measurement, the voltages held over the period that ends at it, τu at it.
  /// A gap in the samples (not one period) restarts the blocks. noexcept, no allocation.
  void Update(const Measurement& m, const PhaseArray& u_held_V, double tau_u_A) noexcept;

  bool running() const noexcept { return running_; }
  const OnlineEstimate& estimate() const noexcept { return estimate_; }
  const ExcitationRequest& request() const noexcept { return request_; }
  const MotorParams& start() const noexcept { return start_; }
  const OnlineEstimatorConfig& config() const noexcept { return config_; }

 private:
  void RestartBlocks(const Measurement& m) noexcept;
  void CloseElectricalBlock() noexcept;
  void CloseMechanicalBlock() noexcept;
  void Publish() noexcept;

  OnlineEstimatorConfig config_;
  double period_s_;
  int n_e_;  // periods per electrical block
  int n_m_;  // periods per mechanical block
  bool running_ = false;
  MotorParams start_{};
  double tau_scale_Nm_ = 1.0;  // τL's unit in the mechanical state

  // Electrical filter: x = [L, Rs, ep] / start, then dRs/dt / Rs0 [1/s].
  Eigen::Vector4d xe_ = Eigen::Vector4d(1.0, 1.0, 1.0, 0.0);
  Eigen::Matrix4d pe_ = Eigen::Matrix4d::Zero();
  Eigen::Matrix3d me_ = Eigen::Matrix3d::Zero();  // recent information
  std::array<bool, 3> informed_e_{false, false, false};
  double re_ = 0.0;  // row noise variance (0: not yet known)
  double nis_e_ = 1.0;
  // Mechanical filter: x = [J / J0, τL / tau_scale].
  Eigen::Vector2d xm_ = Eigen::Vector2d(1.0, 0.0);
  Eigen::Matrix2d pm_ = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d mm_ = Eigen::Matrix2d::Zero();
  std::array<bool, 2> informed_m_{false, false};
  double rm_ = 0.0;
  double nis_m_ = 1.0;

  // Block accumulators.
  bool have_prev_ = false;
  double prev_t_s_ = 0.0;
  int k_e_ = 0;  // intervals into the electrical block
  int k_m_ = 0;  // samples into the mechanical block
  PhaseArray prev_i_A_{};
  PhaseArray prev_E_{};
  PhaseArray y_e_{}, d_e_{}, b_e_{}, c_e_{};
  double s_e_ = 0.0;
  double theta0_rad_ = 0.0;
  double y_theta_ = 0.0;
  double theta_offset_rad_ = 0.0;  // half a count
  double t_m_ = 0.0;               // Σ v·τu
  double v_m_ = 0.0;               // Σ v

  OnlineEstimate estimate_{};
  ExcitationRequest request_{};
};

}  // namespace bldc::core
