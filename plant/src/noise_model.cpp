#include "bldc/plant/noise_model.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace bldc::plant {
namespace {
std::string CheckNonNegative(const char* name, double v) {
  if (std::isfinite(v) && v >= 0.0) return {};
  std::ostringstream os;
  os << "noise." << name << " must be finite and >= 0, got " << v;
  return os.str();
}
}  // namespace

std::string ValidateNoiseConfig(const NoiseConfig& c) {
  switch (c.mode) {
    case NoiseMode::kNone:
    case NoiseMode::kAbsolute:
    case NoiseMode::kSnr:
      break;
    default: {
      std::ostringstream os;
      os << "noise.mode must be kNone, kAbsolute or kSnr, got " << static_cast<int>(c.mode);
      return os.str();
    }
  }
  if (auto m = CheckNonNegative("sigma_i_A", c.sigma_i_A); !m.empty()) return m;
  if (auto m = CheckNonNegative("sigma_omega_rad_s", c.sigma_omega_rad_s); !m.empty()) return m;
  if (auto m = CheckNonNegative("sigma_theta_rad", c.sigma_theta_rad); !m.empty()) return m;
  if (c.encoder_counts_per_rev < 0 || c.encoder_counts_per_rev > (std::int64_t{1} << 24)) {
    std::ostringstream os;
    os << "noise.encoder_counts_per_rev must be 0 (exact) or in [1, 2^24], got "
       << c.encoder_counts_per_rev;
    return os.str();
  }
  if (!std::isfinite(c.snr_db)) {
    std::ostringstream os;
    os << "noise.snr_db must be finite, got " << c.snr_db;
    return os.str();
  }
  return {};
}

NoiseModel::NoiseModel(const NoiseConfig& config) : config_(config), engine_(config.seed) {
  if (auto msg = ValidateNoiseConfig(config); !msg.empty()) throw std::invalid_argument(msg);
  inv_amplitude_ratio_ = std::pow(10.0, -config.snr_db / 20.0);
  if (config.encoder_counts_per_rev > 0) {
    count_rad_ = 2.0 * std::numbers::pi / static_cast<double>(config.encoder_counts_per_rev);
  }
}

double NoiseModel::Encoder(double theta_rad) const noexcept {
  return count_rad_ > 0.0 ? std::floor(theta_rad / count_rad_) * count_rad_ : theta_rad;
}

void NoiseModel::RestartStatistics() noexcept {
  sum_sq_i_A2_ = {0.0, 0.0, 0.0};
  sum_sq_omega_ = 0.0;
  samples_ = 0;
}

void NoiseModel::Reseed(std::uint64_t seed) noexcept {
  engine_.seed(seed);
  normal_.reset();  // drop a cached second value of the pair-generating algorithm
  RestartStatistics();
}

core::Measurement NoiseModel::Apply(double t_s, const core::MotorState& truth) noexcept {
  core::Measurement m{t_s, truth.i_A, truth.omega_rad_s, Encoder(truth.theta_rad)};
  if (config_.mode == NoiseMode::kNone) return m;

  if (config_.mode == NoiseMode::kAbsolute) {
    last_sigma_i_A_ = {config_.sigma_i_A, config_.sigma_i_A, config_.sigma_i_A};
    last_sigma_omega_rad_s_ = config_.sigma_omega_rad_s;
  } else {
    ++samples_;
    const double inv_n = 1.0 / static_cast<double>(samples_);
    for (std::size_t k = 0; k < 3; ++k) {
      sum_sq_i_A2_[k] += truth.i_A[k] * truth.i_A[k];
      last_sigma_i_A_[k] = std::sqrt(sum_sq_i_A2_[k] * inv_n) * inv_amplitude_ratio_;
    }
    sum_sq_omega_ += truth.omega_rad_s * truth.omega_rad_s;
    last_sigma_omega_rad_s_ = std::sqrt(sum_sq_omega_ * inv_n) * inv_amplitude_ratio_;
  }
  for (std::size_t k = 0; k < 3; ++k) m.i_A[k] += last_sigma_i_A_[k] * normal_(engine_);
  m.omega_rad_s += last_sigma_omega_rad_s_ * normal_(engine_);
  m.theta_rad = Encoder(truth.theta_rad + config_.sigma_theta_rad * normal_(engine_));
  return m;
}

}  // namespace bldc::plant
