#pragma once
/// The per-sample algorithm the drive hosts: identification stage, then the certainty-
/// equivalence GPI cascade. Pure: the caller supplies measurements and applies the voltages.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bldc/core/actuation_predictor.hpp"
#include "bldc/core/current_gpi.hpp"
#include "bldc/core/drive_state.hpp"
#include "bldc/core/electrical_identifier.hpp"
#include "bldc/core/excitation.hpp"
#include "bldc/core/identified_params.hpp"
#include "bldc/core/invalid.hpp"
#include "bldc/core/measurement.hpp"
#include "bldc/core/mechanical_identifier.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/online_estimator.hpp"
#include "bldc/core/output_error_fit.hpp"
#include "bldc/core/reference.hpp"
#include "bldc/core/speed_pll.hpp"
#include "bldc/core/velocity_gpi.hpp"

namespace bldc::core {

struct ControlCoreConfig {
  double period_s = 1e-4;  ///< nominal control period (used for the first sample of a stage)
  MotorLimits limits{};    ///< copied into the loops and the excitation by the constructor
  ExcitationConfig excitation{};
  ElectricalIdentifierConfig electrical{};
  MechanicalIdentifierConfig mechanical{};
  VelocityLoopConfig velocity{};
  CurrentLoopConfig current{};
  ReferenceConfig reference{};
  /// The held voltage acts over the coming period while θ advances by ω·Ts; the back-EMF is
  /// cancelled at θ + emf_advance_periods·ω·Ts (0.5: the period's mid-point; 0: the paper).
  double emf_advance_periods = 0.5;
  /// The power stage applies the voltage computed from a sample this many periods after it
  /// (0: at once, as lockstep; 1: the next period, as hardware). > 0: the current loop works
  /// on the state at that moment, h = delay·Ts later (ActuationPredictor): the current
  /// references at the predicted θ with Ip + h·dIp/dt, the back-EMF cancelled at the predicted
  /// speed ω + h·dω/dt (the velocity loop's model of dω/dt) and at θ + (delay +
  /// emf_advance_periods)·ω·Ts. 0 is the law without delay, bit for bit. In
  /// [0, ActuationPredictor::kMaxDelayPeriods].
  double actuation_delay_periods = 0.0;
  /// With a delay: the current loop also feeds back the currents predicted under the voltages
  /// still to act, instead of the measured ones. Off by default: on the paper's experiment the
  /// model's prediction (its θ quantised, its ω the PLL's) cost more tracking than the
  /// one-period-old currents did.
  bool predict_currents = false;
  /// The cascade's speed (both loops and the back-EMF cancellation) from the encoder's angle
  /// through a SpeedPll of this bandwidth [rad/s]; 0: the measured ω, as the paper. At most
  /// SpeedPll::kMaxBandwidthTimesPeriod / period_s. The identifiers always take the measured ω.
  double speed_pll_bandwidth_rad_s = 1000.0;
  /// Solve the electrical normal equations every this many identification samples (≥ 1).
  int solve_every = 1;
  PlausibilityBounds bounds{};
  /// The estimator whose estimate the cascade ends up on (identification.estimator): the
  /// algebraic one alone, or the output-error fit of the recorded window started from it.
  Estimator estimator = Estimator::kOutputError;
  OutputErrorConfig fit{};
  /// Identification samples recorded for the fit, at most (preallocated).
  int window_capacity = 20000;
  /// A refined estimate replaces the one in use gradually, linearly over this time [s].
  double refine_blend_s = 0.005;
  /// Re-identification in CONTROL (identification.online): the OnlineEstimator runs on every
  /// control sample, its excitation requests are injected, and the cascade follows its
  /// estimate, each parameter rate-limited to online_max_rate_per_s × its control-start value
  /// per second and held within the estimator's plausible range; an implausible estimate is
  /// not followed.
  bool online = false;
  OnlineEstimatorConfig online_estimator{};
  double online_max_rate_per_s = 2.0;
};

/// Valid (empty) when the whole configuration is, else the first bad field and why.
Invalid ValidateControlCoreConfig(const ControlCoreConfig& config);

/// Everything one step computed, for telemetry (filled in place; no allocation).
struct StepTelemetry {
  DriveState stage = DriveState::kIdle;  ///< the stage stepped: IDLE, IDENTIFY or CONTROL
  double stage_time_s = 0.0;             ///< time since the current stage's first sample
  Measurement measurement{};
  PhaseArray u_V{0.0, 0.0, 0.0};  ///< voltages to hold over the next period
  ReferenceSample reference{};    ///< ω* and derivatives (control)
  double ip_A = 0.0;              ///< DC-equivalent current Ip (control)
  double dip_dt_A_s = 0.0;
  PhaseArray i_ref_A{0.0, 0.0, 0.0};  ///< ik* = Ip·iS(θk), at the time the voltage acts
  /// The currents the current loop fed back: measured, or predicted at the time the voltage
  /// acts (predict_currents) (control)
  PhaseArray i_control_A{0.0, 0.0, 0.0};
  double tau_u_A = 0.0;  ///< Σ e(θk)·ik from the measurement
  double velocity_integral_rad = 0.0;
  PhaseArray current_integral_As{0.0, 0.0, 0.0};
  double excitation_gain = 0.0;      ///< fold-back gain of the excitation (identify)
  double omega_control_rad_s = 0.0;  ///< the speed the cascade fed back (control)
  std::uint8_t saturation_mask = 0;  ///< bit k: phase k voltage clamped; bit 3: Ip clamped
  IdentifiedParams estimate{};       ///< latest estimate (identify) or the one in use (control)
  OnlineEstimate online{};           ///< the on-line estimator's (control, when it runs)
};

/// Owns the identifiers, the excitation and the cascade. Stage changes are requested between
/// steps; the next Step() is the stage's first sample (its time origin). Single-threaded:
/// only the control thread calls it. Step() is noexcept and never allocates.
class ControlCore {
 public:
  /// config must have passed ValidateControlCoreConfig (checked again here: a bad config is a
  /// programming error at this point and aborts).
  explicit ControlCore(const ControlCoreConfig& config);

  /// IDLE: zero voltage from the next step on.
  void Stop() noexcept;
  /// IDENTIFY: resets both identifiers and the excitation, for an identification planned to
  /// last planned_s [s] (0: open-ended; the excitation's reversal needs a planned end).
  void StartIdentification(double planned_s = 0.0) noexcept;
  /// CONTROL with the latest identified estimate, if plausible; otherwise stays in the current
  /// stage and returns why.
  PlausibilityStatus StartControl() noexcept;
  /// CONTROL with given parameters (known motor, or a replayed estimate).
  PlausibilityStatus StartControlWith(const IdentifiedParams& params) noexcept;
  /// The field the last refused StartControl / StartControlWith named (kPlausibilityFields).
  std::string_view refused_field() const noexcept { return refused_field_; }
  /// In CONTROL: while `hold`, the cascade holds the rotor at standstill (ω* = 0, its
  /// derivatives 0) instead of following the reference; ApplyRefined and the next control start
  /// end the hold. The drive holds while a refinement of the estimate in use is on its way: the
  /// algebraic ep can be tens of percent off, and the back-EMF the current loop then fails to
  /// cancel grows with the speed (at the commutation edges it drives the currents past the
  /// trip); at standstill there is none.
  void HoldUntilRefined(bool hold) noexcept;
  /// In CONTROL: moves the cascade to `params` (already checked plausible) linearly over
  /// refine_blend_s from the next step on, with the loops' states kept (bumpless).
  void ApplyRefined(const IdentifiedParams& params) noexcept;
  /// In CONTROL: the cascade uses `params` (valid, ValidateMotorParams) at the next step, in
  /// place of the estimate in use, its blend and the on-line estimator's (which still runs).
  /// For a simulation's reference run, given the plant's true parameters before every step
  /// (sim::ScenarioConfig::control_on_truth); a drive has no truth to give and never calls it.
  void GiveParams(const MotorParams& params) noexcept {
    given_params_ = params;
    given_pending_ = true;
  }
  /// The samples of the last identification, as recorded for the fit (at most window_capacity).
  std::span<const WindowSample> window() const noexcept { return window_; }

  /// Folds the current limit back to factor·limits.current_limit_A (factor in (0, 1]; 1: the
  /// full limit), for the |Ip| clamp of the cascade from the next step on. The
  /// identification's excitation keeps the full limit.
  void SetCurrentLimitFactor(double factor) noexcept;
  /// The |Ip| clamp in use [A].
  double current_limit_A() const noexcept { return current_limit_A_; }

  /// Replaces the velocity reference; control time keeps running from the control start.
  void SetReference(const ReferenceConfig& reference) noexcept { config_.reference = reference; }

  /// One sample: returns the voltages to hold until the next sample.
  const PhaseArray& Step(const Measurement& m, StepTelemetry* telemetry = nullptr) noexcept;

  /// IDLE, IDENTIFY or CONTROL; never FAULT (faults are DriveStateMachine's).
  DriveState stage() const noexcept { return stage_; }
  /// Solves both identifiers with the data so far (identify) / the estimate in use (control).
  const IdentifiedParams& estimate() const noexcept { return estimate_; }
  /// The on-line estimator (running in CONTROL when config().online).
  const OnlineEstimator& online() const noexcept { return online_; }
  /// The parameters the cascade uses now (control).
  const MotorParams& params_in_use() const noexcept { return current_.params(); }
  const ControlCoreConfig& config() const noexcept { return config_; }

 private:
  void UpdateEstimate() noexcept;
  void StepSpeedPll(const Measurement& m) noexcept;
  void StepIdentify(const Measurement& m, double t, double dt, StepTelemetry* tel) noexcept;
  void StepControl(const Measurement& m, double t, double dt, StepTelemetry* tel) noexcept;
  void FollowOnline(double dt) noexcept;

  ControlCoreConfig config_;
  ElectricalIdentifier electrical_;
  MechanicalIdentifier mechanical_;
  IdentificationExcitation excitation_;
  VelocityGpi velocity_;
  CurrentGpi current_;
  SpeedPll speed_pll_;
  ActuationPredictor predictor_;   // the voltages commanded, not yet acting
  bool speed_pll_locked_ = false;  // false: the next sample locks it on afresh
  double pll_prev_t_s_ = 0.0;      // the PLL's previous sample
  DriveState stage_ = DriveState::kIdle;
  bool stage_started_ = false;
  double stage_origin_s_ = 0.0;
  double prev_t_s_ = 0.0;
  int identify_samples_ = 0;
  PhaseArray u_V_{0.0, 0.0, 0.0};
  double current_limit_A_ = 0.0;  // the |Ip| clamp: limits.current_limit_A, folded back
  IdentifiedParams estimate_{};
  std::string_view refused_field_;
  std::vector<WindowSample> window_;  // reserved to window_capacity: push_back never allocates
  bool hold_until_refined_ = false;   // ω* = 0 until the refined estimate is applied
  // A refined estimate being blended in: from → estimate_, over refine_blend_s.
  bool blending_ = false;
  bool blend_started_ = false;
  double blend_t0_s_ = 0.0;
  MotorParams blend_from_{};
  OnlineEstimator online_;
  MotorParams online_in_use_{};  // what the cascade follows the on-line estimate with
  MotorParams given_params_{};   // GiveParams: for the next control step
  bool given_pending_ = false;
};

}  // namespace bldc::core
