#pragma once
// The one one-dimensional minimiser of sim/: the best point of an even grid, then golden-section
// search in the grid cells around it. It serves the fits (sim/model/fit.cpp: ln C_D in fit_zmax,
// ln K in fit_zmax_with_K's profile).
//
// Design note: the sums of squares the fits minimise have one minimum in the bracket but can be
// flat over decades, so a grid finds the basin and golden section (no derivatives) narrows it.
// Own code: ten lines, and Boost.Math's brent_find_minima would need a bracket the grid gives
// anyway.

#include <algorithm>
#include <cmath>
#include <limits>

namespace qs::numerics {

struct GridGoldenOptions {
  int grid = 400;            // the grid has grid + 1 points from lo to hi
  int max_iterations = 200;  // golden-section steps at most
  double rel_tol = 0;        // stop when b - a <= rel_tol max(1, |a|) ...
  double abs_tol = 0;        // ... or b - a <= abs_tol
};

struct GridGoldenResult {
  double x = 0;           // the midpoint of the final bracket
  int iterations = 0;     // golden-section steps taken
  bool interior = false;  // the grid's best point was not an end of [lo, hi]
};

/// The minimum of f over [lo, hi]: the best of the grid's points (the first of equal ones), then
/// golden-section search on [its left neighbour, its right neighbour].
template <class F>
GridGoldenResult grid_golden_minimum(F&& f, double lo, double hi, const GridGoldenOptions& o) {
  const int n = o.grid;
  int best = 0;
  double best_s = std::numeric_limits<double>::infinity();
  for (int j = 0; j <= n; ++j) {
    const double s = f(lo + (hi - lo) * j / n);
    if (s < best_s) best_s = s, best = j;
  }
  double a = lo + (hi - lo) * std::max(best - 1, 0) / n, b = lo + (hi - lo) * std::min(best + 1, n) / n;
  const double gr = (std::sqrt(5.0) - 1) / 2;
  double x1 = b - gr * (b - a), x2 = a + gr * (b - a), f1 = f(x1), f2 = f(x2);
  int it = 0;
  for (; it < o.max_iterations && b - a > o.rel_tol * std::max(1.0, std::abs(a)) && b - a > o.abs_tol; ++it) {
    if (f1 < f2)
      b = x2, x2 = x1, f2 = f1, x1 = b - gr * (b - a), f1 = f(x1);
    else
      a = x1, x1 = x2, f1 = f2, x2 = a + gr * (b - a), f2 = f(x2);
  }
  return {0.5 * (a + b), it, best > 0 && best < n};
}

}  // namespace qs::numerics
