#include "bldc/core/gpi_gains.hpp"

#include <cmath>
#include <sstream>

namespace bldc::core {

std::string ValidateDamping(const char* what, double zeta, double omega_n_rad_s) {
  std::ostringstream os;
  if (!(std::isfinite(zeta) && zeta > 0.0)) {
    os << what << ".zeta must be > 0, got " << zeta;
  } else if (!(std::isfinite(omega_n_rad_s) && omega_n_rad_s > 0.0)) {
    os << what << ".omega_n_rad_s must be > 0, got " << omega_n_rad_s;
  }
  return os.str();
}

}  // namespace bldc::core
