#pragma once
// The one root finder of sim/: bisection on a bracket. It serves the restitution calibration
// (sim/restitution.cpp: alpha for a given e), the analytic model (sim/model/penetration.cpp:
// Eq. 8's root, Z_max with drag, the trajectory's stop events) and, through the model, the fits
// (sim/model/fit.cpp), and the LAMMPS export's Tsuji inversion (app/lammps_engine.cpp).
//
// Design note: every caller's function is monotone on its bracket, so bisection cannot fail and
// its midpoints depend on the bracket alone. Own code, not a library's (Boost.Math's bisect or
// TOMS 748): the restitution calibration's alpha sets the last bits of every DEM trajectory, and
// it is reproduced exactly only by the same sequence of midpoints, 0.5 (lo + hi), and the same
// stopping rule it always had; a library's rules would change every pinned state hash.

#include <cmath>

namespace qs::numerics {

struct BisectOptions {
  int max_iterations = 4000;  // at most this many halvings (4000: the last bit from 1e-300 to 1e300)
  double rel_tol = 0;         // stop when hi - lo <= rel_tol |hi|; 0: until no double lies between
  bool geometric = false;     // midpoint sqrt(lo) sqrt(hi) while lo > 0 and hi > 4 lo (a bracket
                              // over many decades); else 0.5 (lo + hi)
};

/// The point in [lo, hi] (lo < hi) where on_lo_side(x) turns from true (near lo) to false (near
/// hi), by bisection: each midpoint replaces lo where on_lo_side holds there, else hi. Stops after
/// o.max_iterations halvings, when hi - lo <= o.rel_tol |hi|, or when no double lies strictly
/// between lo and hi; returns 0.5 (lo + hi) of the last bracket.
template <class OnLoSide>
double bisect(OnLoSide&& on_lo_side, double lo, double hi, const BisectOptions& o = {}) {
  for (int it = 0; it < o.max_iterations && hi - lo > o.rel_tol * std::abs(hi); ++it) {
    const double mid = o.geometric && lo > 0 && hi > 4 * lo ? std::sqrt(lo) * std::sqrt(hi) : 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    (on_lo_side(mid) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace qs::numerics
