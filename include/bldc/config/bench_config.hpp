#pragma once
/// The bench configuration: one TOML file per motor / bench, shared by bldc-drive, bldc-plant,
/// bldc-sim and bldc-replay (README, "Configuration"). Plain values whose initializers are the
/// programs' defaults (the paper's set-up), the one place each default is written. Which
/// program uses which key, its range and its flag are in the schema (src/config/fields.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bldc/core/drive_state_machine.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/output_error_fit.hpp"
#include "bldc/core/parameter_schedule.hpp"
#include "bldc/core/winding_temperature.hpp"
#include "bldc/server/lcm_channels.hpp"

namespace bldc::config {

/// A set of the programs that read the configuration (a key's users declare its flag).
using Programs = unsigned;
inline constexpr Programs kDrive = 1u << 0;   ///< bldc-drive
inline constexpr Programs kPlant = 1u << 1;   ///< bldc-plant
inline constexpr Programs kSim = 1u << 2;     ///< bldc-sim
inline constexpr Programs kReplay = 1u << 3;  ///< bldc-replay

/// τL steps to tau_Nm at t_s (plant time) on top of the constant load.
struct LoadStep {
  double t_s = 0.0;
  double tau_Nm = 0.0;
};

struct LimitsSection {
  core::MotorLimits motor{};  ///< phase_voltage_limit_V (the bus clamp), current_limit_A
  double over_current_trip_A = core::DriveStateMachineConfig{}.over_current_trip_A;
  double over_speed_trip_rad_s = core::DriveStateMachineConfig{}.over_speed_trip_rad_s;
};

struct IdentificationSection {
  std::string excitation = "current-limited";  ///< "current-limited" or "paper" (38) exactly
  double duration_s = 0.05;                    ///< identification time of run = "paper" [s]
  double amplitude_V = core::ExcitationConfig{}.amplitude_V;
  double omega_ref_rad_s = core::ExcitationConfig{}.omega_ref_rad_s;
  double foldback_fraction = core::ExcitationConfig{}.foldback_fraction;
  double recovery_per_s = core::ExcitationConfig{}.recovery_per_s;
  double min_gain = core::ExcitationConfig{}.min_gain;
  double initial_gain = core::ExcitationConfig{}.initial_gain;
  double reversal_fraction = core::ExcitationConfig{}.reversal_fraction;
  double commutation_fraction = core::ExcitationConfig{}.commutation_fraction;
  double current_loop_gain = core::ExcitationConfig{}.current_loop_gain;
  std::vector<std::int64_t> phases{1};  ///< phase equations stacked in (18), each 1..3
  double min_rcond = core::ElectricalIdentifierConfig{}.min_rcond;
  double mechanical_min_time_s = core::MechanicalIdentifierConfig{}.min_time_s;
  std::string estimator = "output-error";  ///< "output-error" or "algebraic"
  double refine_after_s = core::DriveStateMachineConfig{}.refine_after_s;
  double max_relative_sigma = core::PlausibilityBounds{}.max_relative_sigma;
  bool online = core::ControlCoreConfig{}.online;
  bool online_excitation = core::OnlineEstimatorConfig{}.excitation_enabled;
};

struct LoopGains {
  double zeta = 0.0;
  double omega_n_rad_s = 0.0;  ///< [rad/s]
};

struct GainsSection {
  LoopGains velocity{core::VelocityLoopConfig{}.zeta, core::VelocityLoopConfig{}.omega_n_rad_s};
  LoopGains current{core::CurrentLoopConfig{}.zeta, core::CurrentLoopConfig{}.omega_n_rad_s};
  double emf_advance_periods = core::ControlCoreConfig{}.emf_advance_periods;
  double speed_pll_bandwidth_rad_s = core::ControlCoreConfig{}.speed_pll_bandwidth_rad_s;
  /// The power stage's actuation delay the current loop predicts over [periods]; 0 = the law
  /// without delay. Unset: plant.setpoint_delay_periods, in real time too: the emulator takes
  /// the newest set-point at the start of each of its periods and steps that period with it,
  /// and the drive's set-point computed from the sample of period k is there by then (99.7 % of
  /// the samples of a real-time run here), so it acts over the period that follows its sample,
  /// as in lockstep. On a CAN inverter set it from the measured delay.
  std::optional<double> actuation_delay_periods;
  /// With a delay, also feed back the predicted currents (not the measured ones).
  bool predict_currents = core::ControlCoreConfig{}.predict_currents;
};

struct DriveLoopSection {
  std::int64_t priority = 80;  ///< SCHED_FIFO priority of the control thread (0: none)
  std::int64_t cpu = -1;       ///< pin the control thread (-1: no)
  bool lock_memory = true;
  bool require_rt = false;
  bool allow_deep_idle = false;
  /// Real time: FAULT after this many periods without a sample: as long as the emulator's
  /// watchdog, since the power stage coasts 3 periods after the last set-point and this only
  /// decides that the link is gone.
  std::int64_t max_missed = 500;
  /// Real time: FAULT (overrun_burst) when more cycles than this of a block of 1000 woke a
  /// period or more late; 0 = off.
  std::int64_t max_late_per_block = core::DriveStateMachineConfig{}.max_late_cycles_per_block;
  double lockstep_timeout_ms = 200.0;  ///< wall clock: must outlast a loaded machine's stalls
};

struct PlantLoopSection {
  std::int64_t priority = 0;  ///< SCHED_FIFO priority of the emulator loop (real time; 0: none)
  std::int64_t cpu = -1;
  bool require_rt = false;
  double spin_us = 0.0;       ///< lockstep: busy-poll for the next command this long [µs]
  bool shared_memory = true;  ///< lockstep: frames through a shared-memory ring, not the socket
};

struct LoopSection {
  double period_us = 100.0;  ///< control period = plant period [µs]
  /// "realtime" or "lockstep", for both programs. Unset: each program's own default (the drive
  /// realtime, the plant lockstep); --print-config prints the program's effective value.
  std::optional<std::string> timing;
  DriveLoopSection drive{};
  PlantLoopSection plant{};
};

struct PlantSection {
  std::string integrator = "arkode-erk";  ///< or "cvode"
  double trip_current_A = 20.0;           ///< the inverter's own over-current trip (0: off)
  /// Unset plant.watchdog_ms: in real time the bridge already coasts after hold_periods, so
  /// the watchdog only decides that the drive is gone and must outlast a host's stalls; in
  /// lockstep simulated time stands still while the drive is late, so only a drive that is
  /// really gone may trip it.
  static constexpr double kRealtimeWatchdog_ms = 50.0;
  static constexpr double kLockstepWatchdog_ms = 500.0;
  /// No command for this long: bridge off [ms]; 0 = off. Unset: kRealtimeWatchdog_ms in real
  /// time, kLockstepWatchdog_ms in lockstep.
  std::optional<double> watchdog_ms;
  /// A set-point drives the bridge for at most this many periods, then it coasts until the
  /// next one (a missed deadline in real time); 0 = held until the next or the watchdog.
  std::int64_t hold_periods = 3;
  /// The power stage applies each set-point this many periods late, as hardware applies the
  /// voltage computed from sample k from the next PWM period on (lockstep: exactly; real time:
  /// on top of the link's own delay); 0 = from the period that answers it.
  std::int64_t setpoint_delay_periods = 0;
  /// Emulator, real time: the drive silent for this many periods, or the emulator's own wake
  /// this many periods late, is a host stall whose time the emulator holds (the wire's stall
  /// absorbing); 0 = off, the safety nets act on every stall. Below hold_periods.
  std::int64_t stall_absorb_periods = 2;
  double stall_limit_ms = 2000.0;  ///< the longest stall absorbed; beyond: watchdog, timeouts
  double heartbeat_ms = 100.0;     ///< virtual inverter's CAN Heartbeat period
  double bus_V = 200.0;            ///< DC bus voltage the virtual inverter reports
};

struct CanSection {
  std::string interface;  ///< e.g. "can0"; the plant: be a virtual inverter on it
  std::int64_t node_id = 0;
  double open_timeout_ms = 1000.0;
  double reply_timeout_us = 0.0;  ///< lockstep reply wait; 0: loop.drive.lockstep_timeout_ms
  std::int64_t max_e2e_failures = 3;
  double watchdog_ms = 100.0;
  /// The inverter's command watchdog, which the CAN protocol does not announce (see the
  /// schema's help); default: the virtual inverter's lockstep default (lockstep over CAN is
  /// bldc-plant --can-if's).
  double inverter_watchdog_ms = PlantSection::kLockstepWatchdog_ms;
};

/// The emulator socket of the drive named `name` when driver.socket is set neither in the file
/// nor by a flag: the default name's is /tmp/bldc-plant.sock, any other name's
/// /tmp/bldc-plant-NAME.sock, so that named pairs on one host need no --socket each.
std::string DefaultEmulatorSocket(std::string_view name);

struct DriverSection {
  std::string kind = "emulator";  ///< "emulator" (local socket) or "can"
  std::string socket = DefaultEmulatorSocket(server::kDefaultDriveName);
  double connect_timeout_s = 5.0;
  double spin_us = 0.0;  ///< lockstep: busy-poll for the emulator's answer this long [µs]
  CanSection can{};
};

struct ReferenceSection {
  std::string kind = "paper";  ///< "paper" (section V) or "constant"
  double constant_rad_s = 0.0;
  core::PaperTrajectory paper{};
  double repeat_s = core::ReferenceConfig{}.repeat_s;  ///< paper: starts over every repeat_s
};

/// The bench's friction on the rotor (plant::FrictionModel): all zero, none.
struct FrictionSection {
  double coulomb_Nm = 0.0;
  double stiction_Nm = 0.0;
  double stribeck_rad_s = 1.0;
  double viscous_Nm_s = 0.0;
  double smoothing_rad_s = 0.01;
};

struct ScenarioSection {
  std::string run = "none";  ///< the drive: "none" (wait for LCM commands) or "paper"
  double control_s = 1.0;    ///< control time of run = "paper" [s]
  ReferenceSection reference{};
  std::string true_params = "auto";  ///< score against: auto, paper, motor ([motor]), none
  double load_Nm = 0.01;
  std::vector<LoadStep> load_steps;
  /// The plant's parameter schedule ([[scenario.schedule]]): the changes of Rs, L, ep, J (as
  /// factors of [motor]) and of an added load torque (N·m) at plant times.
  std::vector<core::ParameterChange> schedule;
  /// When load_Nm and the steps act: "driven" (while the bridge is closed) or "always".
  std::string load_active = "driven";
  FrictionSection friction{};
  bool noise = true;
  double snr_db = 20.0;
  std::int64_t seed = 1;
};

/// What the drive's sensors report of the motor (the emulator models them).
struct SensorSection {
  /// angle resolution; 0: the exact angle
  std::int64_t encoder_counts_per_rev = core::kDefaultEncoderCountsPerRev;
};

struct BenchConfig {
  core::MotorParams motor = core::PaperMotor();
  LimitsSection limits{};
  core::WindingTemperatureConfig thermal{};  ///< the winding's temperature from Rs
  IdentificationSection identification{};
  GainsSection gains{};
  LoopSection loop{};
  DriverSection driver{};
  PlantSection plant{};
  ScenarioSection scenario{};
  SensorSection sensor{};
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  /// The drive's (and its emulator's) name, the prefix of every LCM channel.
  std::string lcm_name = std::string(server::kDefaultDriveName);
};

/// The drive's controller configuration the bench config describes (period, limits, trips,
/// excitation, identifiers, gains, reference). max_missed_samples is loop.drive.max_missed
/// in real time (loop.timing unset counts as real time, the drive's default) and 0 (off) in
/// lockstep.
core::DriveStateMachineConfig MakeDriveStateMachineConfig(const BenchConfig& c);

}  // namespace bldc::config
