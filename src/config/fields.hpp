#pragma once
/// The schema: every key of the bench configuration in file order, with its section, help
/// text and unit, accepted values, command-line flag and the programs that use it, bound to
/// its field of BenchConfig. The TOML reader and writer, the unknown-key check, the flags of
/// every program and the range checks are all derived from this one list. A key's default is
/// its BenchConfig member's initializer.

#include <cstdint>
#include <string_view>
#include <vector>

#include "bldc/config/bench_config.hpp"

namespace bldc::config::detail {

/// The values a number may take; checked on the file's value and on the flag's alike.
struct Bound {
  enum class Kind : std::uint8_t {
    kAny,          ///< any value of the type (the core's validators may still refuse it)
    kClosed,       ///< finite, lo <= v <= hi
    kPositive,     ///< finite, > 0
    kNonNegative,  ///< finite, >= 0
  };
  Kind kind = Kind::kAny;
  double lo = 0.0;
  double hi = 0.0;
};
constexpr Bound In(double lo, double hi) { return {Bound::Kind::kClosed, lo, hi}; }
constexpr Bound kPositive{Bound::Kind::kPositive};
constexpr Bound kNonNegative{Bound::Kind::kNonNegative};

inline constexpr Programs kMotorUsers = kDrive | kPlant | kSim;  ///< the drive: to score
inline constexpr Programs kControlUsers = kDrive | kSim;
inline constexpr Programs kIdentifierUsers = kDrive | kSim | kReplay;
inline constexpr Programs kPlantUsers = kPlant | kSim;
inline constexpr Programs kLinkUsers = kDrive | kPlant;

struct Key {
  std::string_view path;                       ///< "motor.Rs_Ohm"
  std::string_view doc;                        ///< what and [unit]: the comment and the help
  Programs programs = 0;                       ///< the programs that use it (declare its flag)
  std::string_view flag = {};                  ///< "--Rs-Ohm"; empty: set in the file only
  Bound bound = {};                            ///< numbers: the accepted range
  std::vector<std::string_view> choices = {};  ///< strings: the accepted values
  /// Booleans: the value the flag sets (a flag such as --no-noise takes no value).
  bool flag_sets = true;
  /// Fields of the core's configurations this key fills (core::DriveStateMachineConfig paths as
  /// its validators name them), when they differ from the key's path.
  std::vector<std::string_view> feeds = {};
};

/// A flag without value that sets several keys (a shortcut for a known set-up).
struct Preset {
  std::string_view flag;
  std::string_view doc;
  Programs programs;
  std::vector<std::string_view> keys;  ///< the keys it sets (their origin becomes the flag)
  void (*apply)(BenchConfig&);
};

inline const std::vector<Preset>& Presets() {
  static const std::vector<Preset> presets = {
      {"--paper-excitation",
       "the paper's exact input (38): 70 V, never reversed (~66 A on its motor; turns the "
       "over-current trip off)",
       kControlUsers,
       {"identification.excitation", "identification.reversal_fraction",
        "identification.commutation_fraction", "limits.over_current_trip_A"},
       [](BenchConfig& c) {
         c.identification.excitation = "paper";
         c.identification.reversal_fraction = 0.0;
         c.identification.commutation_fraction = 0.0;
         c.limits.over_current_trip_A = 0.0;
       }},
      {"--all-phases",
       "stack all three phase equations in (18): identification.phases = [1, 2, 3]",
       kIdentifierUsers,
       {"identification.phases"},
       [](BenchConfig& c) {
         c.identification.phases = {1, 2, 3};
       }},
  };
  return presets;
}

/// Calls v.Section(name, doc) before each section's keys and v(Key, field) for every key.
/// C is BenchConfig or const BenchConfig.
template <class C, class V>
void VisitFields(C& c, V& v) {
  v.Section("motor",
            "The motor (paper, section II): the emulator's true parameters. The drive identifies "
            "them; scenario.true_params = \"motor\" scores it against these.");
  v(Key{.path = "motor.Rs_Ohm",
        .doc = "stator phase resistance Rs [Ohm]",
        .programs = kMotorUsers,
        .flag = "--Rs-Ohm",
        .bound = kPositive},
    c.motor.Rs_Ohm);
  v(Key{.path = "motor.L_H",
        .doc = "lumped inductance Ls + M [H]",
        .programs = kMotorUsers,
        .flag = "--L-H",
        .bound = kPositive},
    c.motor.L_H);
  v(Key{.path = "motor.ep_Nm_A",
        .doc = "back-EMF / torque constant ep [N*m/A]",
        .programs = kMotorUsers,
        .flag = "--ep-Nm-A",
        .bound = kPositive},
    c.motor.ep_Nm_A);
  v(Key{.path = "motor.J_kgm2",
        .doc = "rotor + load inertia J [kg*m^2]",
        .programs = kMotorUsers,
        .flag = "--J-kgm2",
        .bound = kPositive},
    c.motor.J_kgm2);

  v.Section("limits", "What the drive protects (the paper: 200 V, 10 A).");
  v(Key{.path = "limits.phase_voltage_limit_V",
        .doc = "|uk| clamp, the bus, with anti-windup [V]",
        .programs = kControlUsers},
    c.limits.motor.phase_voltage_limit_V);
  v(Key{.path = "limits.current_limit_A",
        .doc = "|Ip|, |ik*| clamp; the excitation folds back below it [A]",
        .programs = kControlUsers,
        .feeds = {"excitation.current_limit_A"}},
    c.limits.motor.current_limit_A);
  v(Key{.path = "limits.over_current_trip_A",
        .doc = "FAULT when a measured |ik| exceeds this; 0 = off [A]",
        .programs = kControlUsers,
        .flag = "--over-current-trip-A",
        .bound = kNonNegative,
        .feeds = {"over_current_trip_A"}},
    c.limits.over_current_trip_A);
  v(Key{.path = "limits.over_speed_trip_rad_s",
        .doc = "FAULT when the measured |w| exceeds this; 0 = off [rad/s]",
        .programs = kControlUsers,
        .feeds = {"over_speed_trip_rad_s"}},
    c.limits.over_speed_trip_rad_s);

  v.Section("thermal",
            "The winding's temperature from its resistance: dT = (Rs/Rs0 - 1)/alpha, from the "
            "drive's estimate of Rs; above foldback_C the current limit folds back linearly "
            "to min_current_fraction at trip_C, where the drive faults (over_temperature).");
  v(Key{.path = "thermal.alpha_per_K",
        .doc = "temperature coefficient of the winding's resistance (copper 0.00393) [1/K]",
        .programs = kControlUsers,
        .bound = In(1e-5, 0.1),
        .feeds = {"temperature.alpha_per_K"}},
    c.thermal.alpha_per_K);
  v(Key{.path = "thermal.reference_C",
        .doc = "T0: the winding's temperature when Rs0 was measured [C]",
        .programs = kControlUsers,
        .bound = In(-60.0, 250.0),
        .feeds = {"temperature.reference_C"}},
    c.thermal.reference_C);
  v(Key{.path = "thermal.reference_Rs_Ohm",
        .doc = "Rs0, the resistance at reference_C; 0 = the first identification's estimate "
               "[Ohm]",
        .programs = kControlUsers,
        .flag = "--reference-Rs-Ohm",
        .bound = kNonNegative,
        .feeds = {"temperature.reference_Rs_Ohm"}},
    c.thermal.reference_Rs_Ohm);
  v(Key{.path = "thermal.foldback_C",
        .doc = "the current limit folds back above this winding temperature; 0 = off [C]",
        .programs = kControlUsers,
        .flag = "--foldback-C",
        .bound = In(0.0, 400.0),
        .feeds = {"temperature.foldback_C"}},
    c.thermal.foldback_C);
  v(Key{.path = "thermal.trip_C",
        .doc = "FAULT (over_temperature) at this winding temperature; 0 = off [C]",
        .programs = kControlUsers,
        .flag = "--trip-C",
        .bound = In(0.0, 400.0),
        .feeds = {"temperature.trip_C"}},
    c.thermal.trip_C);
  v(Key{.path = "thermal.min_current_fraction",
        .doc = "the current limit's share left at trip_C (folded back linearly from 1 at "
               "foldback_C)",
        .programs = kControlUsers,
        .bound = In(0.01, 1.0),
        .feeds = {"temperature.min_current_fraction"}},
    c.thermal.min_current_fraction);

  v.Section("identification", "The algebraic identification (8)-(24) and its input (38).");
  v(Key{.path = "identification.excitation",
        .doc = "current-limited (folds back on current) or paper ((38) exactly: ~66 A on the "
               "paper's motor, emulator only)",
        .programs = kControlUsers,
        .choices = {"current-limited", "paper"}},
    c.identification.excitation);
  v(Key{.path = "identification.duration_s",
        .doc = "identification time of scenario.run = \"paper\" [s]",
        .programs = kControlUsers,
        .flag = "--identification-s",
        .bound = In(0.001, 1.0)},
    c.identification.duration_s);
  v(Key{.path = "identification.amplitude_V",
        .doc = "A of (38) [V]",
        .programs = kControlUsers,
        .feeds = {"excitation.amplitude_V"}},
    c.identification.amplitude_V);
  v(Key{.path = "identification.omega_ref_rad_s",
        .doc = "wref of (38), the artificial field speed [rad/s]",
        .programs = kControlUsers,
        .feeds = {"excitation.omega_ref_rad_s"}},
    c.identification.omega_ref_rad_s);
  v(Key{.path = "identification.foldback_fraction",
        .doc = "current-limited: fold back above this fraction of limits.current_limit_A",
        .programs = kControlUsers,
        .feeds = {"excitation.foldback_fraction"}},
    c.identification.foldback_fraction);
  v(Key{.path = "identification.recovery_per_s",
        .doc = "current-limited: gain regained per second [1/s]",
        .programs = kControlUsers,
        .feeds = {"excitation.recovery_per_s"}},
    c.identification.recovery_per_s);
  v(Key{.path = "identification.min_gain",
        .doc = "current-limited: lowest fold-back gain",
        .programs = kControlUsers,
        .feeds = {"excitation.min_gain"}},
    c.identification.min_gain);
  v(Key{.path = "identification.initial_gain",
        .doc = "current-limited: gain at the start (soft start)",
        .programs = kControlUsers,
        .feeds = {"excitation.initial_gain"}},
    c.identification.initial_gain);
  v(Key{.path = "identification.reversal_fraction",
        .doc = "the field turns back (wref -> -wref) at this fraction of duration_s; 0: never, "
               "(38) as printed",
        .programs = kControlUsers,
        .feeds = {"excitation.reversal_fraction"}},
    c.identification.reversal_fraction);
  v(Key{.path = "identification.commutation_fraction",
        .doc = "current-limited: from this fraction of duration_s on, the field follows the "
               "encoder and a current loop (foldback_fraction of the limit) turns the rotor "
               "forward, then brakes it to rest; 0: never",
        .programs = kControlUsers,
        .feeds = {"excitation.commutation_fraction"}},
    c.identification.commutation_fraction);
  v(Key{.path = "identification.current_loop_gain",
        .doc = "the commutated part's current-loop gain, in amplitude_V per "
               "limits.current_limit_A",
        .programs = kControlUsers,
        .feeds = {"excitation.current_loop_gain"}},
    c.identification.current_loop_gain);
  v(Key{.path = "identification.phases",
        .doc = "phase equations stacked in (18): [1] the paper, [1, 2, 3] all (flag: 1,2,3)",
        .programs = kIdentifierUsers,
        .flag = "--phases",
        .feeds = {"electrical.use_phase"}},
    c.identification.phases);
  v(Key{.path = "identification.min_rcond",
        .doc = "electrical Gram matrix: least reciprocal condition number",
        .programs = kIdentifierUsers,
        .flag = "--min-rcond",
        .bound = In(0.0, 1.0),
        .feeds = {"electrical.min_rcond"}},
    c.identification.min_rcond);
  v(Key{.path = "identification.mechanical_min_time_s",
        .doc = "ep/J (24) trusted after this much data [s]",
        .programs = kIdentifierUsers,
        .flag = "--mechanical-min-time-s",
        .bound = kNonNegative,
        .feeds = {"mechanical.min_time_s"}},
    c.identification.mechanical_min_time_s);
  v(Key{.path = "identification.estimator",
        .doc = "output-error (the joint fit of the window, started from the algebraic estimate, "
               "off the control thread) or algebraic (the paper's (8)-(24) alone)",
        .programs = kIdentifierUsers,
        .flag = "--estimator",
        .choices = {"output-error", "algebraic"}},
    c.identification.estimator);
  v(Key{.path = "identification.refine_after_s",
        .doc = "output-error: its estimate is taken at this control time at the earliest "
               "(exactly then in lockstep) [s]",
        .programs = kControlUsers,
        .bound = In(0.0, 10.0),
        .feeds = {"refine_after_s"}},
    c.identification.refine_after_s);
  v(Key{.path = "identification.max_relative_sigma",
        .doc = "control is refused on an estimate whose sigma / value exceeds this for a "
               "parameter [1]",
        .programs = kIdentifierUsers,
        .bound = In(1e-6, 10.0),
        .feeds = {"bounds.max_relative_sigma"}},
    c.identification.max_relative_sigma);
  v(Key{.path = "identification.online",
        .doc = "re-identify Rs, L, ep, J and the load in CONTROL (the on-line estimator) and let "
               "the cascade follow it, rate-limited; an estimate out of its plausible range "
               "faults (online_estimate_implausible)",
        .programs = kControlUsers,
        .flag = "--online",
        .feeds = {"online"}},
    c.identification.online);
  v(Key{.path = "identification.online_excitation",
        .doc = "the on-line estimator may inject what it lacks: a zero-torque current for Rs, a "
               "dither on Ip for J",
        .programs = kControlUsers,
        .feeds = {"online_estimator.excitation_enabled"}},
    c.identification.online_excitation);

  v.Section("gains", "The GPI cascade: error polynomials s^2 + 2*zeta*wn*s + wn^2 (32), (37).");
  v(Key{.path = "gains.emf_advance_periods",
        .doc = "back-EMF cancelled at theta + this*w*Ts (0.5: mid-period; 0: the paper)",
        .programs = kControlUsers,
        .flag = "--emf-advance",
        .bound = In(0.0, 2.0),
        .feeds = {"emf_advance_periods"}},
    c.gains.emf_advance_periods);
  v(Key{.path = "gains.speed_pll_bandwidth_rad_s",
        .doc = "the cascade's speed from the encoder angle through a PLL of this bandwidth "
               "(its limit falls with the period); 0: the measured w, as the paper [rad/s]",
        .programs = kControlUsers,
        .flag = "--speed-pll-bandwidth",
        .bound = kNonNegative,
        .feeds = {"speed_pll_bandwidth_rad_s"}},
    c.gains.speed_pll_bandwidth_rad_s);
  v(Key{.path = "gains.actuation_delay_periods",
        .doc = "the power stage applies a voltage this long after the sample it was computed "
               "from: the current references, Ip and the back-EMF cancellation are taken at "
               "the angle and speed predicted for that moment; 0 = the law without delay; "
               "unset: plant.setpoint_delay_periods (the emulator's own delay is 0, also in "
               "realtime; on CAN set it from the measured delay) [periods]",
        .programs = kControlUsers,
        .flag = "--actuation-delay-periods",
        .bound = In(0.0, 8.0),
        .feeds = {"actuation_delay_periods"}},
    c.gains.actuation_delay_periods);
  v(Key{.path = "gains.predict_currents",
        .doc = "with an actuation delay, the current loop also feeds back the currents the "
               "model predicts under the voltages still to act (off: the measured ones, which "
               "tracked better on the paper's experiment)",
        .programs = kControlUsers,
        .flag = "--predict-currents",
        .feeds = {"predict_currents"}},
    c.gains.predict_currents);
  v.Section("gains.velocity", "Outer velocity loop (30)-(31); the paper: zeta 1, wn 100.");
  v(Key{.path = "gains.velocity.zeta",
        .doc = "damping ratio",
        .programs = kControlUsers,
        .feeds = {"velocity.zeta"}},
    c.gains.velocity.zeta);
  v(Key{.path = "gains.velocity.omega_n_rad_s",
        .doc = "natural frequency [rad/s]",
        .programs = kControlUsers,
        .feeds = {"velocity.omega_n_rad_s"}},
    c.gains.velocity.omega_n_rad_s);
  v.Section("gains.current", "Inner current loops (33)-(36); the paper: zeta 4, wn 300.");
  v(Key{.path = "gains.current.zeta",
        .doc = "damping ratio",
        .programs = kControlUsers,
        .feeds = {"current.zeta"}},
    c.gains.current.zeta);
  v(Key{.path = "gains.current.omega_n_rad_s",
        .doc = "natural frequency [rad/s]",
        .programs = kControlUsers,
        .feeds = {"current.omega_n_rad_s"}},
    c.gains.current.omega_n_rad_s);

  v.Section("loop", "The sampled loop, the same for the drive and the emulator.");
  v(Key{.path = "loop.period_us",
        .doc = "control period = emulator period [us]",
        .programs = kDrive | kPlant | kSim,
        .flag = "--period-us",
        .bound = In(10.0, 10000.0),
        .feeds = {"period_s"}},
    c.loop.period_us);
  v(Key{.path = "loop.timing",
        .doc = "realtime (sleep to deadlines) or lockstep (one period per command); unset: "
               "the drive realtime, bldc-plant lockstep",
        .programs = kLinkUsers,
        .flag = "--timing",
        .choices = {"realtime", "lockstep"}},
    c.loop.timing);
  v.Section("loop.drive", "The drive's control thread.");
  v(Key{.path = "loop.drive.priority",
        .doc = "SCHED_FIFO priority of the control thread in real time; 0 = none",
        .programs = kDrive,
        .flag = "--priority",
        .bound = In(0, 99)},
    c.loop.drive.priority);
  v(Key{.path = "loop.drive.cpu",
        .doc = "pin the control thread to this CPU; -1 = no pinning",
        .programs = kDrive,
        .flag = "--cpu",
        .bound = In(-1, 1023)},
    c.loop.drive.cpu);
  v(Key{.path = "loop.drive.lock_memory",
        .doc = "mlockall in real time (flag: do not)",
        .programs = kDrive,
        .flag = "--no-mlock",
        .flag_sets = false},
    c.loop.drive.lock_memory);
  v(Key{.path = "loop.drive.require_rt",
        .doc = "refused real-time set-up is an error",
        .programs = kDrive,
        .flag = "--require-rt"},
    c.loop.drive.require_rt);
  v(Key{.path = "loop.drive.allow_deep_idle",
        .doc = "let the CPUs enter deep idle states in real time (/dev/cpu_dma_latency)",
        .programs = kDrive,
        .flag = "--allow-deep-idle"},
    c.loop.drive.allow_deep_idle);
  v(Key{.path = "loop.drive.max_missed",
        .doc = "real time: FAULT after this many periods without a sample",
        .programs = kDrive,
        .flag = "--max-missed",
        .bound = In(0, 100000),
        .feeds = {"max_missed_samples"}},
    c.loop.drive.max_missed);
  v(Key{.path = "loop.drive.max_late_per_block",
        .doc = "real time: FAULT (overrun_burst) when more cycles than this of 1000 woke a "
               "period or more late; 0 = off",
        .programs = kDrive,
        .flag = "--max-late-per-block",
        .bound = In(0, 1000000),
        .feeds = {"max_late_cycles_per_block"}},
    c.loop.drive.max_late_per_block);
  v(Key{.path = "loop.drive.lockstep_timeout_ms",
        .doc = "lockstep: a later reply is a fault [ms]",
        .programs = kDrive,
        .flag = "--lockstep-timeout-ms",
        .bound = kPositive},
    c.loop.drive.lockstep_timeout_ms);
  v.Section("loop.plant", "bldc-plant's loop thread.");
  v(Key{.path = "loop.plant.priority",
        .doc = "SCHED_FIFO priority of the plant loop in real time; 0 = none",
        .programs = kPlant,
        .flag = "--priority",
        .bound = In(0, 99)},
    c.loop.plant.priority);
  v(Key{.path = "loop.plant.cpu",
        .doc = "pin the plant loop to this CPU; -1 = no pinning",
        .programs = kPlant,
        .flag = "--cpu",
        .bound = In(-1, 1023)},
    c.loop.plant.cpu);
  v(Key{.path = "loop.plant.require_rt",
        .doc = "exit if cpu / priority are not granted",
        .programs = kPlant,
        .flag = "--require-rt"},
    c.loop.plant.require_rt);
  v(Key{.path = "loop.plant.spin_us",
        .doc = "lockstep: busy-poll for the next command this long before sleeping [us] "
               "(faster across CPUs, burns one)",
        .programs = kPlant,
        .flag = "--spin-us",
        .bound = In(0.0, 1e6)},
    c.loop.plant.spin_us);
  v(Key{.path = "loop.plant.shared_memory",
        .doc = "lockstep: hand the frames over through shared memory with a futex instead of "
               "the socket (flag: off)",
        .programs = kPlant,
        .flag = "--no-shared-memory",
        .flag_sets = false},
    c.loop.plant.shared_memory);

  v.Section("driver",
            "The power stage: the emulator over a local socket, or an inverter on CAN FD.");
  v(Key{.path = "driver.kind",
        .doc = "emulator or can",
        .programs = kLinkUsers,
        .flag = "--driver",
        .choices = {"emulator", "can"}},
    c.driver.kind);
  v(Key{.path = "driver.socket",
        .doc = "emulator socket path; when set nowhere it follows lcm.name",
        .programs = kLinkUsers,
        .flag = "--socket"},
    c.driver.socket);
  v(Key{.path = "driver.spin_us",
        .doc = "lockstep: busy-poll for the emulator's answer this long before sleeping [us] "
               "(faster with the emulator on another CPU, burns one; never on a shared CPU)",
        .programs = kDrive,
        .flag = "--spin-us",
        .bound = In(0.0, 1e6)},
    c.driver.spin_us);
  v(Key{.path = "driver.connect_timeout_s",
        .doc = "the drive waits this long for the emulator [s]",
        .programs = kDrive,
        .flag = "--connect-timeout-s",
        .bound = kPositive},
    c.driver.connect_timeout_s);
  v.Section("driver.can",
            "CAN FD inverter (docs/inverter_protocol.md); bldc-plant: the virtual one.");
  v(Key{.path = "driver.can.interface",
        .doc = "SocketCAN interface, e.g. can0 / vcan0 (bldc-plant: be the virtual inverter on "
               "it)",
        .programs = kLinkUsers,
        .flag = "--can-if"},
    c.driver.can.interface);
  v(Key{.path = "driver.can.node_id",
        .doc = "the inverter's node id",
        .programs = kLinkUsers,
        .flag = "--node-id",
        .bound = In(0, 15)},
    c.driver.can.node_id);
  v(Key{.path = "driver.can.open_timeout_ms",
        .doc = "wait for the answer to the start-up probe [ms]",
        .programs = kDrive,
        .flag = "--can-open-timeout-ms",
        .bound = In(1.0, 60000.0)},
    c.driver.can.open_timeout_ms);
  v(Key{.path = "driver.can.reply_timeout_us",
        .doc = "lockstep: longest wait for a Feedback [us]; 0 = loop.drive.lockstep_timeout_ms",
        .programs = kDrive,
        .flag = "--can-reply-timeout-us",
        .bound = In(0.0, 1e7)},
    c.driver.can.reply_timeout_us);
  v(Key{.path = "driver.can.max_e2e_failures",
        .doc = "FAULT after this many E2E-rejected frames in a row; 0 = never",
        .programs = kDrive,
        .flag = "--max-e2e-failures",
        .bound = In(0, 1000000)},
    c.driver.can.max_e2e_failures);
  v(Key{.path = "driver.can.watchdog_ms",
        .doc = "no usable frame for this long: link lost [ms]; 0 = off",
        .programs = kDrive,
        .flag = "--can-watchdog-ms",
        .bound = In(0.0, 60000.0)},
    c.driver.can.watchdog_ms);
  v(Key{.path = "driver.can.inverter_watchdog_ms",
        .doc = "the inverter's command watchdog (set it as the inverter is): lockstep bounds "
               "each cycle's wait for the fit by a share of it [ms]; 0 = unknown, no bound",
        .programs = kDrive,
        .flag = "--can-inverter-watchdog-ms",
        .bound = In(0.0, 60000.0)},
    c.driver.can.inverter_watchdog_ms);

  v.Section("plant", "bldc-plant, the emulator / virtual inverter.");
  v(Key{.path = "plant.integrator",
        .doc = "arkode-erk (explicit, fast) or cvode (BDF, the reference)",
        .programs = kPlantUsers,
        .flag = "--integrator",
        .choices = {"arkode-erk", "cvode"}},
    c.plant.integrator);
  v(Key{.path = "plant.trip_current_A",
        .doc = "the inverter's own over-current trip: bridge off, fault latched [A]; 0 = off",
        .programs = kPlant,
        .flag = "--trip-current-A",
        .bound = In(0.0, 1e4)},
    c.plant.trip_current_A);
  v(Key{.path = "plant.watchdog_ms",
        .doc = "no command for this long: zero voltage, bridge off [ms]; 0 = off; unset: 50 in "
               "realtime, 500 in lockstep",
        .programs = kPlant,
        .flag = "--watchdog-ms",
        .bound = In(0.0, 60000.0)},
    c.plant.watchdog_ms);
  v(Key{.path = "plant.hold_periods",
        .doc = "a set-point drives the bridge for at most this many periods, then it coasts "
               "until the next (a late drive in real time); 0 = held until the next or the "
               "watchdog",
        .programs = kPlant,
        .flag = "--hold-periods",
        .bound = In(0, 1000000)},
    c.plant.hold_periods);
  v(Key{.path = "plant.setpoint_delay_periods",
        .doc = "the power stage (emulator, virtual inverter, bldc-sim) applies each set-point "
               "this many periods late, as hardware does (lockstep: exactly; realtime: on top "
               "of the link's); opening the bridge acts at once; 0 = at once (the drive: the "
               "default of gains.actuation_delay_periods)",
        .programs = kPlantUsers | kDrive,
        .flag = "--setpoint-delay-periods",
        .bound = In(0, 8)},
    c.plant.setpoint_delay_periods);
  v(Key{.path = "plant.stall_absorb_periods",
        .doc = "emulator in real time: the drive silent this many periods, or the emulator "
               "itself this many late, is a host stall: the simulated time holds (counted, "
               "reported) instead of running on; 0 = off (every stall meets the safety nets); "
               "below hold_periods",
        .programs = kPlant,
        .flag = "--stall-absorb-periods",
        .bound = In(0, 1000000)},
    c.plant.stall_absorb_periods);
  v(Key{.path = "plant.stall_limit_ms",
        .doc = "the longest stall absorbed; beyond it the watchdog and the drive's timeout act "
               "[ms]",
        .programs = kPlant,
        .flag = "--stall-limit-ms",
        .bound = In(1.0, 600000.0)},
    c.plant.stall_limit_ms);
  v(Key{.path = "plant.heartbeat_ms",
        .doc = "virtual inverter: CAN Heartbeat period [ms]",
        .programs = kPlant,
        .flag = "--heartbeat-ms",
        .bound = In(1.0, 10000.0)},
    c.plant.heartbeat_ms);
  v(Key{.path = "plant.bus_V",
        .doc = "virtual inverter: the DC bus voltage its Feedback reports [V]",
        .programs = kPlant,
        .bound = kPositive},
    c.plant.bus_V);

  v.Section("scenario",
            "The experiment: the drive's sequence and reference, the emulator's load "
            "and noise.");
  v(Key{.path = "scenario.run",
        .doc = "none (wait for LCM commands) or paper (identify, then control)",
        .programs = kDrive,
        .flag = "--run",
        .choices = {"none", "paper"}},
    c.scenario.run);
  v(Key{.path = "scenario.control_s",
        .doc = "control time of run = \"paper\" [s]",
        .programs = kControlUsers,
        .flag = "--control-s",
        .bound = In(0.0, 3600.0)},
    c.scenario.control_s);
  v(Key{.path = "scenario.true_params",
        .doc = "score against: auto (the emulator's; none on CAN), paper, motor ([motor]), none",
        .programs = kDrive,
        .flag = "--true-params",
        .choices = {"auto", "paper", "motor", "none"}},
    c.scenario.true_params);
  v(Key{.path = "scenario.load_Nm",
        .doc = "constant (active) load torque, the paper's tau_L [N*m]",
        .programs = kPlantUsers,
        .flag = "--load-Nm",
        .bound = In(-100.0, 100.0)},
    c.scenario.load_Nm);
  v(Key{.path = "scenario.load_steps",
        .doc = "load steps, e.g. [{ t_s = 0.6, tau_Nm = 0.02 }] [s, N*m] (flag T_S:TAU_NM, "
               "repeatable, replaces the file's list)",
        .programs = kPlantUsers,
        .flag = "--load-step"},
    c.scenario.load_steps);
  v(Key{.path = "scenario.load_active",
        .doc = "when load_Nm and the steps act: driven (while the bridge is closed: an idle "
               "rotor at rest stays at rest) or always (the paper's eq. (4): it spins an idle "
               "rotor)",
        .programs = kPlantUsers,
        .flag = "--load-active",
        .choices = {"driven", "always"}},
    c.scenario.load_active);
  v(Key{.path = "scenario.schedule",
        .doc = "the plant's parameters changing at plant times: [[scenario.schedule]] tables "
               "{ param, kind, start_s, end_s, to }; param Rs_Ohm, L_H, ep_Nm_A, J_kgm2 (to: "
               "a factor of [motor], 1.3 = +30 %) or tau_load_Nm (to: N*m added to the active "
               "load); kind step (at start_s) or ramp (linear from start_s to end_s); the "
               "changes of one parameter in time order [s] (flag "
               "PARAM:step:START_S:TO or PARAM:ramp:START_S:END_S:TO, repeatable, replaces "
               "the file's list)",
        .programs = kPlantUsers,
        .flag = "--schedule"},
    c.scenario.schedule);
  v(Key{.path = "scenario.noise",
        .doc = "measurement noise on (flag: off)",
        .programs = kPlantUsers,
        .flag = "--no-noise",
        .flag_sets = false},
    c.scenario.noise);
  v(Key{.path = "scenario.snr_db",
        .doc = "measurement SNR (NOTES.md definition) [dB]",
        .programs = kPlantUsers,
        .flag = "--snr-db",
        .bound = In(-60.0, 200.0)},
    c.scenario.snr_db);
  v(Key{.path = "scenario.seed",
        .doc = "noise seed",
        .programs = kPlantUsers,
        .flag = "--seed",
        .bound = kNonNegative},
    c.scenario.seed);
  v.Section("scenario.reference",
            "Velocity reference w*(t), from the start of control: paper = "
            "step1, step2 at t1, then step2 + amplitude*sin(frequency*(t - "
            "t2)) from t2.");
  v(Key{.path = "scenario.reference.kind",
        .doc = "paper or constant",
        .programs = kControlUsers,
        .choices = {"paper", "constant"}},
    c.scenario.reference.kind);
  v(Key{.path = "scenario.reference.constant_rad_s",
        .doc = "constant: w* [rad/s]",
        .programs = kControlUsers,
        .feeds = {"reference.constant_rad_s"}},
    c.scenario.reference.constant_rad_s);
  v(Key{.path = "scenario.reference.step1_rad_s",
        .doc = "[rad/s]",
        .programs = kControlUsers,
        .feeds = {"reference.paper.step1_rad_s"}},
    c.scenario.reference.paper.step1_rad_s);
  v(Key{.path = "scenario.reference.t1_s", .doc = "[s]", .programs = kControlUsers},
    c.scenario.reference.paper.t1_s);
  v(Key{.path = "scenario.reference.step2_rad_s",
        .doc = "[rad/s]",
        .programs = kControlUsers,
        .feeds = {"reference.paper.step2_rad_s"}},
    c.scenario.reference.paper.step2_rad_s);
  v(Key{.path = "scenario.reference.t2_s",
        .doc = "[s]",
        .programs = kControlUsers,
        .feeds = {"reference.paper.t2_s"}},
    c.scenario.reference.paper.t2_s);
  v(Key{.path = "scenario.reference.amplitude_rad_s",
        .doc = "[rad/s]",
        .programs = kControlUsers,
        .feeds = {"reference.paper.amplitude_rad_s"}},
    c.scenario.reference.paper.amplitude_rad_s);
  v(Key{.path = "scenario.reference.frequency_rad_s",
        .doc = "argument of the sine per second [rad/s]",
        .programs = kControlUsers,
        .feeds = {"reference.paper.frequency_rad_s"}},
    c.scenario.reference.paper.frequency_rad_s);
  v(Key{.path = "scenario.reference.repeat_s",
        .doc = "paper: the reference starts over every repeat_s of control time (> t2_s), "
               "so a run can last longer than one pass; 0 = never [s]",
        .programs = kControlUsers,
        .flag = "--reference-repeat-s",
        .bound = In(0.0, 3600.0),
        .feeds = {"reference.repeat_s"}},
    c.scenario.reference.repeat_s);
  v.Section("scenario.friction",
            "The bench's friction on the rotor, always acting: "
            "tau_f = [coulomb + (stiction - coulomb)*exp(-(w/stribeck)^2)]*tanh(w/smoothing) "
            "+ viscous*w; all zero = none.");
  v(Key{.path = "scenario.friction.coulomb_Nm",
        .doc = "kinetic (Coulomb) friction [N*m]",
        .programs = kPlantUsers,
        .flag = "--friction-coulomb-Nm",
        .bound = In(0.0, 100.0)},
    c.scenario.friction.coulomb_Nm);
  v(Key{.path = "scenario.friction.stiction_Nm",
        .doc = "breakaway (static) friction, >= coulomb_Nm [N*m]",
        .programs = kPlantUsers,
        .flag = "--friction-stiction-Nm",
        .bound = In(0.0, 100.0)},
    c.scenario.friction.stiction_Nm);
  v(Key{.path = "scenario.friction.stribeck_rad_s",
        .doc = "speed over which friction falls from stiction to Coulomb [rad/s]",
        .programs = kPlantUsers,
        .flag = "--friction-stribeck-rad-s",
        .bound = In(1e-6, 1e4)},
    c.scenario.friction.stribeck_rad_s);
  v(Key{.path = "scenario.friction.viscous_Nm_s",
        .doc = "viscous friction [N*m*s/rad]",
        .programs = kPlantUsers,
        .flag = "--friction-viscous-Nm-s",
        .bound = In(0.0, 10.0)},
    c.scenario.friction.viscous_Nm_s);
  v(Key{.path = "scenario.friction.smoothing_rad_s",
        .doc = "tanh(w/smoothing) stands for sign(w): below the breakaway torque the rotor "
               "creeps at about this speed [rad/s]",
        .programs = kPlantUsers,
        .flag = "--friction-smoothing-rad-s",
        .bound = In(1e-6, 100.0)},
    c.scenario.friction.smoothing_rad_s);

  v.Section("sensor", "The sensors the drive reads, as the emulator models them.");
  v(Key{.path = "sensor.encoder_counts_per_rev",
        .doc = "encoder counts per revolution: the measured angle is the count it falls in; "
               "0 = the exact angle (the estimators know it, as from a datasheet)",
        .programs = kPlantUsers | kIdentifierUsers,
        .flag = "--encoder-counts",
        .bound = In(0, 16777216)},
    c.sensor.encoder_counts_per_rev);

  v.Section("lcm", "Telemetry.");
  v(Key{.path = "lcm.url",
        .doc = "LCM URL (the default's ttl=0 stays on this host)",
        .programs = kLinkUsers,
        .flag = "--lcm-url"},
    c.lcm_url);
  v(Key{.path = "lcm.name",
        .doc = "drive + emulator name: channels NAME_DRIVE_STATE, ... (A-Z a-z 0-9 _)",
        .programs = kLinkUsers | kReplay,
        .flag = "--name"},
    c.lcm_name);
}

}  // namespace bldc::config::detail
