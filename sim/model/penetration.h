#pragma once
// The analytic penetration model of the paper's section 3 (restated and checked in
// ../shared/PHYSICS.md, "The analytic model"), and its extension by an inertial drag.
//
// Design note: pure functions of a Params record (no I/O, no simulator state), so the command
// line, the fits and the tests call the same code. Depth z and velocity v are positive downwards;
// z = 0 is the release position, the intruder touching the free surface.
//   Eq. 1 (Janssen)  sigma_z(z) = rho_b g D / xi_b (1 - exp(-xi_b z / D)),  xi_b = 4 mu_w K
//   Eq. 2            F_r(z) = C_D A sigma_z(z),  A = pi d_i^2, rho_b = (1 - eps) rho_p counted once
//                    (the printed Eq. 2 carries an extra (1 - eps); Eq. 7 shows the consistent one)
//   slab area        A = d_i t (Params::slab = t > 0): the quasi-2D bed's intruder meets one layer
//                    of grains of thickness t = d_p, not a sphere's cross-section (docs/model.md,
//                    the project's proposal from the 8k regime map). Every formula below then reads
//                    C_D a in place of C_D, a = A / (pi d_i^2) = t / (pi d_i) = 1 / (pi zeta).
//   Eq. 3            m_i z'' = m_i g - F_r(z),  m_i = rho_i pi d_i^3 / 6
//   extended         m_i z'' = m_i g - F_r(z) - k v^2  (inertial drag, Katsuragi & Durian 2007)
//   Eq. 8            x / (x + exp(-x) - 1) = C_D a delta_b eta / (xi_b psi),  x = xi_b Z_max / D,
//                    eta = D / d_i, delta_b = 6 (1 - eps), psi = rho_i / rho_p
//   Eq. 10           Z_max = 2 d_i rho_i / (C_D a delta_b rho_p)  (shallow limit, x -> 0)
//   psi_c            = C_D a delta_b eta / xi_b: Eq. 8 has a root only for psi < psi_c
//                    (a = 1 for the paper's area; the slab's a makes Z_max / d_i grow as zeta)
// Eq. 8 is solved in the form phi(x) = psi / psi_c with phi(x) = (x + expm1(-x)) / x, which rises
// monotonically from 0 (phi ~ x/2) to 1 (phi ~ 1 - 1/x), so its root lies in [2 s, 1 / (1 - s)],
// s = psi / psi_c; near s = 1 the complementary form (-expm1(-x)) / x = 1 - s is used, with
// 1 - s = (psi_c - psi) / psi_c formed without cancellation.
// Since the drag is quadratic in v, u = v^2 obeys a linear ODE in z,
//   du/dz + beta u = 2 g - 2 f (1 - exp(-z/L)),  beta = 2 k / m_i, f = F_sat / m_i, L = D / xi_b,
// with the closed form u(z) = 2 (g - f) z E(-beta z) + 2 f z exp(-beta z) E((beta - 1/L) z),
// E(y) = expm1(y) / y. It gives v(z) exactly (k = 0: the energy balance of Eq. 5), Z_max with drag
// (its first root) and v_t = sqrt((m_i g - F_sat) / k); the time integrator is checked against it.

#include <optional>
#include <string>
#include <vector>

namespace qs::model {

/// Every parameter of the model, SI units. Defaults: the paper's zeta = 2, psi = 100 scene
/// (d_i = 10 mm, rho_i = 4900, rho_p = 49, D = the 0.72 m box width); eps, mu_w, K, C_D and k
/// are project choices (the paper gives none): eps = 0.18 (the 2D solid fraction 0.82 of a
/// settled bed), mu_w = 0.5 (the default wall friction of the scenes), K = 0.5 (Jaky's
/// 1 - sin 30 deg), C_D = 1 (the paper only says C_D > 1; fit it with `quicksand fit`), k = 0.
struct Params {
  double d_i = 0.01;    // intruder diameter, m (> 0)
  double rho_i = 4900;  // intruder density, kg/m^3 (> 0)
  double rho_p = 49;    // grain (particle material) density, kg/m^3 (> 0)
  double eps = 0.18;    // porosity of the bed, (0, 1)
  double D = 0.72;      // container size (diameter, or width of a 2D box), m (> 0)
  double mu_w = 0.5;    // wall friction coefficient (> 0)
  double K = 0.5;       // Janssen stress-transmission ratio (> 0)
  double C_D = 1.0;     // resistance coefficient of Eq. 2 (> 0)
  double k = 0.0;       // inertial drag coefficient of the extended model, kg/m (>= 0)
  double slab = 0.0;    // thickness t of the grain layer the intruder meets, m (>= 0): 0 = the
                        // paper's area A = pi d_i^2; t > 0 = the slab area A = d_i t (t = d_p)
  double g = 9.81;      // gravity, m/s^2 (> 0)
};

/// Throws ParameterError naming the field and what is allowed: every field finite; d_i, rho_i,
/// rho_p, D, mu_w, K, C_D, g > 0; eps in (0, 1); k >= 0; slab >= 0.
void validate(const Params& p);

/// The derived quantities and dimensionless groups of section 3.
struct Groups {
  double psi;      // rho_i / rho_p
  double eta;      // D / d_i
  double delta_b;  // 6 (1 - eps)
  double xi_b;     // 4 mu_w K
  double rho_b;    // (1 - eps) rho_p, kg/m^3
  double mass;     // m_i = rho_i pi d_i^3 / 6, kg
  double area;     // A = pi d_i^2 (the paper's "surface area of the projectile") or d_i slab, m^2
  double a;        // A / (pi d_i^2): 1, or slab / (pi d_i); C_D a is the coefficient of Eqs. 8, 10
  double L;        // Janssen saturation length D / xi_b, m
  double F_sat;    // F_r(z -> infinity) = C_D A rho_b g L, N
};
Groups groups(const Params& p);

/// Eq. 1: the Janssen vertical stress at depth z >= 0, Pa.
double janssen_stress(const Params& p, double z);
/// Eq. 2: the resistance on the intruder at depth z >= 0, N.
double resistance(const Params& p, double z);
/// psi_c = C_D a delta_b eta / xi_b: the density ratio beyond which Eq. 8 has no root (no arrest).
double psi_c(const Params& p);

/// x + expm1(-x) for x >= 0 without cancellation (a series below x = 0.2), ~x^2/2 at small x.
double x_plus_expm1(double x);

struct Arrest {
  bool arrests = false;  // false: psi >= psi_c, the model predicts no arrest (z_max, x, gamma are then 0)
  double z_max = 0;      // m
  double gamma = 0;      // Z_max / D
  double x = 0;          // xi_b gamma
};

/// Z_max from Eq. 8 (no drag: p.k is ignored), by bisection on the bracket of the design note to
/// the last bit (relative error of x about 1e-16 before the rounding of phi), robust from
/// psi / psi_c ~ 1e-300 to 1 - 1e-16.
Arrest z_max_eq8(const Params& p);
/// Eq. 10: the shallow limit 2 d_i rho_i / (C_D a delta_b rho_p), m (exists for every psi).
double z_max_eq10(const Params& p);

/// v^2 at depth z >= 0 from the closed form of the design note (m^2/s^2; with drag; k = 0 is the
/// energy balance of Eq. 5). Meaningful up to the first root.
double speed_squared(const Params& p, double z);
/// Z_max of the extended model (the first root of speed_squared), m; no value when psi >= psi_c
/// (the intruder never stops; with k > 0 it tends to v_t). k = 0 gives Eq. 8's root.
std::optional<double> z_max_drag(const Params& p);
/// v_t = sqrt((m_i g - F_sat) / k), m/s, when k > 0 and m_i g > F_sat (psi > psi_c); else none.
std::optional<double> terminal_velocity(const Params& p);

// ---- trajectories -----------------------------------------------------------------------------

struct TrajectoryOptions {
  double depth_limit = 0;     // m: stop when z reaches it (the bed's floor); 0 = no limit
  double t_max = 10;          // s: stop at this time
  double rtol = 1e-10;        // relative error per step (RK4, estimated by step doubling)
  std::vector<double> times;  // if not empty: report exactly these times (increasing, >= 0), held
                              // at the stop state after a stop; otherwise every accepted step
};

enum class Stop { arrested, bottom, time_limit };
const char* stop_name(Stop);

struct TrajectoryPoint {
  double t, z, v, a;  // s, m, m/s, m/s^2 (downwards positive)
};

struct Trajectory {
  std::vector<TrajectoryPoint> points;  // from t = 0, z = 0, v = 0
  Stop stop = Stop::time_limit;
  double t_stop = 0, z_stop = 0, v_stop = 0;  // the state where it stopped
  double v_peak = 0;                          // m/s
  long steps = 0, rejected = 0;               // accepted / rejected integrator steps
};

/// Integrates the extended model (Eq. 3 when p.k = 0) from rest at z = 0 with adaptive steps of
/// sim's one ODE integrator, RK4 (sim/numerics/ode.h; each step two half steps, the error
/// estimated by step doubling: error per step <= rtol (|z| + |v| scale), PI step control) until
/// the velocity first returns to 0 (the model's friction is not elastic: the intruder stays at
/// that depth), z reaches depth_limit, or t_max. The stop events are located on the step's
/// solution by bisection to the last bit (sim's one root finder, sim/numerics/roots.h). Throws
/// ParameterError for bad params or options.
Trajectory integrate(const Params& p, const TrajectoryOptions& o);

}  // namespace qs::model
