#include "sim/material.h"

#include <cmath>
#include <sstream>

#include "sim/core.h"
#include "sim/ranges.h"

namespace qs {

void validate_material(const Material& m, std::string_view where, bool needs_density) {
  const std::string w(where);
  check_range(w + ": E", m.E, ranges::E);
  check_range(w + ": nu", m.nu, ranges::nu);
  if (needs_density) check_range(w + ": rho", m.rho, ranges::rho);
  check_range(w + ": restitution", m.restitution, ranges::restitution);
  check_range(w + ": friction", m.friction, ranges::friction);
  check_range(w + ": rolling_friction", m.rolling_friction, ranges::rolling_friction);
}

double mixed_friction(double a, double b) { return std::sqrt(a * b); }

double effective_modulus(const Material& a, const Material& b) {
  return 1.0 / ((1 - a.nu * a.nu) / a.E + (1 - b.nu * b.nu) / b.E);
}

double effective_shear_modulus(const Material& a, const Material& b) {
  const double Ga = a.E / (2 * (1 + a.nu)), Gb = b.E / (2 * (1 + b.nu));
  return 1.0 / ((2 - a.nu) / Ga + (2 - b.nu) / Gb);
}

}  // namespace qs
