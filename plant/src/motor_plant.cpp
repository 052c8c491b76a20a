#include "bldc/plant/motor_plant.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace bldc::plant {
namespace {

constexpr int kTheta = 4;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Load-step times closer than this fraction of a period to a segment end are taken at that
// end: the accumulated time base is not more accurate than that.
constexpr double kStepTimeResolution = 1e-9;

const PlantConfig& Validated(const PlantConfig& c) {
  if (auto msg = ValidatePlantConfig(c); !msg.empty()) {
    throw std::invalid_argument("PlantConfig: " + msg);
  }
  return c;
}

Tolerances MakeTolerances(const PlantConfig& c, int n) {
  return Tolerances{c.rtol, std::vector<double>(static_cast<std::size_t>(n), c.atol)};
}

// Takes whole revolutions out of θ so that it stays in [−π, π]; e(θ) is 2π-periodic.
void WrapAngle(double& theta_rad, std::int64_t& turns) noexcept {
  if (std::abs(theta_rad) <= std::numbers::pi) return;
  const double n = std::nearbyint(theta_rad / kTwoPi);
  theta_rad -= n * kTwoPi;
  turns += static_cast<std::int64_t>(n);
}

}  // namespace

std::string ValidatePlantConfig(const PlantConfig& c) {
  std::ostringstream os;
  if (auto msg = core::ValidateMotorParams(c.params); !msg.empty()) return "params." + msg;
  if (auto msg = ValidateLoadProfile(c.load); !msg.empty()) return msg;
  if (auto msg = ValidateNoiseConfig(c.noise); !msg.empty()) return msg;
  const std::pair<const char*, double> initial[] = {
      {"initial.i_A[0]", c.initial.i_A[0]},          {"initial.i_A[1]", c.initial.i_A[1]},
      {"initial.i_A[2]", c.initial.i_A[2]},          {"initial.omega_rad_s", c.initial.omega_rad_s},
      {"initial.theta_rad", c.initial.theta_rad}};
  for (const auto& [name, v] : initial) {
    if (!std::isfinite(v)) {
      os << name << " must be finite, got " << v;
      return os.str();
    }
  }
  if (!(std::isfinite(c.rtol) && c.rtol > 0.0 && c.rtol < 1.0)) {
    os << "rtol must be finite and in (0, 1), got " << c.rtol;
    return os.str();
  }
  if (!(std::isfinite(c.atol) && c.atol > 0.0)) {
    os << "atol must be finite and > 0, got " << c.atol;
    return os.str();
  }
  if (c.lock_rotor && c.initial.omega_rad_s != 0.0) {
    os << "initial.omega_rad_s must be 0 with lock_rotor, got " << c.initial.omega_rad_s;
    return os.str();
  }
  return {};
}

MotorPlant::MotorPlant(const PlantConfig& config)
    : config_(Validated(config)),
      noise_(config.noise),
      ode_(std::make_unique<MotorOde>(config.params, config.lock_rotor, config.track_energy)),
      n_(ode_->Size()),
      x_{config.initial.i_A[0], config.initial.i_A[1], config.initial.i_A[2],
         config.initial.omega_rad_s, config.initial.theta_rad},
      integrator_(*ode_, std::span<const double>(x_.data(), static_cast<std::size_t>(n_)),
                  MakeTolerances(config, n_)) {
  WrapAngle(x_[kTheta], turns_);
}

Status MotorPlant::Step(const core::PhaseArray& u_V, double period_s) noexcept {
  if (!(std::isfinite(period_s) && period_s > 0.0)) return Status::kInvalidInput;
  for (const double u : u_V) {
    if (!std::isfinite(u)) return Status::kInvalidInput;
  }
  // Work on copies and commit at the end, so that a failed step leaves the plant unchanged.
  StateArray x = x_;
  std::int64_t turns = turns_;
  WrapAngle(x[kTheta], turns);
  const std::span<double> xs(x.data(), static_cast<std::size_t>(n_));

  const double t_end_s = t_s_ + period_s;
  const double resolution_s = kStepTimeResolution * period_s;
  double t_s = t_s_;
  for (;;) {
    // Torque on [t_s, segment end): steps within the resolution after t_s count as at t_s.
    const double t_probe_s = t_s + resolution_s;
    const double t_next_step_s = config_.load.NextStepAfter(t_probe_s);
    const double t_seg_end_s = t_next_step_s < t_end_s - resolution_s ? t_next_step_s : t_end_s;
    ode_->SetInputs(u_V, config_.load.TorqueAt(t_probe_s));
    if (const Status s = integrator_.Reinit(t_s, xs); s != Status::kOk) return s;
    if (const Status s = integrator_.AdvanceTo(t_seg_end_s); s != Status::kOk) return s;
    const std::span<const double> reached = integrator_.State();
    std::copy(reached.begin(), reached.end(), xs.begin());
    if (t_seg_end_s == t_end_s) break;
    t_s = t_seg_end_s;
  }
  x_ = x;
  turns_ = turns;
  t_s_ = t_end_s;
  return Status::kOk;
}

core::MotorState MotorPlant::TrueState() const noexcept {
  return core::MotorState{{x_[0], x_[1], x_[2]},
                          x_[3],
                          static_cast<double>(turns_) * kTwoPi + x_[kTheta]};
}

core::Measurement MotorPlant::Sample() noexcept { return noise_.Apply(t_s_, TrueState()); }

void MotorPlant::RestartNoiseStatistics() noexcept { noise_.RestartStatistics(); }

std::optional<EnergyLedger> MotorPlant::Energy() const noexcept {
  if (!config_.track_energy) return std::nullopt;
  return EnergyLedger{x_[MotorOde::kInputEnergy], x_[MotorOde::kCopperEnergy],
                      x_[MotorOde::kLoadEnergy]};
}

}  // namespace bldc::plant
