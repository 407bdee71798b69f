#pragma once
// Least-squares fits of the penetration model (penetration.h) to runs or experiments.
//
// Design note: three fits, all pure functions of plain data (the command line reads the runs):
//  * fit_zmax: C_D from a set of (parameters, Z_max) points, e.g. Z_max vs psi at fixed zeta,
//    with Eq. 8 as the model (k does not change whether the intruder arrests, only how deep, and
//    Z_max alone cannot tell C_D from k, so this fit uses k = 0, as the paper does). Relative residuals
//    (Z_model - Z) / Z, so a sweep over psi = 1..350 weighs shallow and deep runs alike. The sum of
//    squares is minimised over ln C_D on a 400-point grid from the smallest C_D at which every
//    point arrests (below it some psi >= psi_c) to 1e4 times that, then by golden-section search
//    in the best grid cell.
//  * fit_zmax_with_K: C_D and the Janssen ratio K from the same points (K shapes Z_max(psi)); the
//    profile of fit_zmax over ln K (see its comment).
//  * fit_curves: C_D and, optionally, k from whole depth-time curves z(t) (absolute residuals in
//    m, every sample of every curve), by Levenberg-Marquardt over (ln C_D, k >= 0) with a
//    forward-difference Jacobian; the model curve is integrate() sampled at the curve's times,
//    stopping at the curve's floor; C_D is kept within [1e-3, 1e3] (at_bound says when it ends there);
//    started from several (C_D, k) and the lowest sum of squares kept.
// Uncertainties: the usual linearised estimate, covariance = s^2 (J^T J)^-1 with
// s^2 = RSS / (n - p), as one standard deviation; undefined (NaN) when n <= p.
// Linear algebra (J, J^T J, the damped normal equations by LDLT, the covariance by LU) with Eigen;
// the Levenberg-Marquardt loop is our own because Eigen's (unsupported) has no bounds. The grid
// and golden section of fit_zmax and fit_zmax_with_K are one minimiser, sim/numerics/minimize.h;
// the model they call integrates and finds roots with sim/numerics/ode.h and roots.h.

#include <string>
#include <vector>

#include "sim/model/penetration.h"

namespace qs::model {

struct ZmaxPoint {
  Params p;          // p.C_D and p.k are ignored
  double z_max = 0;  // m, > 0
  std::string label;
};

struct Curve {
  Params p;                // p.C_D and p.k are the fit's starting point only when > 0 (see fit_curves)
  std::vector<double> t;   // s, increasing, >= 0
  std::vector<double> z;   // m, depth at t
  double depth_limit = 0;  // m, the floor (0: none)
  std::string label;
};

struct FitResult {
  double C_D = 0, sigma_C_D = 0;  // fitted value and one standard deviation
  double k = 0, sigma_k = 0;      // kg/m (fit_curves with fit_k; else 0 and 0)
  bool fitted_k = false;
  double K = 0, sigma_K = 0;  // Janssen ratio (fit_zmax_with_K; else 0 and 0)
  bool fitted_K = false;
  std::size_t n = 0;              // number of residuals
  double rms = 0;                 // root mean square residual (relative for fit_zmax, m for fit_curves)
  std::vector<double> residuals;  // fit_zmax: per point, relative; fit_curves: per curve, rms in m
  std::vector<double> predicted;  // fit_zmax: the model's Z_max per point, m; fit_curves: its final depth
  int iterations = 0;
  bool converged = false;
  bool at_bound = false;  // fit_curves: C_D ended at its bound 1e-3 or 1e3 (the curves are not the model's kind)
};

/// Throws ParameterError for no points, a point with bad parameters (validate) or z_max not
/// finite and > 0.
FitResult fit_zmax(const std::vector<ZmaxPoint>& points);

/// C_D and the Janssen ratio K together from Z_max points (Eq. 8, relative residuals): K is the
/// model's one constant that sets the shape of Z_max(psi) (its saturation length D / (4 mu_w K)),
/// and the paper gives no value for it. The profile of fit_zmax's RSS over ln K in [ln 1e-3, 0]
/// (a 41-point grid, then golden section), C_D fitted at each K. sigma_K from the profile's
/// curvature (RSS(K) - RSS_min = s^2 at one sigma, s^2 = RSS / (n - 2)); sigma_C_D is fit_zmax's at
/// the fitted K (conditional on it). converged = false when K ends at a bound. Throws as fit_zmax,
/// and for fewer than 3 points.
FitResult fit_zmax_with_K(const std::vector<ZmaxPoint>& points);

/// Throws ParameterError for no curves, t/z of different sizes or empty, t not increasing, a
/// non-finite value, or fewer samples in all than fitted parameters + 1.
FitResult fit_curves(const std::vector<Curve>& curves, bool fit_k);

}  // namespace qs::model
