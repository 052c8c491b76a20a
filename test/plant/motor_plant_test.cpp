#include "bldc/plant/motor_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "bldc/core/motor_model.hpp"
#include "bldc/core/phase_profiles.hpp"

namespace bldc::plant {
namespace {

constexpr double kPeriod_s = 1e-4;  // the drive's 10 kHz control period
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The paper's identification input uk = 70·e(600·t − (k−1)·2π/3), sampled at the period start.
core::PhaseArray PaperExcitation_V(double t_s) {
  core::PhaseArray u{};
  for (std::size_t k = 0; k < 3; ++k) {
    u[k] = 70.0 * core::BackEmfShape(600.0 * t_s - core::kPhaseShift_rad[k]);
  }
  return u;
}

std::string ConfigError(const PlantConfig& c) {
  try {
    MotorPlant plant(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(MotorPlant, ConservesEnergyToNearRoundOff) {
  PlantConfig c;
  c.load.constant_Nm = 0.01;
  c.load.steps = {{0.0123, 0.02}, {0.0371, -0.05}};
  c.initial.i_A = {1.0, -0.5, 0.2};
  c.initial.omega_rad_s = 50.0;
  c.initial.theta_rad = 0.3;
  c.rtol = 1e-11;
  c.atol = 1e-11;
  c.track_energy = true;
  MotorPlant plant(c);
  const double e0_J = core::StoredEnergy_J(c.params, plant.TrueState());

  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> volts(-40.0, 40.0);
  for (int n = 0; n < 500; ++n) {
    const core::PhaseArray u{volts(rng), volts(rng), volts(rng)};
    ASSERT_EQ(plant.Step(u, kPeriod_s), Status::kOk) << "period " << n;
  }
  const EnergyLedger ledger = plant.Energy().value();
  const double stored_change_J = core::StoredEnergy_J(c.params, plant.TrueState()) - e0_J;
  const double balance_J = ledger.input_J - ledger.copper_loss_J - ledger.load_J;
  const double throughput_J =
      std::abs(ledger.input_J) + ledger.copper_loss_J + std::abs(ledger.load_J);
  ASSERT_GT(throughput_J, 1.0);  // the test must move real energy
  EXPECT_LT(std::abs(stored_change_J - balance_J) / throughput_J, 1e-8)
      << "ΔE = " << stored_change_J << " J, ∫(P_in − P_cu − P_load) = " << balance_J
      << " J, throughput " << throughput_J << " J";
}

TEST(MotorPlant, LockedRotorPhaseCurrentFollowsTheRlStepResponse) {
  PlantConfig c;
  c.lock_rotor = true;
  c.initial.theta_rad = 0.7;
  MotorPlant plant(c);
  constexpr double kU_V = 10.0;
  const double i_final_A = kU_V / c.params.Rs_Ohm;
  const double tau_s = c.params.L_H / c.params.Rs_Ohm;
  double max_error_A = 0.0;
  for (int n = 1; n <= 250; ++n) {  // 25 ms ≈ 6 time constants
    ASSERT_EQ(plant.Step({kU_V, 0.0, 0.0}, kPeriod_s), Status::kOk);
    const double t_s = plant.Time_s();
    const core::MotorState s = plant.TrueState();
    const double expected_A = i_final_A * (1.0 - std::exp(-t_s / tau_s));
    max_error_A = std::max(max_error_A, std::abs(s.i_A[0] - expected_A));
    ASSERT_EQ(s.i_A[1], 0.0);
    ASSERT_EQ(s.i_A[2], 0.0);
    ASSERT_EQ(s.omega_rad_s, 0.0);
    ASSERT_EQ(s.theta_rad, 0.7);
  }
  // At the default tolerances the error is ~9 ppm of the final current (1e-11: ~3e-9).
  EXPECT_LT(max_error_A, 2e-5 * i_final_A) << "max error " << max_error_A << " A";
}

TEST(MotorPlant, MatchesATightToleranceReferenceAtDefaultTolerances) {
  PlantConfig fine;
  fine.load.constant_Nm = 0.01;
  fine.rtol = 1e-12;
  fine.atol = 1e-12;
  PlantConfig dflt = fine;
  dflt.rtol = kDefaultRtol;
  dflt.atol = kDefaultAtol;
  MotorPlant reference(fine);
  MotorPlant plant(dflt);
  double sum_sq_i = 0.0, sum_sq_w = 0.0, max_di = 0.0, max_dw = 0.0;
  const int periods = 500;  // the paper's 50 ms identification stage
  for (int n = 0; n < periods; ++n) {
    const core::PhaseArray u = PaperExcitation_V(plant.Time_s());
    ASSERT_EQ(reference.Step(u, kPeriod_s), Status::kOk);
    ASSERT_EQ(plant.Step(u, kPeriod_s), Status::kOk);
    const core::MotorState r = reference.TrueState();
    const core::MotorState s = plant.TrueState();
    for (std::size_t k = 0; k < 3; ++k) {
      sum_sq_i += r.i_A[k] * r.i_A[k];
      max_di = std::max(max_di, std::abs(s.i_A[k] - r.i_A[k]));
    }
    sum_sq_w += r.omega_rad_s * r.omega_rad_s;
    max_dw = std::max(max_dw, std::abs(s.omega_rad_s - r.omega_rad_s));
  }
  const double rms_i = std::sqrt(sum_sq_i / (3.0 * periods));
  const double rms_w = std::sqrt(sum_sq_w / periods);
  // "Well below 0.1 %": the identifier needs the data to satisfy the model much better than that.
  EXPECT_LT(max_di / rms_i, 1e-4) << "max |Δi| " << max_di << " A, RMS " << rms_i << " A";
  EXPECT_LT(max_dw / rms_w, 1e-4) << "max |Δω| " << max_dw << " rad/s, RMS " << rms_w;
}

// With ep → 0 the electrical and mechanical parts decouple: ω(t) = ω0 − ∫τL/J exactly.
PlantConfig DecoupledRotor() {
  PlantConfig c;
  c.params.ep_Nm_A = 1e-12;
  c.initial.omega_rad_s = 0.0;
  c.rtol = 1e-10;
  c.atol = 1e-12;
  return c;
}

TEST(MotorPlant, AppliesALoadStepAtItsTimeInsideAPeriod) {
  PlantConfig c = DecoupledRotor();
  constexpr double kStep_s = 0.00123;  // 30 % into the 13th period
  constexpr double kTau_Nm = 0.01;
  c.load.steps = {{kStep_s, kTau_Nm}};
  MotorPlant plant(c);
  for (int n = 0; n < 30; ++n) {
    ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, kPeriod_s), Status::kOk);
    const double t_s = plant.Time_s();
    const double expected = -kTau_Nm / c.params.J_kgm2 * std::max(0.0, t_s - kStep_s);
    // Applying the step at a period boundary instead would be off by up to τ/J·Ts = 5 rad/s.
    ASSERT_NEAR(plant.TrueState().omega_rad_s, expected, 1e-9) << "t = " << t_s;
    EXPECT_DOUBLE_EQ(plant.LoadTorque_Nm(), t_s >= kStep_s ? kTau_Nm : 0.0);
  }
}

TEST(MotorPlant, AppliesALoadStepOnAPeriodBoundaryFromThatBoundary) {
  PlantConfig c = DecoupledRotor();
  c.load.constant_Nm = 0.002;
  c.load.steps = {{10 * kPeriod_s, 0.01}, {10 * kPeriod_s, -0.004}, {15.5 * kPeriod_s, 0.001}};
  MotorPlant plant(c);
  for (int n = 0; n < 20; ++n) {
    ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, kPeriod_s), Status::kOk);
  }
  // ∫τL = 0.002·20Ts + 0.006·10Ts + 0.001·4.5Ts
  const double impulse_Nms = (0.002 * 20 + 0.006 * 10 + 0.001 * 4.5) * kPeriod_s;
  EXPECT_NEAR(plant.TrueState().omega_rad_s, -impulse_Nms / c.params.J_kgm2, 1e-9);
}

TEST(MotorPlant, KeepsTheAngleUnwrappedOverManyRevolutions) {
  PlantConfig c = DecoupledRotor();
  c.initial.omega_rad_s = 300.0;
  c.initial.theta_rad = -2.0;
  MotorPlant plant(c);
  double previous_rad = c.initial.theta_rad;
  for (int n = 0; n < 2000; ++n) {  // 0.2 s, ~10 revolutions
    ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, kPeriod_s), Status::kOk);
    const double theta_rad = plant.TrueState().theta_rad;
    ASSERT_NEAR(theta_rad - previous_rad, 300.0 * kPeriod_s, 1e-9);
    previous_rad = theta_rad;
  }
  EXPECT_NEAR(plant.TrueState().theta_rad, -2.0 + 300.0 * plant.Time_s(), 1e-8);
}

TEST(MotorPlant, RejectsABadConfigWithAMessageNamingTheField) {
  auto with = [](auto edit) {
    PlantConfig c;
    edit(c);
    return ConfigError(c);
  };
  auto contains = [](const std::string& s, const char* what) {
    return s.find(what) != std::string::npos;
  };
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.params.L_H = 0.0; }), "params.L_H");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.params.J_kgm2 = -1.0; }), "params.J_kgm2");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.rtol = 0.0; }), "rtol");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.atol = -1e-9; }), "atol");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.initial.omega_rad_s = kNaN; }),
               "initial.omega_rad_s");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.initial.i_A[2] = kInf; }), "initial.i_A[2]");
  EXPECT_PRED2(contains, with([](PlantConfig& c) {
                 c.lock_rotor = true;
                 c.initial.omega_rad_s = 10.0;
               }),
               "initial.omega_rad_s must be 0 with lock_rotor");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.noise.sigma_i_A = -0.1; }), "noise.sigma_i_A");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.noise.snr_db = kNaN; }), "noise.snr_db");
  EXPECT_PRED2(contains, with([](PlantConfig& c) {
                 c.load.steps = {{0.2, 0.01}, {0.1, 0.01}};
               }),
               "load.steps[1].t_s");
  EXPECT_PRED2(contains, with([](PlantConfig& c) { c.load.constant_Nm = kNaN; }),
               "load.constant_Nm");
  EXPECT_EQ(with([](PlantConfig&) {}), "no exception");
}

TEST(MotorPlant, RejectsABadStepAndKeepsItsState) {
  MotorPlant plant(PlantConfig{});
  ASSERT_EQ(plant.Step({10.0, 0.0, -10.0}, kPeriod_s), Status::kOk);
  const core::MotorState before = plant.TrueState();
  EXPECT_EQ(plant.Step({kNaN, 0.0, 0.0}, kPeriod_s), Status::kInvalidInput);
  EXPECT_EQ(plant.Step({0.0, 0.0, 0.0}, 0.0), Status::kInvalidInput);
  EXPECT_EQ(plant.Step({0.0, 0.0, 0.0}, -kPeriod_s), Status::kInvalidInput);
  EXPECT_EQ(plant.Step({0.0, 0.0, 0.0}, kInf), Status::kInvalidInput);
  EXPECT_EQ(plant.Time_s(), kPeriod_s);
  EXPECT_EQ(plant.TrueState().i_A, before.i_A);
  EXPECT_EQ(plant.TrueState().omega_rad_s, before.omega_rad_s);
}

TEST(MotorPlant, SamplesTheTrueStateWithoutNoiseAndCanBeMoved) {
  PlantConfig c;
  c.initial.i_A = {1.0, 2.0, 3.0};
  MotorPlant a(c);
  ASSERT_EQ(a.Step({5.0, -5.0, 0.0}, kPeriod_s), Status::kOk);
  MotorPlant plant(std::move(a));
  ASSERT_EQ(plant.Step({5.0, -5.0, 0.0}, kPeriod_s), Status::kOk);
  const core::Measurement m = plant.Sample();
  const core::MotorState s = plant.TrueState();
  EXPECT_EQ(m.t_s, plant.Time_s());
  EXPECT_EQ(m.i_A, s.i_A);
  EXPECT_EQ(m.omega_rad_s, s.omega_rad_s);
  EXPECT_EQ(m.theta_rad, s.theta_rad);
  EXPECT_FALSE(plant.Energy().has_value());
  EXPECT_EQ(plant.Counters().reinits, 2);
}

TEST(MotorPlant, SnrNoiseOnASteadyLockedRotorCurrentHasSigmaOfRmsOverTen) {
  PlantConfig c;
  c.lock_rotor = true;
  c.initial.i_A = {14.0, -7.0, 3.5};  // already at the steady state U/R below
  c.noise.mode = NoiseMode::kSnr;
  c.noise.snr_db = 20.0;
  c.noise.seed = 7;
  MotorPlant plant(c);
  const core::PhaseArray u_V{9.8, -4.9, 2.45};
  plant.RestartNoiseStatistics();
  const int samples = 10000;
  core::PhaseArray sum_sq{0.0, 0.0, 0.0};
  for (int n = 0; n < samples; ++n) {
    ASSERT_EQ(plant.Step(u_V, kPeriod_s), Status::kOk);
    const core::Measurement m = plant.Sample();
    const core::MotorState s = plant.TrueState();
    for (std::size_t k = 0; k < 3; ++k) sum_sq[k] += (m.i_A[k] - s.i_A[k]) * (m.i_A[k] - s.i_A[k]);
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const double sigma = std::sqrt(sum_sq[k] / samples);
    EXPECT_NEAR(sigma / (std::abs(c.initial.i_A[k]) / 10.0), 1.0, 0.03) << "phase " << k;
  }
}

// The paper's constant torque on an idle rotor at rest: 60 s of motor time.
MotorPlant IdleRotor(LoadActive active, const FrictionModel& friction = {}) {
  PlantConfig cfg;
  cfg.integrator = IntegratorKind::kArkodeErk;
  cfg.load.constant_Nm = 0.01;
  cfg.load.active = active;
  cfg.load.friction = friction;
  MotorPlant plant(cfg);
  plant.SetBridgeEnabled(false);
  return plant;
}

TEST(MotorPlant, ALoadActiveWhileDrivenLeavesAnIdleRotorAtRestForAMinuteAndActsOnceDriven) {
  MotorPlant plant = IdleRotor(LoadActive::kWhileDriven);
  for (int n = 0; n < 600'000; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
  EXPECT_EQ(plant.TrueState().omega_rad_s, 0.0);
  EXPECT_EQ(plant.TrueState().theta_rad, 0.0);
  EXPECT_EQ(plant.LoadTorque_Nm(), 0.0);
  // Driven (bridge closed, zero volts): the paper's torque acts at once and turns the rotor
  // backwards, against the braking of its own shorted back-EMF.
  plant.SetBridgeEnabled(true);
  EXPECT_EQ(plant.LoadTorque_Nm(), 0.01);
  for (int n = 0; n < 100; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
  EXPECT_LT(plant.TrueState().omega_rad_s, -0.01);
}

TEST(MotorPlant, TheSameLoadAlwaysActingSpinsAnIdleRotorBackwards) {
  MotorPlant plant = IdleRotor(LoadActive::kAlways);
  for (int n = 0; n < 10'000; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
  // −τL/J·t = −0.01/2e-4·1 s = −50 rad/s: the paper's eq. (4) with nothing to hold the rotor.
  EXPECT_NEAR(plant.TrueState().omega_rad_s, -50.0, 1e-6);
}

FrictionModel BenchFriction() {
  FrictionModel f;
  f.coulomb_Nm = 0.01;
  f.stiction_Nm = 0.02;
  f.stribeck_rad_s = 1.0;
  f.viscous_Nm_s = 1e-5;
  f.smoothing_rad_s = 0.01;
  return f;
}

TEST(MotorPlant, StictionAboveTheActiveTorqueHoldsAnIdleRotorToTheSmoothingCreep) {
  MotorPlant plant = IdleRotor(LoadActive::kAlways, BenchFriction());
  for (int n = 0; n < 100'000; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
  // τa = τs/2: the tanh model creeps at ωε·atanh(1/2) = 0.0055 rad/s, it does not run away.
  EXPECT_NEAR(plant.TrueState().omega_rad_s, -0.01 * std::atanh(0.5), 2e-4);
  EXPECT_GT(plant.TrueState().theta_rad, -0.1);   // 10 s of creep
  EXPECT_NEAR(plant.LoadTorque_Nm(), 0.0, 1e-6);  // friction balances the active torque
}

TEST(MotorPlant, CoulombFrictionBringsACoastingRotorToRestAndKeepsItThere) {
  for (const IntegratorKind kind : {IntegratorKind::kCvodeBdf, IntegratorKind::kArkodeErk}) {
    PlantConfig cfg;
    cfg.integrator = kind;
    cfg.initial.omega_rad_s = 100.0;
    cfg.load.friction = BenchFriction();
    MotorPlant plant(cfg);
    plant.SetBridgeEnabled(false);
    // Far above the Stribeck speed J·dω/dt = −τc − b·ω: ω(t) = (ω0 + τc/b)·exp(−b·t/J) − τc/b,
    // at rest after about 1.8 s.
    for (int n = 0; n < 15'000; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
    const double omega_1_5 = plant.TrueState().omega_rad_s;
    EXPECT_NEAR(omega_1_5, 1100.0 * std::exp(-1e-5 * 1.5 / 2e-4) - 1000.0, 1e-3) << ToString(kind);
    for (int n = 0; n < 15'000; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
    EXPECT_LT(std::abs(plant.TrueState().omega_rad_s), 1e-3) << ToString(kind);
    const double theta_s = plant.TrueState().theta_rad;
    for (int n = 0; n < 10'000; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
    EXPECT_NEAR(plant.TrueState().theta_rad, theta_s, 1e-3) << ToString(kind);
  }
}

TEST(MotorPlant, RejectsFrictionWithStictionBelowCoulombOrANonPositiveSmoothing) {
  PlantConfig cfg;
  cfg.load.friction.coulomb_Nm = 0.02;
  cfg.load.friction.stiction_Nm = 0.01;
  EXPECT_NE(ConfigError(cfg).find("stiction_Nm"), std::string::npos) << ConfigError(cfg);
  cfg.load.friction.stiction_Nm = 0.02;
  cfg.load.friction.smoothing_rad_s = 0.0;
  EXPECT_NE(ConfigError(cfg).find("smoothing_rad_s"), std::string::npos) << ConfigError(cfg);
  cfg.load.friction.smoothing_rad_s = 0.01;
  cfg.load.friction.viscous_Nm_s = -1.0;
  EXPECT_NE(ConfigError(cfg).find("viscous_Nm_s"), std::string::npos) << ConfigError(cfg);
}

}  // namespace
}  // namespace bldc::plant

namespace bldc::plant {
namespace {

TEST(MotorPlant, ADisabledBridgeOpensThePhasesSoTheSpinningRotorCoastsWithoutCurrent) {
  PlantConfig cfg;
  cfg.initial.omega_rad_s = 300.0;
  cfg.load.constant_Nm = 0.01;
  cfg.load.active = LoadActive::kAlways;  // the load acts on the coasting rotor too
  MotorPlant plant(cfg);
  // Zero voltage on a spinning rotor is a short circuit: the back-EMF drives large currents.
  for (int n = 0; n < 50; ++n) ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, 1e-4), Status::kOk);
  double peak = 0.0;
  for (double i : plant.TrueState().i_A) peak = std::max(peak, std::abs(i));
  EXPECT_GT(peak, 20.0);
  plant.SetBridgeEnabled(false);
  EXPECT_FALSE(plant.bridge_enabled());
  const double omega0 = plant.TrueState().omega_rad_s;
  for (int n = 0; n < 100; ++n) ASSERT_EQ(plant.Step({150.0, -150.0, 0.0}, 1e-4), Status::kOk);
  const core::MotorState s = plant.TrueState();
  for (double i : s.i_A) EXPECT_EQ(i, 0.0);
  // Only the load decelerates it: Δω = −τL/J·t = −0.01/2e-4·0.01 = −0.5 rad/s.
  EXPECT_NEAR(s.omega_rad_s - omega0, -0.5, 1e-6);
  plant.SetBridgeEnabled(true);
  ASSERT_EQ(plant.Step({50.0, 0.0, 0.0}, 1e-4), Status::kOk);
  EXPECT_GT(std::abs(plant.TrueState().i_A[0]), 0.1);
}

}  // namespace
}  // namespace bldc::plant
