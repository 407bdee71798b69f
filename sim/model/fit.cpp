// Least-squares fits of the penetration model; see fit.h.
#include "sim/model/fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "sim/core.h"
#include "sim/numerics/minimize.h"

namespace qs::model {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// fit_curves keeps C_D within [1e-3, 1e3]: beyond, the data are not the model's kind of curve
const double kLogCdMin = std::log(1e-3), kLogCdMax = std::log(1e3);

/// The relative residuals of fit_zmax at C_D = c (every point must arrest).
std::vector<double> zmax_residuals(const std::vector<ZmaxPoint>& pts, double c, std::vector<double>* pred) {
  std::vector<double> r(pts.size());
  if (pred) pred->resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Params p = pts[i].p;
    p.C_D = c;
    p.k = 0;
    const Arrest a = z_max_eq8(p);
    const double z = a.arrests ? a.z_max : std::numeric_limits<double>::infinity();
    r[i] = (z - pts[i].z_max) / pts[i].z_max;
    if (pred) (*pred)[i] = z;
  }
  return r;
}

double sum_sq(const std::vector<double>& r) {
  double s = 0;
  for (double v : r) s += v * v;
  return s;
}

/// Model depths at the curve's times, for (C_D, k).
std::vector<double> curve_model(const Curve& c, double cd, double k) {
  Params p = c.p;
  p.C_D = cd;
  p.k = k;
  TrajectoryOptions o;
  o.depth_limit = c.depth_limit;
  o.t_max = c.t.back() + 1e-9;
  o.rtol = 1e-9;
  o.times = c.t;
  const Trajectory tr = integrate(p, o);
  std::vector<double> z(c.t.size());
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = tr.points[i].z;
  return z;
}

std::vector<double> curve_residuals(const std::vector<Curve>& cs, double cd, double k) {
  std::vector<double> r;
  for (const Curve& c : cs) {
    const std::vector<double> z = curve_model(c, cd, k);
    for (std::size_t i = 0; i < z.size(); ++i) r.push_back(z[i] - c.z[i]);
  }
  return r;
}

}  // namespace

FitResult fit_zmax(const std::vector<ZmaxPoint>& points) {
  if (points.empty()) throw ParameterError("fit_zmax: no points to fit");
  // the smallest C_D at which every point arrests: psi < psi_c = C_D a delta_b eta / xi_b
  double c_min = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    Params p = points[i].p;
    p.C_D = 1;
    p.k = 0;
    validate(p);
    if (!std::isfinite(points[i].z_max) || !(points[i].z_max > 0))
      refuse_range("z_max of point " + std::to_string(i) + " (" + points[i].label + ")", points[i].z_max,
                   "finite and > 0 (m)");
    c_min = std::max(c_min, groups(p).psi / psi_c(p));
  }
  const double lo = std::log(c_min) + 1e-9, hi = std::log(c_min) + std::log(1e4);
  auto sse = [&](double q) { return sum_sq(zmax_residuals(points, std::exp(q), nullptr)); };
  // the grid finds the basin, golden section narrows it (numerics::grid_golden_minimum)
  const numerics::GridGoldenResult m = numerics::grid_golden_minimum(sse, lo, hi, {.rel_tol = 1e-13});
  FitResult fr;
  fr.C_D = std::exp(m.x);
  fr.residuals = zmax_residuals(points, fr.C_D, &fr.predicted);
  fr.n = points.size();
  fr.rms = std::sqrt(sum_sq(fr.residuals) / static_cast<double>(fr.n));
  fr.iterations = m.iterations;
  fr.converged = m.interior;
  // dr/dC_D by central differences (relative step 1e-6)
  const double h = 1e-6 * fr.C_D;
  const std::vector<double> rp = zmax_residuals(points, fr.C_D + h, nullptr);
  const std::vector<double> rm = zmax_residuals(points, fr.C_D - h, nullptr);
  Eigen::VectorXd J(static_cast<Eigen::Index>(rp.size()));
  for (std::size_t i = 0; i < rp.size(); ++i) J[static_cast<Eigen::Index>(i)] = (rp[i] - rm[i]) / (2 * h);
  const double jtj = J.squaredNorm();
  fr.sigma_C_D = fr.n > 1 && jtj > 0 ? std::sqrt(sum_sq(fr.residuals) / static_cast<double>(fr.n - 1) / jtj) : kNaN;
  return fr;
}

FitResult fit_zmax_with_K(const std::vector<ZmaxPoint>& points) {
  if (points.size() < 3)
    throw ParameterError("fit_zmax_with_K: " + std::to_string(points.size()) +
                         " points; fitting C_D and K needs at least 3");
  auto at = [&](double lnK) {
    std::vector<ZmaxPoint> q = points;
    for (ZmaxPoint& z : q) z.p.K = std::exp(lnK);
    return fit_zmax(q);
  };
  auto rss = [&](double lnK) {
    const FitResult r = at(lnK);
    return r.rms * r.rms * static_cast<double>(r.n);
  };
  const double lo = std::log(1e-3), hi = 0;
  const numerics::GridGoldenResult m =
      numerics::grid_golden_minimum(rss, lo, hi, {.grid = 40, .max_iterations = 100, .abs_tol = 1e-10});
  const double lnK = m.x;
  FitResult fr = at(lnK);
  fr.K = std::exp(lnK);
  fr.fitted_K = true;
  fr.iterations += m.iterations;
  fr.converged = fr.converged && m.interior;
  // the profile's curvature in ln K (step 1e-3) gives sigma(ln K)
  const double h = 1e-3, r0 = rss(lnK), rp = rss(lnK + h), rm = rss(lnK - h);
  const double curv = (rp - 2 * r0 + rm) / (h * h);
  const double s2 = r0 / static_cast<double>(fr.n - 2);
  fr.sigma_K = curv > 0 ? fr.K * std::sqrt(2 * s2 / curv) : kNaN;
  return fr;
}

FitResult fit_curves(const std::vector<Curve>& curves, bool fit_k) {
  if (curves.empty()) throw ParameterError("fit_curves: no curves to fit");
  std::size_t n = 0;
  double log_c0 = 0;
  for (std::size_t ci = 0; ci < curves.size(); ++ci) {
    const Curve& c = curves[ci];
    const std::string name = "curve " + std::to_string(ci) + " (" + c.label + ")";
    Params p = c.p;
    p.C_D = p.C_D > 0 ? p.C_D : 1;
    validate(p);
    if (c.t.empty() || c.t.size() != c.z.size())
      throw ParameterError(name + ": t and z must be non-empty and of the same size (" + std::to_string(c.t.size()) +
                           " and " + std::to_string(c.z.size()) + ")");
    double zmax = 0;
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      if (!std::isfinite(c.t[i]) || !std::isfinite(c.z[i]) || c.t[i] < 0 || (i > 0 && !(c.t[i] > c.t[i - 1])))
        throw ParameterError(name + ": sample " + std::to_string(i) +
                             " is not finite or t is not increasing from >= 0");
      zmax = std::max(zmax, c.z[i]);
    }
    if (!std::isfinite(c.depth_limit) || c.depth_limit < 0)
      refuse_range(name + " depth_limit", c.depth_limit, ">= 0 (m)");
    n += c.t.size();
    // start: C_D from Eq. 10 at the curve's deepest point (or the given C_D)
    p.C_D = 1;
    log_c0 += std::log(c.p.C_D > 0 ? c.p.C_D : z_max_eq10(p) / std::max(zmax, 1e-6));
  }
  const int np = fit_k ? 2 : 1;
  if (n < static_cast<std::size_t>(np) + 1)
    throw ParameterError("fit_curves: " + std::to_string(n) + " samples cannot fit " + std::to_string(np) +
                         " parameters");
  double q[2] = {log_c0 / static_cast<double>(curves.size()), fit_k ? std::max(curves[0].p.k, 0.0) : 0.0};
  // a scale for k: m g / v_ref^2 with v_ref = sqrt(g d_i) (k = that gives a drag equal to the
  // weight at speed v_ref)
  const Groups g0 = groups([&] {
    Params p = curves[0].p;
    p.C_D = 1;
    return p;
  }());
  const double k_scale = g0.mass / curves[0].p.d_i;

  auto residuals = [&](const double* qq) { return curve_residuals(curves, std::exp(qq[0]), fit_k ? qq[1] : 0.0); };
  // Levenberg-Marquardt written here rather than Eigen's unsupported LevenbergMarquardt: that one
  // has no bounds, and ln C_D in [ln 1e-3, ln 1e3], k >= 0 are projections inside this loop.
  using Vec = Eigen::VectorXd;
  struct Lm {
    double q[2] = {0, 0};
    std::vector<double> r;
    double s = 0;
    Eigen::MatrixXd A;  // J^T J at q
    int it = 0;
    bool converged = false;
  };
  // one Levenberg-Marquardt descent from q0
  auto descend = [&](const double* q0) {
    Lm m;
    m.q[0] = q0[0], m.q[1] = q0[1];
    m.r = residuals(m.q);
    m.s = sum_sq(m.r);
    double lambda = 1e-3;
    Eigen::MatrixXd J;
    auto jacobian = [&] {
      J.resize(static_cast<Eigen::Index>(m.r.size()), np);
      for (int a = 0; a < np; ++a) {
        double qq[2] = {m.q[0], m.q[1]};
        const double h = a == 0 ? 1e-6 : 1e-6 * std::max(m.q[1], k_scale);
        qq[a] += h;
        const std::vector<double> rh = residuals(qq);
        for (std::size_t i = 0; i < m.r.size(); ++i) J(static_cast<Eigen::Index>(i), a) = (rh[i] - m.r[i]) / h;
      }
      m.A = J.transpose() * J;
    };
    jacobian();
    for (; m.it < 100; ++m.it) {
      const Vec g = -(J.transpose() * Eigen::Map<const Vec>(m.r.data(), static_cast<Eigen::Index>(m.r.size())));
      bool improved = false;
      for (int tries = 0; tries < 30 && !improved; ++tries) {
        Eigen::MatrixXd M = m.A;
        M.diagonal() *= 1 + lambda;
        const Eigen::LDLT<Eigen::MatrixXd> ldlt(M);
        if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(ldlt.vectorD().minCoeff() > 0)) {
          lambda *= 10;
          continue;
        }
        const Vec d = ldlt.solve(g);
        double qn[2] = {std::clamp(m.q[0] + d[0], kLogCdMin, kLogCdMax), fit_k ? std::max(m.q[1] + d[1], 0.0) : 0.0};
        const std::vector<double> rn = residuals(qn);
        const double sn = sum_sq(rn);
        if (sn < m.s) {
          const double rel = (m.s - sn) / std::max(m.s, 1e-300);
          m.q[0] = qn[0], m.q[1] = qn[1], m.r = rn, m.s = sn;
          lambda = std::max(lambda / 10, 1e-12);
          improved = true;
          if (rel < 1e-12) m.converged = true;
        } else {
          lambda *= 10;
        }
      }
      if (!improved) {
        m.converged = true;  // no descent direction left: a minimum to working precision
        break;
      }
      jacobian();
      if (m.converged) break;
    }
    return m;
  };
  // several starts (the sum of squares has a spurious minimum at C_D -> 0 with a large k when a
  // curve goes to the floor): Eq. 10's estimate and C_D = 0.3, 1, 3, 10, each with k = 0 and, when
  // fitted, k = 0.1 k_scale; the lowest sum of squares wins
  std::vector<std::array<double, 2>> starts;
  for (double c : {std::exp(q[0]), 0.3, 1.0, 3.0, 10.0}) {
    starts.push_back({std::log(c), q[1]});
    if (fit_k) starts.push_back({std::log(c), 0.1 * k_scale});
  }
  Lm best;
  best.s = std::numeric_limits<double>::infinity();
  for (const auto& st : starts) {
    Lm m = descend(st.data());
    if (m.s < best.s) best = std::move(m);
  }
  FitResult fr;
  fr.converged = best.converged;
  q[0] = best.q[0], q[1] = best.q[1];
  const double s = best.s;
  const std::vector<double>& r = best.r;
  const auto& A = best.A;
  const int it = best.it;
  fr.iterations = it;
  fr.at_bound = q[0] <= kLogCdMin || q[0] >= kLogCdMax;
  fr.C_D = std::exp(q[0]);
  fr.k = fit_k ? q[1] : 0;
  fr.fitted_k = fit_k;
  fr.n = n;
  fr.rms = std::sqrt(s / static_cast<double>(n));
  // covariance s^2 (J^T J)^-1 in (ln C_D, k); undefined (NaN) if J^T J is singular
  const double s2 = s / static_cast<double>(n - static_cast<std::size_t>(np));
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (A.rows() == np && lu.isInvertible() && A.determinant() > 0) {
    const Eigen::MatrixXd cov = s2 * lu.inverse();
    fr.sigma_C_D = cov(0, 0) > 0 ? fr.C_D * std::sqrt(cov(0, 0)) : kNaN;
    if (np == 2) fr.sigma_k = cov(1, 1) > 0 ? std::sqrt(cov(1, 1)) : kNaN;
  } else {
    fr.sigma_C_D = kNaN;
    if (np == 2) fr.sigma_k = kNaN;
  }
  // per-curve rms and final model depth
  std::size_t off = 0;
  for (const Curve& c : curves) {
    double ss = 0;
    for (std::size_t i = 0; i < c.t.size(); ++i) ss += r[off + i] * r[off + i];
    fr.residuals.push_back(std::sqrt(ss / static_cast<double>(c.t.size())));
    fr.predicted.push_back(c.z[c.t.size() - 1] + r[off + c.t.size() - 1]);
    off += c.t.size();
  }
  return fr;
}

}  // namespace qs::model
