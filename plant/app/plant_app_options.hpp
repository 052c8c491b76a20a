#pragma once
/// Command line of bldc-plant, the emulator process: parsed and validated at start-up into
/// PlantAppOptions, or an exit code and a message naming the bad flag and value.

#include <cstdint>
#include <string>
#include <vector>

#include "bldc/config/bench_config.hpp"
#include "bldc/core/motor_params.hpp"
#include "bldc/core/timing.hpp"
#include "bldc/plant/load_profile.hpp"
#include "bldc/plant/motor_plant.hpp"

namespace bldc::plant::app {

/// A fault the emulator injects at one period (bldc-plant --inject KIND@PERIOD[:VALUE]), for
/// testing the drive's reactions. Measurement kinds change what the Sample reports (the plant
/// itself is unaffected); frame kinds change what is sent.
struct Injection {
  enum class Kind : std::uint8_t {
    kDrop,       ///< the Sample answering period PERIOD is not sent
    kDuplicate,  ///< ... is sent twice
    kDelay,      ///< ... is sent VALUE ms late
    kCorrupt,    ///< ... is sent with a broken header (bad magic)
    kNan,        ///< its phase-1 current is NaN
    kSpike,      ///< VALUE A added to its phase-1 current
    kStuck,      ///< from PERIOD on, every Sample repeats that period's measurement
  };
  Kind kind = Kind::kDrop;
  std::int64_t period = 0;
  double value = 0.0;
};

struct PlantAppOptions {
  std::string socket_path = "/tmp/bldc-plant.sock";
  /// Non-empty: be a virtual inverter on this CAN interface (docs/inverter_protocol.md)
  /// instead of serving the emulator socket.
  std::string can_interface;
  int node_id = 0;              ///< the virtual inverter's CAN node id, 0..15
  double heartbeat_ms = 100.0;  ///< CAN Heartbeat period [ms]
  double bus_V = 200.0;         ///< the DC bus voltage the Feedback reports [V]
  core::Timing timing = core::Timing::kLockstep;
  double period_us = 100.0;                 ///< plant period [µs]
  bool noise = true;                        ///< false: --no-noise
  double snr_db = 20.0;                     ///< the paper's 20 dB (NOTES.md definition) [dB]
  std::uint64_t seed = 1;                   ///< noise seed
  double load_Nm = 0.01;                    ///< constant load torque [N·m] (the paper's)
  std::vector<plant::LoadStep> load_steps;  ///< --load-step T_S:TAU_NM, sorted by time
  core::MotorParams params = core::PaperMotor();
  /// No command for this long: bridge off, latched until a set-point [ms]; 0 = off. Unless
  /// given: 50 ms in real time (the bridge already coasts after hold_periods: this decides the
  /// drive is gone, and must outlast the tens-of-ms vCPU stalls of a VM), 500 ms in lockstep, where
  /// simulated time stands still while the drive is late, so only a drive that is really gone
  /// should trip it (a loaded CI machine stalls for milliseconds).
  double watchdog_ms = 500.0;  // the lockstep default; the parser makes it 50 in real time
  /// The inverter's own over-current protection (a hardware comparator on a real one): any
  /// |ik| above this opens the bridge and latches a fault bit until the next connection [A];
  /// 0 = off. Held voltages on a spinning motor run away within milliseconds.
  double trip_current_A = 20.0;
  /// A set-point drives the bridge for at most this many periods; with no newer one by then
  /// the bridge opens (coasts: zero current, the rotor spins on) until the next set-point
  /// arrives. Not a fault: a soft real-time drive misses a deadline now and then (a 1.3 ms
  /// vCPU stall held 136 V on a spinning motor into a 16 A over-current in the soak), and a
  /// duty command must not outlive its period by much — a real inverter's PWM update
  /// timeout. 0 = held until the next set-point or the watchdog. Only real time can trip it:
  /// lockstep steps once per set-point.
  std::int64_t hold_periods = 3;
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  bool lcm = true;               ///< false: --no-lcm
  int cpu = -1;                  ///< pin the loop thread; -1 = no
  int priority = 0;              ///< SCHED_FIFO priority of the loop (real time); 0 = no
  bool require_rt = false;       ///< refuse to run if cpu / priority are not granted
  double spin_us = 0.0;          ///< lockstep: busy-poll for a command this long [µs]
  std::int64_t max_periods = 0;  ///< exit after this many periods; 0 = never
  bool quiet = false;            ///< no banner, no exit summary
  /// ARKODE's explicit ERK by default: ~2 µs a period against CVODE BDF's ~35 µs, agreeing with
  /// a tight CVODE reference to ~1e-8 of RMS (test/plant/motor_plant_erk_test.cpp); CVODE, the
  /// reference integrator, with --integrator cvode.
  plant::IntegratorKind integrator = plant::IntegratorKind::kArkodeErk;
  std::vector<Injection> injections;  ///< --inject (socket transport only)

  /// The period the plant steps [s]: period_us / 1e6, the correctly rounded double (so 100 µs
  /// is exactly the 1e-4 the in-process scenario uses).
  double Period_s() const noexcept { return period_us / 1e6; }
  std::int64_t Period_ns() const noexcept;
  std::int64_t Watchdog_ns() const noexcept;
  std::int64_t Spin_ns() const noexcept;
};

/// Result of parsing: exit_code < 0 means run with options; otherwise exit with exit_code
/// (0 after --help or --print-config, 2 for a bad flag, file or value) after printing message
/// (stdout for exit code 0, stderr otherwise).
struct ParseOutcome {
  PlantAppOptions options;
  int exit_code = -1;
  std::string message;
};

/// Parses and validates argv: defaults < --config FILE (the bench configuration) < flags.
/// Never throws; may allocate (start-up only).
ParseOutcome ParsePlantAppOptions(int argc, const char* const* argv);

/// bldc-plant's defaults as a bench configuration (loop.timing unset: lockstep).
config::BenchConfig PlantDefaults();

/// The options a bench configuration describes (session flags — max_periods, quiet, lcm — at
/// their defaults). CAN mode (a non-empty can_interface) when driver.kind is "can".
PlantAppOptions MakePlantAppOptions(const config::BenchConfig& c);

/// Checks ranges the parser cannot (motor parameters, load steps, RT request). Empty when
/// valid, else a message naming the flag and the value.
std::string ValidatePlantAppOptions(const PlantAppOptions& o);

/// The plant the options describe: motor, load, noise (kSnr at snr_db, or kNone), seed.
plant::PlantConfig MakePlantConfig(const PlantAppOptions& o);

/// Applies --cpu / --priority (real time only; memory locked with a priority) to the calling
/// thread, the plant loop of either transport. A partial refusal is a warning on stderr; under
/// --require-rt it is printed as an error and false is returned. Start-up only.
bool SetUpPlantLoopThread(const PlantAppOptions& o);

/// One line describing the set-up, for the start banner.
std::string DescribeOptions(const PlantAppOptions& o);

}  // namespace bldc::plant::app
