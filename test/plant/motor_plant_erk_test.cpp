// MotorPlant with IntegratorKind::kArkodeErk: checked against the CVODE plant at tight
// tolerances (the reference), on the paper's open-loop identification input and on the
// voltages the drive applies in closed loop, plus the closed-form and conservation checks the
// CVODE plant passes.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "bldc/core/control_core.hpp"
#include "bldc/core/motor_model.hpp"
#include "bldc/core/phase_profiles.hpp"
#include "bldc/plant/motor_plant.hpp"

namespace bldc::plant::erk_test {
namespace {

constexpr double kPeriod_s = 1e-4;  // the drive's 10 kHz control period

// The paper's identification input uk = 70·e(600·t − (k−1)·2π/3), 50 ms.
std::vector<core::PhaseArray> PaperExcitation_V() {
  std::vector<core::PhaseArray> u(500);
  for (std::size_t n = 0; n < u.size(); ++n) {
    const double t_s = static_cast<double>(n) * kPeriod_s;
    for (std::size_t k = 0; k < 3; ++k) {
      u[n][k] = 70.0 * core::BackEmfShape(600.0 * t_s - core::kPhaseShift_rad[k]);
    }
  }
  return u;
}

PlantConfig Reference() {
  PlantConfig c;
  c.load.constant_Nm = 0.01;
  c.rtol = 1e-12;
  c.atol = 1e-12;
  return c;
}

PlantConfig Erk(PlantConfig c = Reference()) {
  c.integrator = IntegratorKind::kArkodeErk;
  c.rtol = kDefaultRtol;
  c.atol = kDefaultAtol;
  return c;
}

// The voltages ControlCore applies in closed loop with the reference plant: 50 ms of
// identification, then 0.35 s of control up the reference (to ~300 rad/s, past hundreds of
// corners of e(θ)).
std::vector<core::PhaseArray> ClosedLoop_V() {
  MotorPlant plant(Reference());
  core::ControlCore drive{core::ControlCoreConfig{}};
  std::vector<core::PhaseArray> u;
  drive.StartIdentification();
  for (int n = 0; n < 4000; ++n) {
    if (n == 500) {
      EXPECT_EQ(drive.StartControl(), core::PlausibilityStatus::kOk);
    }
    u.push_back(drive.Step(plant.Sample()));
    EXPECT_EQ(plant.Step(u.back(), kPeriod_s), Status::kOk);
  }
  return u;
}

struct Agreement {
  double max_di_over_rms = 0.0;  // max |Δik| / RMS(ik of the reference)
  double max_dw_over_rms = 0.0;  // max |Δω| / RMS(ω of the reference)
  double max_dtheta_rad = 0.0;
};

Agreement Compare(const std::vector<core::PhaseArray>& u, const PlantConfig& ref_config,
                  const PlantConfig& config) {
  MotorPlant reference(ref_config);
  MotorPlant plant(config);
  double sum_sq_i = 0.0, sum_sq_w = 0.0, max_di = 0.0, max_dw = 0.0;
  Agreement a;
  for (const core::PhaseArray& v : u) {
    EXPECT_EQ(reference.Step(v, kPeriod_s), Status::kOk);
    EXPECT_EQ(plant.Step(v, kPeriod_s), Status::kOk);
    const core::MotorState r = reference.TrueState();
    const core::MotorState s = plant.TrueState();
    for (std::size_t k = 0; k < 3; ++k) {
      sum_sq_i += r.i_A[k] * r.i_A[k];
      max_di = std::max(max_di, std::abs(s.i_A[k] - r.i_A[k]));
    }
    sum_sq_w += r.omega_rad_s * r.omega_rad_s;
    max_dw = std::max(max_dw, std::abs(s.omega_rad_s - r.omega_rad_s));
    a.max_dtheta_rad = std::max(a.max_dtheta_rad, std::abs(s.theta_rad - r.theta_rad));
  }
  const double n = static_cast<double>(u.size());
  a.max_di_over_rms = max_di / std::sqrt(sum_sq_i / (3.0 * n));
  a.max_dw_over_rms = max_dw / std::sqrt(sum_sq_w / n);
  return a;
}

TEST(ErkMotorPlant, MatchesTheTightCvodeReferenceOnThePapersIdentificationInput) {
  const Agreement a = Compare(PaperExcitation_V(), Reference(), Erk());
  // Measured ~1e-8; CVODE at its default tolerances: ~7e-6.
  EXPECT_LT(a.max_di_over_rms, 1e-5);
  EXPECT_LT(a.max_dw_over_rms, 1e-5);
  EXPECT_LT(a.max_dtheta_rad, 1e-7);
}

TEST(ErkMotorPlant, MatchesTheTightCvodeReferenceOnTheDrivesClosedLoopVoltages) {
  const Agreement a = Compare(ClosedLoop_V(), Reference(), Erk());
  // Measured ~5e-8. Without the step boundaries at the corners of e(θ): 2e-5 to 7e-5 (CVODE
  // at its default tolerances: 5e-5).
  EXPECT_LT(a.max_di_over_rms, 1e-5);
  EXPECT_LT(a.max_dw_over_rms, 1e-5);
  EXPECT_LT(a.max_dtheta_rad, 1e-6);
}

TEST(ErkMotorPlant, GivesTheSameClosedLoopIdentificationAsTheReferencePlant) {
  const auto identify = [](const PlantConfig& c) {
    MotorPlant plant(c);
    core::ControlCore drive{core::ControlCoreConfig{}};
    drive.StartIdentification();
    for (int n = 0; n < 500; ++n) {
      EXPECT_EQ(plant.Step(drive.Step(plant.Sample()), kPeriod_s), Status::kOk);
    }
    EXPECT_EQ(drive.StartControl(), core::PlausibilityStatus::kOk);
    return drive.estimate().params;
  };
  const core::MotorParams ref = identify(Reference());
  const core::MotorParams erk = identify(Erk());
  // The identifier needs plant errors ≪ 1e-3 relative; measured ~1e-9.
  EXPECT_NEAR(erk.Rs_Ohm / ref.Rs_Ohm, 1.0, 1e-6);
  EXPECT_NEAR(erk.L_H / ref.L_H, 1.0, 1e-6);
  EXPECT_NEAR(erk.ep_Nm_A / ref.ep_Nm_A, 1.0, 1e-6);
  EXPECT_NEAR(erk.J_kgm2 / ref.J_kgm2, 1.0, 1e-6);
}

TEST(ErkMotorPlant, TakesAboutOneStepPerPeriodWithoutEverCallingTheJacobian) {
  const std::vector<core::PhaseArray> u = PaperExcitation_V();
  MotorPlant erk(Erk());
  PlantConfig cvode_config = Reference();
  cvode_config.rtol = kDefaultRtol;
  cvode_config.atol = kDefaultAtol;
  MotorPlant bdf(cvode_config);
  for (const core::PhaseArray& v : u) {
    ASSERT_EQ(erk.Step(v, kPeriod_s), Status::kOk);
    ASSERT_EQ(bdf.Step(v, kPeriod_s), Status::kOk);
  }
  const double periods = static_cast<double>(u.size());
  const IntegratorCounters e = erk.Counters();
  const IntegratorCounters b = bdf.Counters();
  // Measured: ERK 1.03 steps and 8.2 RHS per period; BDF ~19 steps and ~30 RHS.
  EXPECT_LT(static_cast<double>(e.steps) / periods, 1.5);
  EXPECT_LT(static_cast<double>(e.rhs_evals) / periods, 12.0);
  EXPECT_GT(b.rhs_evals, 2 * e.rhs_evals);
  EXPECT_EQ(e.jac_evals, 0);
  EXPECT_EQ(e.reinits, static_cast<long>(u.size()));
  EXPECT_EQ(erk.LastIntegratorFlag(), 0);
}

TEST(ErkMotorPlant, ConservesEnergyToNearRoundOffAtTightTolerances) {
  PlantConfig c;
  c.integrator = IntegratorKind::kArkodeErk;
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
  ASSERT_GT(throughput_J, 1.0);
  EXPECT_LT(std::abs(stored_change_J - balance_J) / throughput_J, 1e-8)
      << "ΔE = " << stored_change_J << " J, ∫(P_in − P_cu − P_load) = " << balance_J
      << " J, throughput " << throughput_J << " J";
}

TEST(ErkMotorPlant, ConservesEnergyAtItsDefaultTolerancesInClosedLoop) {
  PlantConfig c = Erk();
  c.track_energy = true;
  MotorPlant plant(c);
  const double e0_J = core::StoredEnergy_J(c.params, plant.TrueState());
  for (const core::PhaseArray& v : ClosedLoop_V()) ASSERT_EQ(plant.Step(v, kPeriod_s), Status::kOk);
  const EnergyLedger ledger = plant.Energy().value();
  const double stored_change_J = core::StoredEnergy_J(c.params, plant.TrueState()) - e0_J;
  const double balance_J = ledger.input_J - ledger.copper_loss_J - ledger.load_J;
  const double throughput_J =
      std::abs(ledger.input_J) + ledger.copper_loss_J + std::abs(ledger.load_J);
  ASSERT_GT(throughput_J, 1.0);
  EXPECT_LT(std::abs(stored_change_J - balance_J) / throughput_J, 1e-6);
}

TEST(ErkMotorPlant, LockedRotorPhaseCurrentFollowsTheRlStepResponse) {
  PlantConfig c = Erk();
  c.load = {};
  c.lock_rotor = true;
  c.initial.theta_rad = 0.7;
  MotorPlant plant(c);
  constexpr double kU_V = 10.0;
  const double i_final_A = kU_V / c.params.Rs_Ohm;
  const double tau_s = c.params.L_H / c.params.Rs_Ohm;
  double max_error_A = 0.0;
  for (int n = 1; n <= 250; ++n) {
    ASSERT_EQ(plant.Step({kU_V, 0.0, 0.0}, kPeriod_s), Status::kOk);
    const double t_s = plant.Time_s();
    const core::MotorState s = plant.TrueState();
    const double expected_A = i_final_A * (1.0 - std::exp(-t_s / tau_s));
    max_error_A = std::max(max_error_A, std::abs(s.i_A[0] - expected_A));
    ASSERT_EQ(s.i_A[1], 0.0);
    ASSERT_EQ(s.omega_rad_s, 0.0);
    ASSERT_EQ(s.theta_rad, 0.7);
  }
  EXPECT_LT(max_error_A, 2e-5 * i_final_A) << "max error " << max_error_A << " A";
}

// With ep → 0 the electrical and mechanical parts decouple: ω(t) = ω0 − ∫τL/J exactly.
PlantConfig DecoupledRotor() {
  PlantConfig c;
  c.integrator = IntegratorKind::kArkodeErk;
  c.params.ep_Nm_A = 1e-12;
  c.rtol = 1e-10;
  c.atol = 1e-12;
  return c;
}

TEST(ErkMotorPlant, AppliesALoadStepAtItsTimeInsideAPeriod) {
  PlantConfig c = DecoupledRotor();
  constexpr double kStep_s = 0.00123;
  constexpr double kTau_Nm = 0.01;
  c.load.steps = {{kStep_s, kTau_Nm}};
  MotorPlant plant(c);
  for (int n = 0; n < 30; ++n) {
    ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, kPeriod_s), Status::kOk);
    const double t_s = plant.Time_s();
    const double expected = -kTau_Nm / c.params.J_kgm2 * std::max(0.0, t_s - kStep_s);
    ASSERT_NEAR(plant.TrueState().omega_rad_s, expected, 1e-9) << "t = " << t_s;
  }
}

TEST(ErkMotorPlant, KeepsTheAngleUnwrappedAcrossManyCornersAndRevolutions) {
  // 300 rad/s passes a corner of e(θ) every ~35 periods, 30 krad/s ~3 per period and
  // 300 krad/s ~30 (beyond the split limit): each segment must still end exactly on time.
  for (const double omega_rad_s : {300.0, 3e4, 3e5}) {
    PlantConfig c = DecoupledRotor();
    c.initial.omega_rad_s = omega_rad_s;
    c.initial.theta_rad = -2.0;
    MotorPlant plant(c);
    double previous_rad = c.initial.theta_rad;
    for (int n = 0; n < 2000; ++n) {
      ASSERT_EQ(plant.Step({0.0, 0.0, 0.0}, kPeriod_s), Status::kOk);
      const double theta_rad = plant.TrueState().theta_rad;
      ASSERT_NEAR(theta_rad - previous_rad, omega_rad_s * kPeriod_s, 1e-9 * omega_rad_s / 300.0)
          << "ω = " << omega_rad_s << ", period " << n;
      previous_rad = theta_rad;
    }
    EXPECT_NEAR(plant.TrueState().theta_rad, -2.0 + omega_rad_s * plant.Time_s(),
                1e-8 * omega_rad_s / 300.0);
  }
}

TEST(ErkMotorPlant, RejectsABadStepAndKeepsItsState) {
  MotorPlant plant(Erk());
  ASSERT_EQ(plant.Step({10.0, 0.0, -10.0}, kPeriod_s), Status::kOk);
  const core::MotorState before = plant.TrueState();
  EXPECT_EQ(plant.Step({std::nan(""), 0.0, 0.0}, kPeriod_s), Status::kInvalidInput);
  EXPECT_EQ(plant.Step({0.0, 0.0, 0.0}, 0.0), Status::kInvalidInput);
  EXPECT_EQ(plant.Time_s(), kPeriod_s);
  EXPECT_EQ(plant.TrueState().i_A, before.i_A);
}

TEST(IntegratorKind, ParsesItsNamesAndRejectsOthers) {
  EXPECT_EQ(ParseIntegratorKind("cvode"), IntegratorKind::kCvodeBdf);
  EXPECT_EQ(ParseIntegratorKind("arkode-erk"), IntegratorKind::kArkodeErk);
  EXPECT_EQ(ParseIntegratorKind(""), std::nullopt);
  EXPECT_EQ(ParseIntegratorKind("CVODE"), std::nullopt);
  EXPECT_EQ(ParseIntegratorKind("arkode"), std::nullopt);
  for (const IntegratorKind k : {IntegratorKind::kCvodeBdf, IntegratorKind::kArkodeErk}) {
    EXPECT_EQ(ParseIntegratorKind(ToString(k)), k);
  }
  EXPECT_STREQ(ToString(static_cast<IntegratorKind>(42)), "unknown");
  EXPECT_EQ(PlantConfig{}.integrator, IntegratorKind::kCvodeBdf);  // CVODE stays the default
}

TEST(IntegratorKind, AnUnknownKindIsRejectedWithAMessageNamingTheField) {
  PlantConfig c;
  c.integrator = static_cast<IntegratorKind>(7);
  const std::string msg = ValidatePlantConfig(c);
  EXPECT_NE(msg.find("integrator"), std::string::npos) << msg;
  EXPECT_NE(msg.find('7'), std::string::npos) << msg;
  EXPECT_THROW(MotorPlant plant(c), std::invalid_argument);
  c.integrator = IntegratorKind::kArkodeErk;
  EXPECT_EQ(ValidatePlantConfig(c), "");
}

}  // namespace
}  // namespace bldc::plant::erk_test
