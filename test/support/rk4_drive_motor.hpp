#pragma once
/// The paper's motor integrated by RK4 (rk4_motor.hpp) and sampled as the drive's state machine
/// reads a power stage: noise-free, fresh every 100 µs period, load 0.01 N·m.

#include "bldc/core/drive_state_machine.hpp"
#include "rk4_motor.hpp"

namespace bldc::test {

struct Rk4DriveMotor {
  core::MotorParams params = core::PaperMotor();
  core::MotorStateVector x{};
  double t_s = 0.0;
  core::CycleInput Fresh() const {
    const core::MotorState s = core::FromVector(x);
    return core::CycleInput{core::SampleStatus::kFresh,
                            core::Measurement{t_s, s.i_A, s.omega_rad_s, s.theta_rad}, 0};
  }
  /// A disabled power stage opens the phases: no current flows (the back-EMF of the paper's
  /// motor stays below the 200 V bus, so the free-wheeling diodes do not conduct).
  void Advance(const core::PhaseArray& u, bool power_enabled = true) {
    Rk4Advance(params, x, u, 0.01, 1e-4, 4);
    if (!power_enabled) x[0] = x[1] = x[2] = 0.0;
    t_s += 1e-4;
  }
};

}  // namespace bldc::test
