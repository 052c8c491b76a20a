#include "bldc/core/gpi_gains.hpp"

#include <cmath>
#include <sstream>

namespace bldc::core {

Invalid ValidateDamping(const char* what, double zeta, double omega_n_rad_s) {
  if (!(std::isfinite(zeta) && zeta > 0.0)) {
    return Refuse(std::string(what) + ".zeta", "must be > 0, got ", zeta);
  }
  if (!(std::isfinite(omega_n_rad_s) && omega_n_rad_s > 0.0)) {
    return Refuse(std::string(what) + ".omega_n_rad_s", "must be > 0, got ", omega_n_rad_s);
  }
  return {};
}

}  // namespace bldc::core
