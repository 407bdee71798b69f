// The analytic penetration model (sim/model): Eq. 8's root against its limits, the extremes of the
// parameter space, the trajectory integrator against the closed forms, the fits against synthetic
// data with known C_D and k, and refused input. Tolerances are in the assertions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "sim/core.h"
#include "sim/model/fit.h"
#include "sim/model/penetration.h"
#include "sim/random.h"

using namespace qs;
using namespace qs::model;

namespace {

/// Params with psi_c(p) scaled so that psi / psi_c = s, by choosing rho_p.
Params at_ratio(Params p, double s) {
  p.rho_p = 1;
  const double pc = psi_c(p);
  p.rho_p = p.rho_i / (s * pc);
  return p;
}

/// The 8k map's bed (D = 0.24 m, d_p = 5 mm) under the slab area, at zeta, psi and coefficient C.
Params slab_case(double zeta, double psi, double C) {
  Params p;
  p.d_i = zeta * 0.005;
  p.D = 0.24;
  p.rho_p = p.rho_i / psi;
  p.slab = 0.005;
  p.C_D = C;
  return p;
}

double gauss(Rng& rng) {  // Box-Muller, one of the pair
  const double u1 = (static_cast<double>(rng.next() >> 11) + 0.5) * 0x1p-53;
  const double u2 = static_cast<double>(rng.next() >> 11) * 0x1p-53;
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
}

}  // namespace

TEST(ModelEq8, XPlusExpm1MatchesLongDoubleOverTheRange) {
  for (double x : {1e-12, 1e-8, 1e-4, 0.01, 0.1, 0.199, 0.2, 0.5, 1.0, 10.0, 100.0}) {
    const long double xl = x;  // below 1e-4 even long double cancels: the series' first terms
    const long double ref = x < 1e-4 ? xl * xl / 2 * (1 - xl / 3 + xl * xl / 12) : xl + std::expm1(-xl);
    EXPECT_NEAR(x_plus_expm1(x) / static_cast<double>(ref), 1.0, 4e-15) << "x = " << x;
  }
}

TEST(ModelEq8, RootSatisfiesEq8) {
  const Params p;  // the paper's zeta = 2, psi = 100 scene
  const Arrest a = z_max_eq8(p);
  ASSERT_TRUE(a.arrests);
  const Groups g = groups(p);
  const double lhs = a.x / (a.x + std::expm1(-a.x));
  EXPECT_NEAR(lhs / (p.C_D * g.delta_b * g.eta / (g.xi_b * g.psi)), 1.0, 1e-13);
  EXPECT_NEAR(a.z_max, a.gamma * p.D, 1e-15 * a.z_max);
}

TEST(ModelEq8, TendsToEq10AsGammaGoesToZero) {
  // The leading relative difference between Eq. 8's root and Eq. 10 is x / 3 = xi_b gamma / 3
  // (expand x / (x + e^-x - 1) = 2/x + 2/3 + O(x)). So "below 1e-6 at gamma = 1e-4" holds when
  // xi_b < 0.03; with mu_w K = 0.005 (xi_b = 0.02) it is 6.7e-7.
  Params p;
  p.mu_w = 0.1;
  p.K = 0.05;
  const Groups g0 = groups(p);
  p.rho_p = 1;
  // gamma = 2 psi / (C_D delta_b eta) = 1e-4  ->  psi
  const double psi = 1e-4 * p.C_D * g0.delta_b * g0.eta / 2;
  p.rho_p = p.rho_i / psi;
  const Arrest a = z_max_eq8(p);
  ASSERT_TRUE(a.arrests);
  EXPECT_NEAR(a.gamma, 1e-4, 2e-10);
  const double rel = a.z_max / z_max_eq10(p) - 1;
  std::printf("[measured] ModelEq8 vs Eq. 10 at gamma = 1e-4: relative difference %.4e (x/3 = %.4e)\n", rel, a.x / 3);
  EXPECT_LT(std::abs(rel), 1e-6);
  EXPECT_NEAR(rel, a.x / 3, 1e-3 * a.x);
  // and for the default xi_b = 1 the difference is exactly that leading term, down to gamma = 1e-8
  for (double gamma : {1e-2, 1e-4, 1e-6, 1e-8}) {
    Params q;
    const Groups g = groups(q);
    q.rho_p = q.rho_i / (gamma * q.C_D * g.delta_b * g.eta / 2);
    const Arrest b = z_max_eq8(q);
    ASSERT_TRUE(b.arrests);
    const double r = b.z_max / z_max_eq10(q) - 1;
    EXPECT_NEAR(r / (b.x / 3), 1.0, 2e-2) << "gamma = " << gamma;  // next term: O(x) relative
  }
}

TEST(ModelEq8, DivergesBelowPsiCAndHasNoRootAbove) {
  const Params base;
  double last = 0;
  for (double one_minus_s : {1e-1, 1e-2, 1e-4, 1e-6, 1e-9, 1e-12}) {
    const Params p = at_ratio(base, 1 - one_minus_s);
    const Arrest a = z_max_eq8(p);
    ASSERT_TRUE(a.arrests) << one_minus_s;
    EXPECT_GT(a.z_max, last);
    last = a.z_max;
    if (one_minus_s <= 1e-4) {
      EXPECT_NEAR(a.x * one_minus_s, 1.0, 2e-3) << one_minus_s;  // x ~ 1 / (1 - s)
    }
  }
  for (double s : {1.0, 1.0 + 1e-12, 1.5, 10.0}) {
    const Params p = at_ratio(base, s);
    EXPECT_FALSE(z_max_eq8(p).arrests) << "psi / psi_c = " << s;
    EXPECT_FALSE(z_max_drag(p).has_value());
  }
}

TEST(ModelEq8, PsiCIsTheClosedForm) {
  const Params p;
  const Groups g = groups(p);
  EXPECT_NEAR(psi_c(p), p.C_D * 6 * (1 - p.eps) * (p.D / p.d_i) / (4 * p.mu_w * p.K), 1e-12 * psi_c(p));
  EXPECT_DOUBLE_EQ(g.F_sat,
                   p.C_D * std::numbers::pi * p.d_i * p.d_i * (1 - p.eps) * p.rho_p * p.g * p.D / (4 * p.mu_w * p.K));
  // psi_c is exactly where m g = F_sat
  const Params q = at_ratio(p, 1.0);
  const Groups gq = groups(q);
  EXPECT_NEAR(gq.mass * q.g / gq.F_sat, 1.0, 1e-12);
}

TEST(ModelEq8, ExtremesAreFiniteMonotoneAndOrdered) {
  const double d_p = 0.005;
  const double psis[] = {1, 2, 5, 10, 20, 50, 100, 150, 200, 250, 300, 350};
  int cases = 0, no_arrest = 0;
  for (double zeta : {1.0, 2.0, 3.5, 5.0, 10.0, 20.0})
    for (double D_over : {2.0, 10.0, 100.0, 1000.0})
      for (double muK : {0.01, 0.1, 0.3, 1.0}) {
        Params p;
        p.d_i = zeta * d_p;
        p.D = D_over * p.d_i;
        p.mu_w = 1;
        p.K = muK;
        double last = 0;
        bool arrested_before = true;
        for (double psi : psis) {
          p.rho_p = p.rho_i / psi;
          ++cases;
          const Arrest a = z_max_eq8(p);
          const double z10 = z_max_eq10(p);
          ASSERT_TRUE(std::isfinite(z10) && z10 > 0);
          ASSERT_TRUE(std::isfinite(psi_c(p)) && psi_c(p) > 0);
          if (!a.arrests) {
            ++no_arrest;
            EXPECT_GE(psi, psi_c(p));
            arrested_before = false;
            continue;
          }
          ASSERT_TRUE(arrested_before) << "an arrest above a psi without one";
          ASSERT_TRUE(std::isfinite(a.z_max) && a.z_max > 0) << zeta << " " << D_over << " " << muK << " " << psi;
          EXPECT_GT(a.z_max, last) << "Z_max grows with psi";
          EXPECT_GE(a.z_max, z10 * (1 - 1e-12)) << "Janssen saturation only deepens";
          last = a.z_max;
        }
      }
  EXPECT_EQ(cases, 6 * 4 * 4 * 12);
  EXPECT_GT(no_arrest, 0);  // the grid reaches beyond psi_c somewhere (D = 2 d_i, mu_w K = 1)
  // Z_max grows with d_i at fixed D (where it arrests)
  for (double D : {0.05, 0.5, 5.0, 100.0})
    for (double psi : {1.0, 10.0, 100.0, 350.0}) {
      double last = 0;
      for (double zeta = 1; zeta <= 20; zeta += 1) {
        Params p;
        p.d_i = zeta * d_p;
        if (D < 2 * p.d_i) break;
        p.D = D;
        p.rho_p = p.rho_i / psi;
        const Arrest a = z_max_eq8(p);
        if (!a.arrests) break;
        EXPECT_GT(a.z_max, last) << "D " << D << " psi " << psi << " zeta " << zeta;
        last = a.z_max;
      }
    }
}

TEST(ModelTrajectory, StopsAtTheEnergyBalanceDepth) {
  // k = 0: the first stop is Eq. 8's root (the energy balance, Eq. 5), relative 1e-8 at rtol 1e-10
  for (double s : {0.01, 0.3, 0.9, 0.99}) {
    const Params p = at_ratio(Params{}, s);
    TrajectoryOptions o;
    o.t_max = 1e3;
    const Trajectory tr = integrate(p, o);
    ASSERT_EQ(tr.stop, Stop::arrested) << s;
    std::printf("[measured] ModelTrajectory stop depth / Eq. 8 at psi/psi_c = %g: %+.3e\n", s,
                tr.z_stop / z_max_eq8(p).z_max - 1);
    EXPECT_NEAR(tr.z_stop / z_max_eq8(p).z_max, 1.0, 1e-8) << "psi / psi_c = " << s;
    EXPECT_EQ(tr.v_stop, 0.0);
  }
}

TEST(ModelTrajectory, FollowsTheClosedFormSpeedWithDrag) {
  Params p = at_ratio(Params{}, 0.8);
  p.k = 0.05;  // kg/m: drag comparable to the weight at ~0.7 m/s
  TrajectoryOptions o;
  o.t_max = 1e3;
  const Trajectory tr = integrate(p, o);
  ASSERT_EQ(tr.stop, Stop::arrested);
  // v^2 against the closed form of v^2 (speed_squared), in units of g d_i: v = sqrt(v^2) is
  // ill-conditioned at the stop (dv/dz is infinite at the root), where a stop depth off by 2e-12
  // relative (checked below) would read as 3e-6 sqrt(g d_i) in v
  const double vref2 = p.g * p.d_i;
  double worst = 0;
  for (const TrajectoryPoint& q : tr.points)
    worst = std::max(worst, std::abs(q.v * q.v - speed_squared(p, q.z)) / vref2);
  std::printf("[measured] ModelTrajectory v^2(z) vs the closed form with drag: worst %.3e g d_i\n", worst);
  EXPECT_LT(worst, 1e-7);
  const auto zd = z_max_drag(p);
  ASSERT_TRUE(zd.has_value());
  EXPECT_NEAR(tr.z_stop / *zd, 1.0, 1e-7);
  EXPECT_LT(*zd, z_max_eq8(p).z_max);  // drag shortens the penetration
}

TEST(ModelTrajectory, ReachesTheTerminalVelocity) {
  Params p = at_ratio(Params{}, 1.5);  // beyond psi_c: no arrest
  p.k = 0.02;
  const auto vt = terminal_velocity(p);
  ASSERT_TRUE(vt.has_value());
  EXPECT_NEAR(*vt, std::sqrt((groups(p).mass * p.g - groups(p).F_sat) / p.k), 1e-12 * *vt);
  TrajectoryOptions o;
  o.t_max = 20;  // many relaxation times (d_1 / v_t ~ 0.1 s)
  const Trajectory tr = integrate(p, o);
  EXPECT_EQ(tr.stop, Stop::time_limit);
  // at z = 13 m the Janssen force is still e^(-z/L) ~ 1e-8 short of F_sat: exact closed form there
  EXPECT_NEAR(tr.v_stop / std::sqrt(speed_squared(p, tr.z_stop)), 1.0, 1e-9);
  EXPECT_NEAR(tr.v_stop / *vt, 1.0, 1e-7);
  // the closed form's limit is the same number
  EXPECT_NEAR(std::sqrt(speed_squared(p, 1e4)) / *vt, 1.0, 1e-9);
  // with a floor: stops there, at the speed the closed form gives at that depth
  o.depth_limit = 0.5;
  const Trajectory tb = integrate(p, o);
  ASSERT_EQ(tb.stop, Stop::bottom);
  EXPECT_DOUBLE_EQ(tb.z_stop, 0.5);
  EXPECT_NEAR(tb.v_stop / std::sqrt(speed_squared(p, 0.5)), 1.0, 1e-8);
  // without drag beyond psi_c: no terminal velocity, it keeps accelerating
  p.k = 0;
  EXPECT_FALSE(terminal_velocity(p).has_value());
}

TEST(ModelTrajectory, ShallowLimitIsTheHarmonicHalfPeriod) {
  // xi_b -> 0: F_r -> C_D A rho_b g z, a linear spring: z = Z/2 (1 - cos w t), stop at t = pi / w
  Params p;
  p.mu_w = 1e-4;
  p.K = 1e-4;
  const Groups g = groups(p);
  const double w = std::sqrt(p.C_D * g.area * g.rho_b * p.g / g.mass);
  TrajectoryOptions o;
  o.t_max = 1e3;
  const Trajectory tr = integrate(p, o);
  ASSERT_EQ(tr.stop, Stop::arrested);
  const double x = z_max_eq8(p).x;  // ~4e-8: the Janssen correction is O(x)
  std::printf("[measured] ModelTrajectory shallow limit: t_stop / half period %+.3e, z_stop / Eq. 10 %+.3e\n",
              tr.t_stop * w / std::numbers::pi - 1, tr.z_stop / z_max_eq10(p) - 1);
  EXPECT_NEAR(tr.t_stop * w / std::numbers::pi, 1.0, 1e-7 + x);
  EXPECT_NEAR(tr.z_stop / z_max_eq10(p), 1.0, 1e-7 + x);
}

TEST(ModelTrajectory, ErrorFallsWithTheTolerance) {
  const Params p = at_ratio(Params{}, 0.5);
  const double exact = z_max_eq8(p).z_max;
  double last = 1;
  for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
    TrajectoryOptions o;
    o.t_max = 1e3;
    o.rtol = rtol;
    const double err = std::abs(integrate(p, o).z_stop / exact - 1);
    EXPECT_LT(err, 100 * rtol) << rtol;
    EXPECT_LE(err, last);
    last = err;
  }
}

TEST(ModelTrajectory, SampledTimesAreExactAndHeldAfterTheStop) {
  const Params p = at_ratio(Params{}, 0.5);
  TrajectoryOptions o;
  for (int i = 0; i <= 400; ++i) o.times.push_back(i * 0.005);
  o.t_max = 2.0;
  const Trajectory tr = integrate(p, o);
  ASSERT_EQ(tr.points.size(), o.times.size());
  for (std::size_t i = 0; i < o.times.size(); ++i) EXPECT_EQ(tr.points[i].t, o.times[i]);
  ASSERT_EQ(tr.stop, Stop::arrested);
  ASSERT_LT(tr.t_stop, 2.0);
  EXPECT_EQ(tr.points.back().z, tr.z_stop);
  EXPECT_EQ(tr.points.back().v, 0.0);
  // the free-running and sampled integrations agree on the stop depth
  TrajectoryOptions f;
  f.t_max = 2.0;
  EXPECT_NEAR(integrate(p, f).z_stop / tr.z_stop, 1.0, 1e-8);
}

TEST(ModelFit, RecoversCDFromNoisyZmaxVsPsi) {
  Rng rng(7);
  const double cd_true = 2.3, noise = 0.02;  // 2 % multiplicative noise
  std::vector<ZmaxPoint> pts;
  for (double zeta : {2.0, 3.5})
    for (double psi : {10.0, 25.0, 50.0, 75.0, 100.0, 150.0, 200.0, 300.0}) {
      Params p;
      p.d_i = zeta * 0.005;
      p.rho_p = p.rho_i / psi;
      p.C_D = cd_true;
      const Arrest a = z_max_eq8(p);
      if (!a.arrests) continue;
      pts.push_back({p, a.z_max * (1 + noise * gauss(rng)), "synthetic"});
    }
  ASSERT_GE(pts.size(), 12u);
  for (auto& q : pts) q.p.C_D = 1;  // ignored by the fit
  const FitResult f = fit_zmax(pts);
  EXPECT_TRUE(f.converged);
  EXPECT_GT(f.sigma_C_D, 0);
  EXPECT_LT(f.sigma_C_D / f.C_D, 0.02);
  EXPECT_NEAR(f.C_D, cd_true, 3 * f.sigma_C_D);
  std::printf("[measured] ModelFit C_D from Z_max (2 %% noise): %.4f vs %.4f (%+.2f %%)\n", f.C_D, cd_true,
              100 * (f.C_D / cd_true - 1));
  EXPECT_NEAR(f.C_D / cd_true, 1.0, 0.02);
  EXPECT_NEAR(f.rms, noise, 0.5 * noise);
  // exact data: exact C_D
  for (auto& q : pts) {
    Params p = q.p;
    p.C_D = cd_true;
    q.z_max = z_max_eq8(p).z_max;
  }
  const FitResult e = fit_zmax(pts);
  EXPECT_NEAR(e.C_D / cd_true, 1.0, 1e-9);
  EXPECT_LT(e.rms, 1e-9);
}

TEST(ModelFit, RecoversCDAndKFromNoisyCurves) {
  Rng rng(11);
  const double cd_true = 2.0, k_true = 0.04, noise = 2e-4;  // m
  std::vector<Curve> curves;
  for (double psi : {100.0, 300.0, 1000.0}) {  // the last is beyond psi_c = 708 (C_D = 2): to the floor
    Params p;
    p.rho_p = p.rho_i / psi;
    p.C_D = cd_true;
    p.k = k_true;
    Curve c;
    c.p = p;
    c.depth_limit = 0.8;
    for (int i = 0; i <= 600; ++i) c.t.push_back(i * 1e-3);
    TrajectoryOptions o;
    o.times = c.t;
    o.t_max = c.t.back() + 1e-9;
    o.depth_limit = c.depth_limit;
    for (const TrajectoryPoint& q : integrate(p, o).points) c.z.push_back(q.z + noise * gauss(rng));
    c.p.C_D = 0;  // unknown: the fit starts from Eq. 10
    c.p.k = 0;
    c.label = "psi " + std::to_string(psi);
    curves.push_back(c);
  }
  const FitResult f = fit_curves(curves, true);
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.C_D, cd_true, 4 * f.sigma_C_D);
  EXPECT_NEAR(f.k, k_true, 4 * f.sigma_k);
  std::printf("[measured] ModelFit curves: C_D %.4f vs %.4f (%+.2f %%), k %.5f vs %.5f (%+.2f %%)\n", f.C_D, cd_true,
              100 * (f.C_D / cd_true - 1), f.k, k_true, 100 * (f.k / k_true - 1));
  EXPECT_NEAR(f.C_D / cd_true, 1.0, 0.01);
  EXPECT_NEAR(f.k / k_true, 1.0, 0.05);
  EXPECT_NEAR(f.rms, noise, 0.1 * noise);
  // C_D alone from the same curves without drag in the data
  for (Curve& c : curves) {
    Params p = c.p;
    p.C_D = cd_true;
    p.k = 0;
    TrajectoryOptions o;
    o.times = c.t;
    o.t_max = c.t.back() + 1e-9;
    o.depth_limit = c.depth_limit;
    c.z.clear();
    for (const TrajectoryPoint& q : integrate(p, o).points) c.z.push_back(q.z);
  }
  const FitResult g = fit_curves(curves, false);
  EXPECT_NEAR(g.C_D / cd_true, 1.0, 1e-6);
  EXPECT_FALSE(g.fitted_k);
}

TEST(ModelSlab, TheSlabAreaIsDiTAndScalesEveryGroupByOneOverPiZeta) {
  // A = d_i t: the resistance, psi_c and Eq. 10 are the paper's with C_D a, a = t / (pi d_i)
  Params p;  // d_i = 10 mm
  Params s = p;
  s.slab = 0.005;  // one layer of 5 mm grains: zeta = 2, a = 1 / (2 pi)
  const double a = 0.005 / (std::numbers::pi * 0.01);
  EXPECT_NEAR(groups(s).area, 0.01 * 0.005, 1e-18);
  EXPECT_NEAR(groups(s).a, a, 1e-16);
  EXPECT_NEAR(resistance(s, 0.1) / resistance(p, 0.1), a, 1e-14);
  EXPECT_NEAR(psi_c(s) / psi_c(p), a, 1e-14);
  EXPECT_NEAR(z_max_eq10(s) / z_max_eq10(p), 1 / a, 1e-14);
  // Eq. 8 with the slab equals Eq. 8 with the paper's area at C_D a (the same group)
  Params q = p;
  q.C_D = p.C_D * a;
  s.rho_p = q.rho_p = 4900.0 / 3;  // psi = 3, below both psi_c
  ASSERT_TRUE(z_max_eq8(s).arrests);
  EXPECT_NEAR(z_max_eq8(s).z_max / z_max_eq8(q).z_max, 1.0, 1e-14);
}

TEST(ModelSlab, TheTrajectoryStopsAtTheSlabModelsEnergyBalanceDepth) {
  // the integrator sees the same area: its stop depth is Eq. 8's root under the slab area
  Params p;
  p.slab = 0.005;
  p.rho_p = 4900.0 / 5;
  const Arrest ar = z_max_eq8(p);
  ASSERT_TRUE(ar.arrests);
  TrajectoryOptions o;
  o.t_max = 1e3;
  const Trajectory tr = integrate(p, o);
  ASSERT_EQ(tr.stop, Stop::arrested);
  EXPECT_NEAR(tr.z_stop / ar.z_max, 1.0, 1e-7);
  // and Z_max / d_i grows as zeta at fixed psi in the shallow limit (Eq. 10: 2 pi zeta psi / (C delta_b))
  Params w = p;
  w.mu_w = w.K = 1e-4;  // no Janssen saturation
  const double z1 = z_max_eq8(w).z_max;
  w.slab = 0.0025;  // half the grain: twice the zeta
  EXPECT_NEAR(z_max_eq8(w).z_max / z1, 2.0, 1e-6);
}

TEST(ModelSlab, TheFitRecoversOneCForTwoZetasWhereOnePaperCDCannot) {
  // Z_max made with the slab area, C = 12 (the 8k map's value), at zeta 2 and 3.5 over psi 3-60
  std::vector<ZmaxPoint> slab, paper;
  for (double zeta : {2.0, 3.5})
    for (double psi : {3.0, 10.0, 30.0, 60.0}) {
      Params p = slab_case(zeta, psi, 12);
      const Arrest ar = z_max_eq8(p);
      ASSERT_TRUE(ar.arrests) << zeta << " " << psi;
      slab.push_back({p, ar.z_max, ""});
      p.slab = 0;
      paper.push_back({p, ar.z_max, ""});
    }
  const FitResult fs = fit_zmax(slab), fp = fit_zmax(paper);
  EXPECT_NEAR(fs.C_D / 12, 1.0, 1e-5);
  EXPECT_LT(fs.rms, 1e-6);
  EXPECT_GT(fp.rms, 0.1) << "one paper C_D fits both zetas only to " << fp.rms;
}

TEST(ModelSlab, CAndTheJanssenRatioKAreFittedBackTogether) {
  // Z_max made with the slab area, C = 10 and K = 0.2 (D = 0.24 m, zeta 1.5-5, psi 3-100, all
  // arresting): fit_zmax_with_K recovers both; C alone at the default K = 0.5 cannot fit them
  std::vector<ZmaxPoint> pts;
  for (double zeta : {1.5, 2.5, 5.0})
    for (double psi : {3.0, 10.0, 30.0, 60.0}) {
      Params p = slab_case(zeta, psi, 10);
      p.K = 0.2;
      const Arrest ar = z_max_eq8(p);
      ASSERT_TRUE(ar.arrests) << zeta << " " << psi;
      p.K = 0.5;  // the fit must find it
      pts.push_back({p, ar.z_max, ""});
    }
  const FitResult f = fit_zmax_with_K(pts);
  ASSERT_TRUE(f.fitted_K);
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.K / 0.2, 1.0, 1e-5);
  EXPECT_NEAR(f.C_D / 10, 1.0, 1e-5);
  EXPECT_LT(f.rms, 1e-6);
  EXPECT_GT(fit_zmax(pts).rms, 0.02);
  EXPECT_THROW(fit_zmax_with_K({pts[0], pts[1]}), ParameterError);
}

TEST(ModelInput, BadParametersAreRefusedByName) {
  auto refused = [](Params p, const char* key) {
    try {
      (void)z_max_eq8(p);
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      return true;
    }
    return false;
  };
  Params p;
  p.rho_p = -49;
  EXPECT_TRUE(refused(p, "rho_p"));
  p = {};
  p.rho_i = 0;
  EXPECT_TRUE(refused(p, "rho_i"));
  for (double eps : {0.0, 1.0, -0.1, 1.5, std::nan("")}) {
    p = {};
    p.eps = eps;
    EXPECT_TRUE(refused(p, "eps")) << eps;
  }
  p = {};
  p.D = 0;
  EXPECT_TRUE(refused(p, "D"));
  p = {};
  p.k = -1;
  EXPECT_TRUE(refused(p, "k"));
  p = {};
  p.mu_w = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(refused(p, "mu_w"));
  for (double t : {-0.001, std::nan(""), std::numeric_limits<double>::infinity()}) {
    p = {};
    p.slab = t;
    EXPECT_TRUE(refused(p, "slab")) << t;
  }
  EXPECT_THROW((void)janssen_stress(Params{}, -1.0), ParameterError);
  EXPECT_THROW(fit_zmax({}), ParameterError);
  EXPECT_THROW(fit_curves({}, true), ParameterError);
  TrajectoryOptions o;
  o.times = {0.1, 0.05};
  EXPECT_THROW(integrate(Params{}, o), ParameterError);
}
