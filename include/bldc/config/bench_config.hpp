#pragma once
/// The bench configuration: one TOML file per motor / bench, shared by bldc-drive and
/// bldc-plant (README, "Configuration"). Plain values whose defaults are the programs' defaults
/// (the paper's set-up). Each program uses the sections it needs: the drive the limits,
/// identification, gains, loop.drive, driver and the scenario's run and reference; the plant
/// the motor, loop.plant, plant and the scenario's load and noise; both the loop period and
/// timing, the socket / CAN node and LCM.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bldc/core/drive_controller.hpp"
#include "bldc/core/motor_params.hpp"

namespace bldc::config {

/// τL steps to tau_Nm at t_s (plant time) on top of the constant load.
struct LoadStep {
  double t_s = 0.0;
  double tau_Nm = 0.0;
};

struct LimitsSection {
  core::MotorLimits motor{};  ///< phase_voltage_limit_V (the bus clamp), current_limit_A
  double over_current_trip_A = core::DriveControllerConfig{}.over_current_trip_A;
  double over_speed_trip_rad_s = core::DriveControllerConfig{}.over_speed_trip_rad_s;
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
  std::vector<std::int64_t> phases{1};  ///< phase equations stacked in (18), each 1..3
  double min_rcond = core::ElectricalIdentifierConfig{}.min_rcond;
  double mechanical_min_time_s = core::MechanicalIdentifierConfig{}.min_time_s;
};

struct LoopGains {
  double zeta = 0.0;
  double omega_n_rad_s = 0.0;  ///< [rad/s]
};

struct GainsSection {
  LoopGains velocity{core::VelocityLoopConfig{}.zeta, core::VelocityLoopConfig{}.omega_n_rad_s};
  LoopGains current{core::CurrentLoopConfig{}.zeta, core::CurrentLoopConfig{}.omega_n_rad_s};
  double emf_advance_periods = core::DriveCoreConfig{}.emf_advance_periods;
};

struct DriveLoopSection {
  std::int64_t priority = 80;  ///< SCHED_FIFO priority of the control thread (0: none)
  std::int64_t cpu = -1;       ///< pin the control thread (-1: no)
  bool lock_memory = true;
  bool require_rt = false;
  bool allow_deep_idle = false;
  /// Real time: FAULT after this many periods without a sample. 500 (50 ms), like the
  /// emulator's watchdog: the power stage already coasts 3 periods after the last set-point, so
  /// this only decides that the link is gone, and it outlasts this VM's 10–20 ms stalls (a 10 min
  /// soak faulted at 82 s with 50: the emulator's vCPU stalled 19.2 ms).
  std::int64_t max_missed = 500;
  double lockstep_timeout_ms = 200.0;  ///< wall clock: a loaded CI machine stalls for ms
};

struct PlantLoopSection {
  std::int64_t priority = 0;  ///< SCHED_FIFO priority of the emulator loop (real time; 0: none)
  std::int64_t cpu = -1;
  bool require_rt = false;
  double spin_us = 0.0;  ///< lockstep: busy-poll for the next command this long [µs]
};

struct LoopSection {
  double period_us = 100.0;  ///< control period = plant period [µs]
  /// "realtime" or "lockstep", for both programs. Unset: each program's own default (the drive
  /// realtime, the plant lockstep); --print-config prints the program's effective value.
  std::optional<std::string> timing;
  DriveLoopSection drive{};
  PlantLoopSection plant{};
};

struct CanSection {
  std::string interface;  ///< e.g. "can0"; the plant: be a virtual inverter on it
  std::int64_t node_id = 0;
  double open_timeout_ms = 1000.0;
  double reply_timeout_us = 0.0;  ///< lockstep reply wait; 0: loop.drive.lockstep_timeout_ms
  std::int64_t max_e2e_failures = 3;
  double watchdog_ms = 100.0;
};

struct DriverSection {
  std::string kind = "emulator";  ///< "emulator" (local socket) or "can"
  std::string socket = "/tmp/bldc-plant.sock";
  double connect_timeout_s = 5.0;
  CanSection can{};
};

struct PlantSection {
  std::string integrator = "arkode-erk";  ///< or "cvode"
  double trip_current_A = 20.0;           ///< the inverter's own over-current trip (0: off)
  /// No command for this long: bridge off [ms]; 0 = off. Unset: 50 in real time, 500 lockstep.
  std::optional<double> watchdog_ms;
  /// A set-point drives the bridge for at most this many periods, then it coasts until the
  /// next one (a missed deadline in real time); 0 = held until the next or the watchdog.
  std::int64_t hold_periods = 3;
  double heartbeat_ms = 100.0;  ///< virtual inverter's CAN Heartbeat period
  double bus_V = 200.0;         ///< DC bus voltage the virtual inverter reports
};

struct ReferenceSection {
  std::string kind = "paper";  ///< "paper" (section V) or "constant"
  double constant_rad_s = 0.0;
  core::PaperTrajectory paper{};
};

struct ScenarioSection {
  std::string run = "none";  ///< the drive: "none" (wait for LCM commands) or "paper"
  double control_s = 1.0;    ///< control time of run = "paper" [s]
  ReferenceSection reference{};
  std::string true_params = "auto";  ///< score against: auto, paper, motor ([motor]), none
  double load_Nm = 0.01;
  std::vector<LoadStep> load_steps;
  bool noise = true;
  double snr_db = 20.0;
  std::int64_t seed = 1;
};

struct BenchConfig {
  core::MotorParams motor = core::PaperMotor();
  LimitsSection limits{};
  IdentificationSection identification{};
  GainsSection gains{};
  LoopSection loop{};
  DriverSection driver{};
  PlantSection plant{};
  ScenarioSection scenario{};
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
};

/// The drive's controller configuration the bench config describes (period, limits, trips,
/// excitation, identifiers, gains, reference). max_missed_samples is loop.drive.max_missed
/// in real time (loop.timing unset counts as real time, the drive's default) and 0 (off) in
/// lockstep.
core::DriveControllerConfig MakeDriveControllerConfig(const BenchConfig& c);

}  // namespace bldc::config
