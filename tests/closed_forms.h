#pragma once
// Expected values of the verification tests, written here from the literature and never taken
// from the simulator (sim/material.h, sim/timestep.h): a wrong rule in the simulator then moves
// only one side of a comparison. Each formula cites its source.
#include <cmath>
#include <numbers>

namespace qs::test::cf {

/// Effective Young's modulus of two elastic bodies in contact, 1/E* = (1 - nu1^2)/E1 +
/// (1 - nu2^2)/E2 [Johnson, Contact Mechanics (1985), eq. 4.22]. A rigid flat: E2 = infinity.
inline double E_star(double E1, double nu1, double E2, double nu2) {
  return 1.0 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2);
}

/// Effective shear modulus for the Mindlin tangential stiffness k_t = 8 G* a,
/// 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2 with G = E / (2 (1 + nu))
/// [Mindlin 1949; Johnson (1985) eq. 7.42 written with G*; Di Renzo & Di Maio 2004, eq. 11].
inline double G_star(double E1, double nu1, double E2, double nu2) {
  const double G1 = E1 / (2 * (1 + nu1)), G2 = E2 / (2 * (1 + nu2));
  return 1.0 / ((2 - nu1) / G1 + (2 - nu2) / G2);
}

/// Maximum compression of an elastic Hertz impact: energy balance 1/2 m* v^2 =
/// 8/15 E* sqrt(R*) delta^{5/2} [Johnson eq. 11.22].
inline double hertz_max_overlap(double meff, double Reff, double Eeff, double v) {
  return std::pow(15 * meff * v * v / (16 * Eeff * std::sqrt(Reff)), 0.4);
}

/// Static overlap under a load F: invert F = 4/3 E* sqrt(R*) delta^{3/2} [Johnson eq. 4.23].
/// Contact duration of an elastic Hertz impact at relative speed v [Johnson eq. 11.24]:
/// t_c = 2 (delta_max / v) int_0^1 dx / sqrt(1 - x^{5/2}) = 2.94328 delta_max / v, the integral
/// being (2/5) B(2/5, 1/2) = 1.47164; i.e. t_c = 2.868 (m*^2 / (R* E*^2 v))^{1/5}.
inline double hertz_duration(double meff, double Reff, double Eeff, double v) {
  return 2.94328 * hertz_max_overlap(meff, Reff, Eeff, v) / v;
}

inline double hertz_static_overlap(double F, double Reff, double Eeff) {
  return std::pow(3 * F / (4 * Eeff * std::sqrt(Reff)), 2.0 / 3.0);
}

inline double sphere_mass(double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; }

}  // namespace qs::test::cf
