#include "sim/material.h"

#include <cmath>
#include <sstream>

#include "sim/core.h"

namespace qs {

namespace {
void refuse(std::string_view where, std::string_view key, double value, const std::string& allowed) {
  refuse_range(std::string(where) + ": " + std::string(key), value, allowed);
}
}  // namespace

void validate_material(const Material& m, std::string_view where, bool needs_density) {
  if (!(m.E > 0) || !std::isfinite(m.E)) refuse(where, "E", m.E, "E > 0 (Pa)");
  if (!(m.nu > -1.0 && m.nu < 0.5)) refuse(where, "nu", m.nu, "-1 < nu < 0.5");
  if (needs_density && (!(m.rho > 0) || !std::isfinite(m.rho))) refuse(where, "rho", m.rho, "rho > 0 (kg/m^3)");
  if (!(m.restitution > 0 && m.restitution <= 1)) refuse(where, "restitution", m.restitution, "0 < e <= 1");
  if (!(m.friction >= 0) || !std::isfinite(m.friction)) refuse(where, "friction", m.friction, "mu >= 0");
  if (!(m.rolling_friction >= 0) || !std::isfinite(m.rolling_friction))
    refuse(where, "rolling_friction", m.rolling_friction, "mu_r >= 0");
}

double effective_modulus(const Material& a, const Material& b) {
  return 1.0 / ((1 - a.nu * a.nu) / a.E + (1 - b.nu * b.nu) / b.E);
}

double effective_shear_modulus(const Material& a, const Material& b) {
  const double Ga = a.E / (2 * (1 + a.nu)), Gb = b.E / (2 * (1 + b.nu));
  return 1.0 / ((2 - a.nu) / Ga + (2 - b.nu) / Gb);
}

}  // namespace qs
