#pragma once
/// Command line of bldc-plant, the emulator process: parsed and validated at start-up into
/// PlantAppOptions, or an exit code and a message naming the bad flag and value.

#include <cstdint>
#include <string>
#include <vector>

#include "bldc/config/bench_config.hpp"
#include "bldc/core/check.hpp"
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

/// bldc-plant's options: the bench configuration's plant-side keys as the process uses them,
/// plus the session flags. Built by MakePlantAppOptions; the defaults are the configuration's.
struct PlantAppOptions {
  std::string socket_path = config::BenchConfig{}.driver.socket;
  /// Non-empty: be a virtual inverter on this CAN interface (docs/inverter_protocol.md)
  /// instead of serving the emulator socket.
  std::string can_interface;
  int node_id = static_cast<int>(config::BenchConfig{}.driver.can.node_id);  ///< 0..15
  double heartbeat_ms = config::BenchConfig{}.plant.heartbeat_ms;  ///< CAN Heartbeat period
  double bus_V = config::BenchConfig{}.plant.bus_V;  ///< the DC bus voltage the Feedback reports
  core::Timing timing = core::Timing::kLockstep;     ///< bldc-plant's default
  double period_us = config::BenchConfig{}.loop.period_us;  ///< plant period [µs]
  bool noise = config::BenchConfig{}.scenario.noise;
  double snr_db = config::BenchConfig{}.scenario.snr_db;  ///< NOTES.md definition [dB]
  /// The encoder's counts per revolution; 0: the exact angle.
  std::int64_t encoder_counts_per_rev = config::BenchConfig{}.sensor.encoder_counts_per_rev;
  std::uint64_t seed = static_cast<std::uint64_t>(config::BenchConfig{}.scenario.seed);
  double load_Nm = config::BenchConfig{}.scenario.load_Nm;  ///< constant load torque [N·m]
  std::vector<plant::LoadStep> load_steps;                  ///< sorted by time
  /// When load_Nm and the steps act (scenario.load_active).
  plant::LoadActive load_active = core::ValueOrAbort(
      plant::ParseLoadActive(config::BenchConfig{}.scenario.load_active), "load_active default");
  plant::FrictionModel friction{};     ///< scenario.friction
  core::ParameterSchedule schedule{};  ///< scenario.schedule: the parameters' changes
  core::MotorParams params = config::BenchConfig{}.motor;
  /// No command for this long: bridge off, latched until a set-point [ms]; 0 = off
  /// (plant.watchdog_ms, unset: the timing's default).
  double watchdog_ms = config::PlantSection::kLockstepWatchdog_ms;
  /// The inverter's own over-current protection (a hardware comparator on a real one): any
  /// |ik| above this opens the bridge and latches a fault bit until the next connection [A];
  /// 0 = off.
  double trip_current_A = config::BenchConfig{}.plant.trip_current_A;
  /// A set-point drives the bridge for at most this many periods; with no newer one by then
  /// the bridge opens (coasts: zero current, the rotor spins on) until the next set-point
  /// arrives: a real inverter's PWM update timeout. Not a fault. 0 = held until the next
  /// set-point or the watchdog. Only real time can trip it: lockstep steps once per set-point.
  std::int64_t hold_periods = config::BenchConfig{}.plant.hold_periods;
  /// Each set-point drives the bridge this many periods later than it would (the stage's
  /// SetpointDelayLine); 0 = at once.
  std::int64_t setpoint_delay_periods = config::BenchConfig{}.plant.setpoint_delay_periods;
  /// Emulator socket in real time: a silence of the drive, or a late wake of the emulator, of
  /// this many periods is a host stall over which the simulated time holds (emulator_protocol
  /// .hpp, stall absorbing); 0 = off. Never on CAN, never in lockstep.
  std::int64_t stall_absorb_periods = config::BenchConfig{}.plant.stall_absorb_periods;
  double stall_limit_ms = config::BenchConfig{}.plant.stall_limit_ms;  ///< longest absorbed
  std::string lcm_url = config::BenchConfig{}.lcm_url;
  std::string name = config::BenchConfig{}.lcm_name;                 ///< prefix of the LCM channels
  bool lcm = true;                                                   ///< false: --no-lcm
  int cpu = static_cast<int>(config::BenchConfig{}.loop.plant.cpu);  ///< pin the loop; -1 = no
  /// SCHED_FIFO priority of the loop (real time); 0 = no
  int priority = static_cast<int>(config::BenchConfig{}.loop.plant.priority);
  bool require_rt = config::BenchConfig{}.loop.plant.require_rt;  ///< refuse a refused RT set-up
  double spin_us = config::BenchConfig{}.loop.plant.spin_us;      ///< lockstep: busy-poll [µs]
  bool shared_memory = config::BenchConfig{}.loop.plant.shared_memory;  ///< lockstep ring
  std::int64_t max_periods = 0;  ///< exit after this many periods; 0 = never
  bool quiet = false;            ///< no banner, no exit summary
  plant::IntegratorKind integrator = core::ValueOrAbort(
      plant::ParseIntegratorKind(config::BenchConfig{}.plant.integrator), "integrator default");
  std::vector<Injection> injections;  ///< --inject (socket transport only)

  /// The period the plant steps [s]: period_us / 1e6, the correctly rounded double (so 100 µs
  /// is exactly the 1e-4 the in-process scenario uses).
  double Period_s() const noexcept { return period_us / 1e6; }
  std::int64_t Period_ns() const noexcept;
  std::int64_t Watchdog_ns() const noexcept;
  /// The stall bound and limit the Hello announces [ns]: 0, 0 unless absorbing applies (the
  /// emulator socket in real time with stall_absorb_periods > 0).
  std::int64_t StallAbsorb_ns() const noexcept;
  std::int64_t StallLimit_ns() const noexcept;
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

/// Checks what the configuration's ranges cannot: the rules across keys, the plant model, the
/// RT request against this machine. Valid (empty), or the configuration key it refers to and
/// the problem.
core::Invalid ValidatePlantAppOptions(const PlantAppOptions& o);

/// The plant the options describe: motor, load, noise (kSnr at snr_db, or kNone), seed.
plant::PlantConfig MakePlantConfig(const PlantAppOptions& o);

/// Applies --cpu / --priority (real time only; memory locked with a priority) to the calling
/// thread, the plant loop of either transport. A partial refusal is a warning on stderr; under
/// --require-rt it is printed as an error and false is returned. Start-up only.
bool SetUpPlantLoopThread(const PlantAppOptions& o);

/// One line describing the set-up, for the start banner.
std::string DescribeOptions(const PlantAppOptions& o);

}  // namespace bldc::plant::app
