#pragma once
/// The schema: every key of the bench configuration, its section, unit and field, in file
/// order. One list serves the reader, the unknown-key check and the writer.

#include <string_view>
#include <vector>

#include "bldc/config/bench_config.hpp"

namespace bldc::config::detail {

struct Key {
  std::string_view path;                       ///< "motor.Rs_Ohm"
  std::string_view doc;                        ///< what and unit, for the written file's comment
  std::vector<std::string_view> choices = {};  ///< strings: the accepted values
};

/// Calls v.Section(name, doc) before each section's keys and v(Key, field) for every key.
/// C is BenchConfig or const BenchConfig.
template <class C, class V>
void VisitFields(C& c, V& v) {
  v.Section("motor",
            "The motor (paper, section II): the emulator's true parameters. The drive identifies "
            "them; scenario.true_params = \"motor\" scores it against these.");
  v(Key{"motor.Rs_Ohm", "stator phase resistance Rs [Ohm]"}, c.motor.Rs_Ohm);
  v(Key{"motor.L_H", "lumped inductance Ls + M [H]"}, c.motor.L_H);
  v(Key{"motor.ep_Nm_A", "back-EMF / torque constant ep [N*m/A]"}, c.motor.ep_Nm_A);
  v(Key{"motor.J_kgm2", "rotor + load inertia J [kg*m^2]"}, c.motor.J_kgm2);

  v.Section("limits", "What the drive protects (the paper: 200 V, 10 A).");
  v(Key{"limits.phase_voltage_limit_V", "|uk| clamp, the bus, with anti-windup [V]"},
    c.limits.motor.phase_voltage_limit_V);
  v(Key{"limits.current_limit_A", "|Ip|, |ik*| clamp; the excitation folds back below it [A]"},
    c.limits.motor.current_limit_A);
  v(Key{"limits.over_current_trip_A", "FAULT when a measured |ik| exceeds this; 0 = off [A]"},
    c.limits.over_current_trip_A);
  v(Key{"limits.over_speed_trip_rad_s",
        "FAULT when the measured |w| exceeds this; 0 = off "
        "[rad/s]"},
    c.limits.over_speed_trip_rad_s);

  v.Section("identification", "The algebraic identification (8)-(24) and its input (38).");
  v(Key{"identification.excitation",
        "current-limited (folds back on current) or paper ((38) exactly: ~66 A on the paper's "
        "motor, emulator only)",
        {"current-limited", "paper"}},
    c.identification.excitation);
  v(Key{"identification.duration_s", "identification time of scenario.run = \"paper\" [s]"},
    c.identification.duration_s);
  v(Key{"identification.amplitude_V", "A of (38) [V]"}, c.identification.amplitude_V);
  v(Key{"identification.omega_ref_rad_s", "wref of (38), the artificial field speed [rad/s]"},
    c.identification.omega_ref_rad_s);
  v(Key{"identification.foldback_fraction",
        "current-limited: fold back above this fraction of limits.current_limit_A"},
    c.identification.foldback_fraction);
  v(Key{"identification.recovery_per_s", "current-limited: gain regained per second [1/s]"},
    c.identification.recovery_per_s);
  v(Key{"identification.min_gain", "current-limited: lowest fold-back gain"},
    c.identification.min_gain);
  v(Key{"identification.initial_gain", "current-limited: gain at the start (soft start)"},
    c.identification.initial_gain);
  v(Key{"identification.phases", "phase equations stacked in (18): [1] the paper, [1, 2, 3] all"},
    c.identification.phases);
  v(Key{"identification.min_rcond", "electrical Gram matrix: least reciprocal condition number"},
    c.identification.min_rcond);
  v(Key{"identification.mechanical_min_time_s", "ep/J (24) trusted after this much data [s]"},
    c.identification.mechanical_min_time_s);

  v.Section("gains", "The GPI cascade: error polynomials s^2 + 2*zeta*wn*s + wn^2 (32), (37).");
  v(Key{"gains.emf_advance_periods",
        "back-EMF cancelled at theta + this*w*Ts (0.5: mid-period; 0: the paper)"},
    c.gains.emf_advance_periods);
  v.Section("gains.velocity", "Outer velocity loop (30)-(31); the paper: zeta 1, wn 100.");
  v(Key{"gains.velocity.zeta", "damping ratio"}, c.gains.velocity.zeta);
  v(Key{"gains.velocity.omega_n_rad_s", "natural frequency [rad/s]"},
    c.gains.velocity.omega_n_rad_s);
  v.Section("gains.current", "Inner current loops (33)-(36); the paper: zeta 4, wn 300.");
  v(Key{"gains.current.zeta", "damping ratio"}, c.gains.current.zeta);
  v(Key{"gains.current.omega_n_rad_s", "natural frequency [rad/s]"}, c.gains.current.omega_n_rad_s);

  v.Section("loop", "The sampled loop, the same for the drive and the emulator.");
  v(Key{"loop.period_us", "control period = emulator period [us]"}, c.loop.period_us);
  v(Key{"loop.timing",
        "realtime (deadlines) or lockstep (one period per command); unset: the drive realtime, "
        "bldc-plant lockstep",
        {"realtime", "lockstep"}},
    c.loop.timing);
  v.Section("loop.drive", "The drive's control thread.");
  v(Key{"loop.drive.priority", "SCHED_FIFO priority in real time; 0 = none"},
    c.loop.drive.priority);
  v(Key{"loop.drive.cpu", "pin to this CPU; -1 = no pinning"}, c.loop.drive.cpu);
  v(Key{"loop.drive.lock_memory", "mlockall in real time"}, c.loop.drive.lock_memory);
  v(Key{"loop.drive.require_rt", "refused real-time set-up is an error"}, c.loop.drive.require_rt);
  v(Key{"loop.drive.allow_deep_idle", "let the CPUs enter deep idle states in real time"},
    c.loop.drive.allow_deep_idle);
  v(Key{"loop.drive.max_missed", "real time: FAULT after this many periods without a sample"},
    c.loop.drive.max_missed);
  v(Key{"loop.drive.lockstep_timeout_ms", "lockstep: a later reply is a fault [ms]"},
    c.loop.drive.lockstep_timeout_ms);
  v.Section("loop.plant", "bldc-plant's loop thread.");
  v(Key{"loop.plant.priority", "SCHED_FIFO priority in real time; 0 = none"},
    c.loop.plant.priority);
  v(Key{"loop.plant.cpu", "pin to this CPU; -1 = no pinning"}, c.loop.plant.cpu);
  v(Key{"loop.plant.require_rt", "exit if cpu / priority are not granted"},
    c.loop.plant.require_rt);
  v(Key{"loop.plant.spin_us", "lockstep: busy-poll for the next command this long [us]"},
    c.loop.plant.spin_us);

  v.Section("driver",
            "The power stage: the emulator over a local socket, or an inverter on CAN FD.");
  v(Key{"driver.kind", "emulator or can", {"emulator", "can"}}, c.driver.kind);
  v(Key{"driver.socket", "emulator socket path"}, c.driver.socket);
  v(Key{"driver.connect_timeout_s", "the drive waits this long for the emulator [s]"},
    c.driver.connect_timeout_s);
  v.Section("driver.can",
            "CAN FD inverter (docs/inverter_protocol.md); bldc-plant: the virtual one.");
  v(Key{"driver.can.interface", "SocketCAN interface, e.g. can0 / vcan0"}, c.driver.can.interface);
  v(Key{"driver.can.node_id", "the inverter's node id, 0..15"}, c.driver.can.node_id);
  v(Key{"driver.can.open_timeout_ms", "wait for the answer to the start-up probe [ms]"},
    c.driver.can.open_timeout_ms);
  v(Key{"driver.can.reply_timeout_us",
        "lockstep: longest wait for a Feedback [us]; 0 = loop.drive.lockstep_timeout_ms"},
    c.driver.can.reply_timeout_us);
  v(Key{"driver.can.max_e2e_failures",
        "FAULT after this many E2E-rejected frames in a row; 0 = "
        "never"},
    c.driver.can.max_e2e_failures);
  v(Key{"driver.can.watchdog_ms", "no usable frame for this long: link lost [ms]; 0 = off"},
    c.driver.can.watchdog_ms);

  v.Section("plant", "bldc-plant, the emulator / virtual inverter.");
  v(Key{"plant.integrator",
        "arkode-erk (explicit, fast) or cvode (BDF, the reference)",
        {"arkode-erk", "cvode"}},
    c.plant.integrator);
  v(Key{"plant.trip_current_A", "the inverter's own over-current trip [A]; 0 = off"},
    c.plant.trip_current_A);
  v(Key{"plant.watchdog_ms",
        "no command for this long: bridge off [ms]; 0 = off; unset: 50 in "
        "realtime, 500 in lockstep"},
    c.plant.watchdog_ms);
  v(Key{"plant.hold_periods",
        "a set-point drives the bridge for at most this many periods, then it coasts until the "
        "next (a late drive in real time); 0 = held until the next or the watchdog"},
    c.plant.hold_periods);
  v(Key{"plant.heartbeat_ms", "virtual inverter: CAN Heartbeat period [ms]"}, c.plant.heartbeat_ms);
  v(Key{"plant.bus_V", "virtual inverter: the DC bus voltage its Feedback reports [V]"},
    c.plant.bus_V);

  v.Section("scenario",
            "The experiment: the drive's sequence and reference, the emulator's load "
            "and noise.");
  v(Key{"scenario.run",
        "none (wait for LCM commands) or paper (identify, then control)",
        {"none", "paper"}},
    c.scenario.run);
  v(Key{"scenario.control_s", "control time of run = \"paper\" [s]"}, c.scenario.control_s);
  v(Key{"scenario.true_params",
        "score against: auto (the emulator's; none on CAN), paper, motor ([motor]), none",
        {"auto", "paper", "motor", "none"}},
    c.scenario.true_params);
  v(Key{"scenario.load_Nm", "constant load torque [N*m]"}, c.scenario.load_Nm);
  v(Key{"scenario.load_steps", "load steps, e.g. [{ t_s = 0.6, tau_Nm = 0.02 }] [s, N*m]"},
    c.scenario.load_steps);
  v(Key{"scenario.noise", "measurement noise on"}, c.scenario.noise);
  v(Key{"scenario.snr_db", "measurement SNR (NOTES.md definition) [dB]"}, c.scenario.snr_db);
  v(Key{"scenario.seed", "noise seed, >= 0"}, c.scenario.seed);
  v.Section("scenario.reference",
            "Velocity reference w*(t), from the start of control: paper = "
            "step1, step2 at t1, then step2 + amplitude*sin(frequency*(t - "
            "t2)) from t2.");
  v(Key{"scenario.reference.kind", "paper or constant", {"paper", "constant"}},
    c.scenario.reference.kind);
  v(Key{"scenario.reference.constant_rad_s", "constant: w* [rad/s]"},
    c.scenario.reference.constant_rad_s);
  v(Key{"scenario.reference.step1_rad_s", "[rad/s]"}, c.scenario.reference.paper.step1_rad_s);
  v(Key{"scenario.reference.t1_s", "[s]"}, c.scenario.reference.paper.t1_s);
  v(Key{"scenario.reference.step2_rad_s", "[rad/s]"}, c.scenario.reference.paper.step2_rad_s);
  v(Key{"scenario.reference.t2_s", "[s]"}, c.scenario.reference.paper.t2_s);
  v(Key{"scenario.reference.amplitude_rad_s", "[rad/s]"},
    c.scenario.reference.paper.amplitude_rad_s);
  v(Key{"scenario.reference.frequency_rad_s", "argument of the sine per second [rad/s]"},
    c.scenario.reference.paper.frequency_rad_s);

  v.Section("lcm", "Telemetry.");
  v(Key{"lcm.url", "LCM URL (ttl=0 stays on this host)"}, c.lcm_url);
}

}  // namespace bldc::config::detail
