#pragma once
// Contact laws as small pieces: parameters + pure force functions, composed in a fixed order.
//
// Design note (after LAMMPS' granular sub-models): one contact is evaluated as
//   geometry -> normal elastic (Hertz | linear) -> normal damping -> clamp F_n >= 0
//            -> tangential spring with history + Coulomb cap -> rolling resistance (optional).
// Every piece is a pure function of its inputs; the only state is the per-contact history
// (tangential displacement xi, rolling displacement xi_r) passed in and returned by reference,
// owned by the ContactList (contacts.h: ContactHistory arrays for pairs and for walls). The same
// functions serve particle-particle and particle-wall contacts (wall: R* = R_i, m* = m_i). For
// output the kernels keep the normal and tangential force of each contact of a recorded step
// (forces.h); output never evaluates a contact again, so it cannot change the physics.
//
// Quasi-2D: the tangent at a contact is t = perp(n) = (-n_y, n_x), so the tangential history is
// a scalar along t and rotates with the contact frame by construction.

#include <algorithm>
#include <cmath>

namespace qs {

enum class NormalLaw { hertz, linear };

/// Mixed, per material pair coefficients (see material.h for the rules).
template <class T>
struct PairCoeffs {
  T E_eff = 0;      // effective Young's modulus E*, Pa (Hertz)
  T kn = 0;         // normal spring stiffness, N/m (linear law only)
  T kt_factor = 0;  // k_t = kt_factor * S_n: 4 G*/E* (Mindlin) or k_t/k_n (linear)
  T alpha = 0;      // damping coefficient: eta_n = alpha sqrt(m* S_n), calibrated to e
  T tdr = 1;        // tangential damping ratio eta_t / eta_n
  T mu = 0;         // Coulomb friction coefficient
  T mu_roll = 0;    // rolling resistance coefficient
};

/// Result of one contact evaluation, forces on particle i in the contact frame (n from j to i).
template <class T>
struct ContactForce {
  T fn = 0;   // total normal force (elastic + damping, clamped >= 0), N, along +n on i
  T fne = 0;  // elastic part of the normal force, N
  T ft = 0;   // tangential force on i along t, N
  T fr = 0;   // rolling resistance "force" (torque / R*), N
};

/// Hertz normal force F_n = 4/3 E* sqrt(R*) delta^{3/2} [Johnson, Contact Mechanics, eq. 4.23],
/// written with the contact stiffness S_n = dF/d delta = 2 E* sqrt(R* delta).
template <class T>
struct HertzNormal {
  static constexpr NormalLaw kind = NormalLaw::hertz;
  static inline void eval(const PairCoeffs<T>& c, T Reff, T delta, T& fe, T& S) {
    S = T(2) * c.E_eff * std::sqrt(Reff * delta);
    fe = (T(2) / T(3)) * S * delta;
  }
  /// Elastic energy U = 8/15 E* sqrt(R*) delta^{5/2} = 2/5 F_e delta.
  static inline T energy(const PairCoeffs<T>& c, T Reff, T delta) {
    T fe, S;
    eval(c, Reff, delta, fe, S);
    return T(0.4) * fe * delta;
  }
};

/// Linear spring F_n = k_n delta (Cundall & Strack 1979, eq. 4).
template <class T>
struct LinearNormal {
  static constexpr NormalLaw kind = NormalLaw::linear;
  static inline void eval(const PairCoeffs<T>& c, T /*Reff*/, T delta, T& fe, T& S) {
    S = c.kn;
    fe = c.kn * delta;
  }
  static inline T energy(const PairCoeffs<T>& c, T, T delta) { return T(0.5) * c.kn * delta * delta; }
};

/// The frictionless variant of a normal law, for a scene whose every friction coefficient (and
/// rolling one) is 0: the tangential and rolling pieces then give exactly zero force (a Coulomb cap
/// of 0), so they are skipped, and with them the spin (no torque ever acts). Only what a scene needs.
template <class Normal>
struct Frictionless : Normal {
  static constexpr bool kFrictionless = true;
};
template <class Normal>
inline constexpr bool frictionless_v = requires {
  Normal::kFrictionless;
};

/// Tangential spring-dashpot with history and Coulomb cap (Mindlin 1949 no-slip stiffness
/// k_t = 8 G* a for Hertz; k_t = const for linear; Cundall & Strack 1979, eq. 6-7):
///   xi += v_t dt;  F_t = -k_t xi - eta_t v_t;  if |F_t| > mu F_n: F_t = +-mu F_n and
///   xi = -F_t / k_t  (the spring alone is truncated to the slip condition, as LIGGGHTS'
///   tangential_history does; Thornton 1997). LAMMPS instead sets xi = -(F_t + eta_t v_t) / k_t;
///   while the dashpot dominates (a damped contact's first steps) that leaves the spring pointing
///   against the friction, and as k_t grows with the overlap the capped force then flips to the
///   wrong side: in an oblique impact at e = 0.5 the Coulomb impulse came out 19 % short
///   (ObliqueImpact.LargeAnglesSlideThroughoutWithTheCoulombImpulse).
template <class T>
inline T tangential_force(T& xi, T vt, T dt, T kt, T eta_t, T mu, T fn) {
  xi += vt * dt;
  T ft = -kt * xi - eta_t * vt;
  const T cap = mu * fn;
  if (std::abs(ft) > cap) {
    ft = std::copysign(cap, ft);
    xi = kt > 0 ? -ft / kt : T(0);
  }
  return ft;
}

/// Rolling resistance, spring-dashpot-slider on the rolling displacement xi_r (the "SDS" model of
/// LAMMPS' rolling sds; Luding 2008, eq. 14): v_r = R* (w_i - w_j), xi_r += v_r dt,
/// F_r = -k_r xi_r - eta_r v_r capped at mu_r F_n, torque on i = R* F_r, on j = -R* F_r.
/// k_r = k_t and eta_r = eta_t (stated choice).
template <class T>
inline T rolling_force(T& xi_r, T vr, T dt, T kr, T eta_r, T mu_r, T fn) {
  return tangential_force(xi_r, vr, dt, kr, eta_r, mu_r, fn);
}

/// Full contact: composes the pieces in the fixed order. delta > 0 is the overlap, vn the normal
/// relative velocity (negative when approaching), vt the tangential one, vr the rolling one.
/// Frictionless<Normal>: the normal pieces alone (ft = fr = 0, the histories untouched).
template <class T, class Normal, bool kRolling>
inline ContactForce<T> contact_force(const PairCoeffs<T>& c, T Reff, T meff, T delta, T vn, T vt, T vr, T dt, T& xi,
                                     T& xi_r) {
  ContactForce<T> out;
  T S;
  Normal::eval(c, Reff, delta, out.fne, S);
  // viscous normal damping eta_n = alpha sqrt(m* S_n) (Tsuji et al. 1992 form; alpha calibrated)
  const T eta_n = c.alpha * std::sqrt(meff * S);
  out.fn = std::max(out.fne - eta_n * vn, T(0));
  if constexpr (!frictionless_v<Normal>) {
    const T kt = c.kt_factor * S;
    const T eta_t = c.tdr * eta_n;
    out.ft = tangential_force(xi, vt, dt, kt, eta_t, c.mu, out.fn);
    if constexpr (kRolling) out.fr = rolling_force(xi_r, vr, dt, kt, eta_t, c.mu_roll, out.fn);
  } else {
    (void)vt, (void)vr, (void)dt, (void)xi, (void)xi_r;
  }
  return out;
}

}  // namespace qs
