#pragma once
/// The drive's state machine around ControlCore: IDLE → IDENTIFY → CONTROL, FAULT from any state
/// (latched, cleared by command), fault detection on every sample, commands, and the timed
/// sequence (identify for a while, then control for a while). Pure: the real-time loop hands it
/// what the driver read and applies what it returns.

#include <cstdint>
#include <optional>

#include "bldc/core/control_core.hpp"
#include "bldc/core/drive_state.hpp"
#include "bldc/core/fault.hpp"
#include "bldc/core/refiner.hpp"
#include "bldc/core/winding_temperature.hpp"

namespace bldc::core {

/// Numbering of the LCM wire (bldc_lcm::drive_command_t.command; static_assert in
/// src/server/lcm_contract.cpp). ARM and DISARM are the command gate's (DISARM arrives as kStop).
enum class CommandType : std::uint8_t {
  kNone = 0,
  kStartIdentification = 1,
  kStartControl = 2,
  kSetReference = 3,
  kStop = 4,
  kClearFault = 5,
};

/// A command already validated for ranges by the receiving side.
struct DriveCommand {
  CommandType type = CommandType::kNone;
  std::int64_t seq = -1;
  double identification_s = 0.0;  ///< kStartIdentification: > 0 → start control after this
  double control_s = 0.0;         ///< kStartIdentification/kStartControl: > 0 → stop after this
  bool has_reference = false;     ///< kSetReference/kStartControl: use `reference`
  ReferenceConfig reference{};
};

enum class CommandResult : std::uint8_t {
  kNone = 0,  ///< no command this cycle
  kApplied = 1,
  kRefusedInFault = 2,      ///< only kClearFault and kStop act in FAULT
  kRefusedImplausible = 3,  ///< kStartControl without a plausible estimate
};

/// What the driver said this cycle.
enum class SampleStatus : std::uint8_t {
  kFresh = 0,    ///< a new sample in `measurement`
  kNoNew = 1,    ///< nothing newer (polled link): counts as a missed sample
  kTimeout = 2,  ///< deadline passed: counts as a missed sample
  kLinkLost = 3,
  kProtocolError = 4,
  kPeerFault = 5,
  kBusOff = 6,
  kE2eFailure = 7,
  /// Nothing newer, but the power stage absorbs host stalls and may be holding its time: the
  /// silence counts toward max_missed_samples, its verdict waits for the next fresh sample
  /// (CycleInput::after_absorbed_stall).
  kHeld = 8,
};

struct CycleInput {
  SampleStatus status = SampleStatus::kNoNew;
  Measurement measurement{};
  std::uint32_t peer_status = 0;  ///< the peer's status bits (the value of a kPeerFault)
  std::int64_t missed_slots = 0;  ///< real time: control periods skipped before this cycle
  /// The power stage reports its bridge open over the period ending at this sample. In
  /// IDENTIFY, once the bridge was seen closed, that breaks the algebraic identifier's model
  /// (the currents were forced to zero): the identification restarts.
  bool bridge_open = false;
  /// The power stage says it held its time over the silence before this (fresh) sample: a
  /// host stall it absorbed, so the periods missed meanwhile are no feedback timeout.
  bool after_absorbed_stall = false;
};

struct CycleOutput {
  PhaseArray u_V{0.0, 0.0, 0.0};  ///< voltages to hold over the next period
  bool power_enabled = false;     ///< the power stage should be on
  DriveState state = DriveState::kIdle;
  bool state_changed = false;
  bool stepped = false;        ///< ControlCore ran on a fresh sample this cycle
  bool sequence_done = false;  ///< a timed control stage ended this cycle (now IDLE)
  CommandResult command_result = CommandResult::kNone;
  /// Of the last control start; kOk also for a timed start that awaits the refined estimate
  /// (DriveStateMachineConfig::refine_after_s), whose refusal is then a fault.
  PlausibilityStatus plausibility = PlausibilityStatus::kOk;
  /// The refined estimate arrived this cycle: applied (bumplessly) when refine_status is kOk,
  /// otherwise refused and the algebraic one stays in use.
  bool refined = false;
  PlausibilityStatus refine_status = PlausibilityStatus::kOk;
};

struct DriveStateMachineConfig {
  ControlCoreConfig core{};
  /// FAULT after more than this many consecutive periods without a fresh sample.
  int max_missed_samples = 20;
  /// FAULT when a measured |ik| exceeds this [A]; 0 disables (the paper's 70 V input needs it).
  double over_current_trip_A = 15.0;
  /// FAULT when the measured |ω| exceeds this [rad/s]; 0 disables.
  double over_speed_trip_rad_s = 1000.0;
  /// FAULT when this many consecutive fresh samples are bit-identical (currents, θ, ω) while
  /// IDENTIFY or CONTROL drives more than stuck_min_voltage_V (the voltage the power stage
  /// reports it applied over each sample's period, else the last command); 0 disables.
  int stuck_samples = 10;
  double stuck_min_voltage_V = 1.0;
  /// FAULT when more than max_late_cycles_per_block cycles of a block of overrun_block_cycles
  /// woke one period or more late (real time: the loop cannot keep its period); 0 disables. A
  /// late cycle counts once however many periods it missed: a single stall is what the power
  /// stage's set-point lifetime and watchdog handle, a sustained overload is this.
  int max_late_cycles_per_block = 50;
  /// An identification interrupted by an open bridge (a coasted late set-point) restarts from
  /// that sample with its full duration, at most this many times; then
  /// identification_interrupted. The algebraic method needs no initial conditions, so a
  /// restart anywhere is as good as the first start.
  int max_identification_restarts = 3;
  int overrun_block_cycles = 1000;
  /// With core.estimator = kOutputError, after a timed identification: control starts on the
  /// algebraic estimate holding the rotor at standstill (ControlCore::HoldUntilRefined) and
  /// follows the reference once the refined estimate is applied; an algebraic estimate that
  /// fails the plausibility check is not used at all: control waits for the refined one with
  /// the bridge open (the rotor coasts), then starts on it, or faults if it is refused too.
  /// The refined estimate is taken at this control time at the earliest (in lockstep and in
  /// process exactly then, so that runs repeat bit for bit; in real time at the first cycle
  /// after it at which the fit is ready) [s].
  double refine_after_s = 0.04;
  /// Set: control on these parameters (a motor known from its datasheet or an earlier
  /// identification) instead of the identified estimate, from the first control sample; the
  /// identification still runs as configured, and no refinement follows. The reference run a
  /// benchmark compares an estimator's run with.
  std::optional<MotorParams> control_params;
  /// The winding's temperature from the estimate of Rs in use, its current-limit fold-back and
  /// over-temperature trip (all off by default).
  WindingTemperatureConfig temperature{};
};

/// Valid (empty), or the first bad field and why.
Invalid ValidateDriveStateMachineConfig(const DriveStateMachineConfig& config);

/// Single-threaded (the control thread). Cycle() is noexcept and never allocates.
class DriveStateMachine {
 public:
  /// config must be valid (ValidateDriveStateMachineConfig); an invalid one aborts. `refiner`
  /// (outliving the state machine) runs the output-error fit when core.estimator asks for it;
  /// nullptr: the algebraic estimate stays in use.
  explicit DriveStateMachine(const DriveStateMachineConfig& config, Refiner* refiner = nullptr);

  /// One control period: fault checks on the input, the command (nullptr: none), timed
  /// transitions, then ControlCore on a fresh sample. `telemetry` (optional) is filled when
  /// ControlCore steps.
  CycleOutput Cycle(const CycleInput& input, const DriveCommand* command,
                    StepTelemetry* telemetry) noexcept;

  DriveState state() const noexcept { return state_; }
  /// Restarts of the current (or last) identification after an open bridge.
  int identification_restarts() const noexcept { return identification_restarts_; }
  const Fault& fault() const noexcept { return fault_; }
  const ControlCore& core() const noexcept { return core_; }
  std::int64_t cycles() const noexcept { return cycle_; }
  std::int64_t last_applied_command_seq() const noexcept { return last_applied_seq_; }
  int missed_samples() const noexcept { return missed_; }
  /// The winding's temperature from the estimate of Rs in use.
  const WindingTemperatureEstimate& winding_temperature() const noexcept {
    return temperature_.estimate();
  }
  /// A new estimate of the winding's resistance with its σ [Ω]: the temperature, the fold-back
  /// and the over-temperature check act on it from the next cycle. Cycle() feeds it the on-line
  /// estimator's Rs in CONTROL while that updates (ControlCoreConfig::online).
  void UpdateWindingResistance(double Rs_Ohm, double sigma_Ohm) noexcept {
    temperature_.Update(Rs_Ohm, sigma_Ohm);
  }
  /// The cascade controls on `params` (valid) at the next control step, in place of every
  /// estimate (ControlCore::GiveParams): a simulation's reference run, given the plant's truth
  /// before every cycle. Not for a drive, which has no truth to give.
  void GiveControlParams(const MotorParams& params) noexcept { core_.GiveParams(params); }

 private:
  void Trip(FaultCode code, double value) noexcept;
  void SetState(DriveState s) noexcept;
  CommandResult Apply(const DriveCommand& cmd, CycleOutput& out) noexcept;
  bool StartControl(CycleOutput& out) noexcept;
  bool AwaitRefined() noexcept;
  void TakeRefined(CycleOutput& out) noexcept;
  void CheckSample(const CycleInput& in) noexcept;
  void CheckStuck(const Measurement& m) noexcept;
  void CheckOverruns(std::int64_t missed_slots) noexcept;
  void RestartIdentification() noexcept;
  void FeedTemperature(bool reference) noexcept;
  void FeedOnlineTemperature() noexcept;
  void CheckTemperature() noexcept;

  DriveStateMachineConfig config_;
  ControlCore core_;
  DriveState state_ = DriveState::kIdle;
  bool changed_ = false;
  Fault fault_{};
  std::int64_t cycle_ = 0;
  int missed_ = 0;
  std::int64_t identify_target_ = 0;       // samples; 0 = manual
  double planned_identification_s_ = 0.0;  // as commanded; 0: manual, open-ended
  std::int64_t control_target_ = 0;
  std::int64_t control_after_identify_ = 0;
  std::int64_t stage_count_ = 0;         // samples stepped in the current stage
  bool identify_bridge_closed_ = false;  // this identification has seen the bridge closed
  int identification_restarts_ = 0;      // of the current identification
  std::int64_t last_applied_seq_ = -1;
  PhaseArray u_V_{0.0, 0.0, 0.0};
  Measurement last_fresh_{};  // the previous fresh sample (stuck detection)
  bool have_last_fresh_ = false;
  int stuck_count_ = 0;
  std::int64_t block_cycles_ = 0;  // overrun block
  std::int64_t block_late_ = 0;
  Refiner* refiner_ = nullptr;
  bool refine_pending_ = false;  // a window was submitted; its estimate not taken yet
  // CONTROL with the bridge open: the algebraic estimate was refused, the refined one decides.
  bool awaiting_refined_ = false;
  std::int64_t refine_after_samples_ = 0;
  WindingTemperature temperature_;
  // Rs0 is the first identification's estimate: its refinement, when one follows, replaces it.
  bool first_identification_ = true;
  bool refine_sets_reference_ = false;
};

}  // namespace bldc::core
