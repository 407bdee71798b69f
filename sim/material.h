#pragma once
// Materials and their pairwise mixing.
//
// Design note: each particle type (bed, intruder, ...) and each wall carries a Material. The
// contact between two materials uses coefficients mixed once, at set-up, into a PairCoeffs
// table indexed by the two material indices: effective moduli by the usual series rules, and
// geometric means for restitution and friction (the rule LAMMPS' pair granular uses). The
// damping coefficient alpha is not mixed: it is calibrated (restitution.h) so that a binary
// collision of the pair rebounds with exactly the mixed restitution e.

#include <numbers>
#include <string>
#include <string_view>

namespace qs {

struct Material {
  std::string name = "material";
  double E = 3.37e9;              // Young's modulus, Pa; > 0
  double nu = 0.15;               // Poisson ratio; in (-1, 0.5)
  double rho = 49.0;              // density, kg/m^3; > 0 (ignored for walls)
  double restitution = 0.5;       // normal coefficient of restitution; in (0, 1]
  double friction = 0.5;          // Coulomb sliding friction mu; >= 0
  double rolling_friction = 0.0;  // rolling resistance mu_r (dimensionless); >= 0
};

/// The mass of a sphere of radius r (m) and density rho (kg/m^3), kg: 4/3 pi r^3 rho. Every
/// particle is a sphere, in quasi-2D too (sim/core.h). Written once, in this order of operations
/// (the masses, and so every trajectory, are bitwise what they were).
inline double sphere_mass(double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; }

/// Throws ParameterError naming `where` (e.g. "material 'bed'") and the key if out of range.
void validate_material(const Material& m, std::string_view where, bool needs_density = true);

/// Effective Young's modulus E* = 1 / ((1-nu1^2)/E1 + (1-nu2^2)/E2)  [Johnson 1985, eq. 4.22].
/// The friction coefficient of a contact between materials of coefficients a and b: their
/// geometric mean (sliding and rolling alike); the pair coefficients use it, and so does the model's
/// wall friction mu_w (app/model_cmd.cpp).
double mixed_friction(double a, double b);
double effective_modulus(const Material& a, const Material& b);
/// Effective shear modulus G* = 1 / ((2-nu1)/G1 + (2-nu2)/G2), G = E / (2 (1 + nu))  [Mindlin 1949].
double effective_shear_modulus(const Material& a, const Material& b);

}  // namespace qs
