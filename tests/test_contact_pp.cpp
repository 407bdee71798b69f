// Particle-particle tangential and rolling contact physics against closed forms (no walls in the
// contact under test):
//  - the mixed moduli of one material pair, computed by hand;
//  - oblique impact of two equal spheres: gross sliding (Coulomb cap, impulse ratio mu), sticking
//    with the linear law (tangential restitution -1), and the Hertz-Mindlin no-slip regime
//    (k_t = 8 G* a) against the contact ODE integrated here;
//  - a sphere sliding on a fixed sphere: deceleration mu g, slip time 2 v0 / (7 mu g), 5/7 v0,
//    the tangential-spring energy bounded by (mu F_n)^2 / (2 k_t);
//  - rolling resistance between two particles: 5/7 mu_r g R*/r.
// Every expected value is computed here (tests/closed_forms.h), never by the simulator's helpers.
#include <gtest/gtest.h>

#include <cstdio>

#include "tests/closed_forms.h"
#include "tests/helpers.h"

namespace qs {
namespace {

using test::cf::E_star;
using test::cf::G_star;
using test::cf::sphere_mass;
constexpr double g = 9.81;

// ---- mixed moduli, by hand ---------------------------------------------------------------------

TEST(Moduli, BedIntruderPairByHand) {
  // bed E = 3.37 GPa, nu = 0.15; intruder E = 210 GPa, nu = 0.3 (the paper's materials)
  //   (1 - 0.15^2) / 3.37e9 = 0.9775 / 3.37e9 = 2.900593e-10 1/Pa
  //   (1 - 0.3^2) / 210e9   = 0.91 / 210e9    = 4.333333e-12 1/Pa
  //   E* = 1 / 2.943927e-10 = 3.396824e9 Pa                                  [Johnson eq. 4.22]
  //   G_bed = 3.37e9 / 2.3 = 1.465217e9 Pa, G_intruder = 210e9 / 2.6 = 8.076923e10 Pa
  //   (2 - 0.15) / 1.465217e9 = 1.262611e-9, (2 - 0.3) / 8.076923e10 = 2.104762e-11
  //   G* = 1 / 1.283659e-9 = 7.790232e8 Pa                                    [Mindlin 1949]
  //   Mindlin k_t / S_n = 8 G* a / (2 E* a) = 4 G* / E* = 0.917355
  const double E_hand = 3.396824e9, G_hand = 7.790232e8, kt_hand = 0.917355;
  EXPECT_NEAR(E_star(3.37e9, 0.15, 210e9, 0.3), E_hand, 1e-6 * E_hand);
  EXPECT_NEAR(G_star(3.37e9, 0.15, 210e9, 0.3), G_hand, 1e-6 * G_hand);
  WorldSpec<2> s;
  s.config = test::no_gravity();
  s.materials = {test::bed_material(), test::intruder_material()};
  ParticleSpec<2> a, b;
  b.x = {0.1, 0.0};
  b.material = 1;
  s.particles = {a, b};
  const World<2, double> w(s);
  for (auto [i, j] : {std::pair{0, 1}, std::pair{1, 0}}) {
    EXPECT_NEAR(w.coeffs(i, j).E_eff, E_hand, 1e-6 * E_hand) << "the simulator's E* rule";
    EXPECT_NEAR(w.coeffs(i, j).kt_factor, kt_hand, 1e-6 * kt_hand) << "the simulator's G* rule";
  }
  std::printf("[measured] Moduli: E* = %.7g Pa (hand %.7g), 4 G*/E* = %.7g (hand %.7g)\n", w.coeffs(0, 1).E_eff, E_hand,
              w.coeffs(0, 1).kt_factor, kt_hand);
}

// ---- oblique impact of two equal spheres ---------------------------------------------------------
//
// Spheres i (left) and j (right), radius r, mass m, no spin, relative velocity V of j towards i at
// angle theta from the line of centres. Normal impulse J_n = m*/ (1 + e) V cos(theta), m* = m/2.
// The slip velocity of the contact points is v_s = v_t,rel - r (w_i + w_j); a tangential impulse
// J_t changes it by J_t (1/m_i + 1/m_j + r^2/I_i + r^2/I_j) = 7 J_t / m (I = 2/5 m r^2), and the
// centres' relative tangential velocity by 2 J_t / m.

struct Oblique {
  double vn0, vt0, vn1, vt1;  // relative (i minus j) normal / tangential velocity of the centres, before/after
  double vs0, vs1;            // contact slip velocity before/after
  double wi, wj;              // spins after, rad/s
  double max_ratio;           // max |F_t| / F_n over the contact
};

Oblique oblique_impact(const Material& m, double r, double V, double theta_deg, NormalLaw law, double dt_fraction) {
  const double th = theta_deg * std::numbers::pi / 180;
  WorldSpec<2> s;
  s.config = test::no_gravity(law);
  s.config.dt.value = dt_fraction;
  // beta > 1 in the Hertz-Mindlin no-slip case: k_t = 8 G* a is applied to the total tangential
  // displacement, so an unloading contact returns more tangential energy than it took (+9 % here);
  // the energy-growth guard would stop that collision
  s.config.energy_check_every = 0;
  s.materials = {m};
  ParticleSpec<2> pi, pj;
  pi.radius = pj.radius = r;
  pj.x = {2 * r + 1e-7, 0.0};
  pi.v = {0.5 * V * std::cos(th), 0.5 * V * std::sin(th)};
  pj.v = {-pi.v[0], -pi.v[1]};
  s.particles = {pi, pj};
  World<2, double> w(s);
  auto frame = [&](double& nx, double& ny) {
    const auto& p = w.particles();
    const std::size_t a = w.slot_of(0), b = w.slot_of(1);
    const double dx = p.x[0][a] - p.x[0][b], dy = p.x[1][a] - p.x[1][b], d = std::hypot(dx, dy);
    nx = dx / d;  // from j to i
    ny = dy / d;
    return d - 2 * r;
  };
  auto rel = [&](double nx, double ny, double& vn, double& vt, double& vs) {
    const auto& p = w.particles();
    const std::size_t a = w.slot_of(0), b = w.slot_of(1);
    const double dvx = p.v[0][a] - p.v[0][b], dvy = p.v[1][a] - p.v[1][b];
    vn = dvx * nx + dvy * ny;
    vt = -dvx * ny + dvy * nx;  // t = perp(n)
    vs = vt - r * (p.w[0][a] + p.w[0][b]);
  };
  Oblique o{};
  double nx, ny, nx0 = 0, ny0 = 0;
  frame(nx, ny);
  bool touched = false;
  for (int k = 0; k < 2000000; ++k) {
    w.step(true);
    const double gap = frame(nx, ny);
    for (const auto& c : w.recorded_contacts()) {
      if (c.fn > 0) o.max_ratio = std::max(o.max_ratio, std::abs(double(c.ft)) / c.fn);
    }
    if (!touched && gap < 0) {
      touched = true;
      nx0 = nx;
      ny0 = ny;
    }
    if (touched && gap > 0) break;
  }
  EXPECT_TRUE(touched);
  // decompose before and after in the mean frame of first touch and separation (the line of
  // centres turns by about V sin(theta) t_c / 2r = 3e-4 rad over the contact here)
  const double mx = nx0 + nx, my = ny0 + ny, ml = std::hypot(mx, my);
  const double cx = mx / ml, cy = my / ml;
  // before: the initial velocities (no spin), i minus j = (V cos, V sin)
  const double dvx0 = V * std::cos(th), dvy0 = V * std::sin(th);
  o.vn0 = dvx0 * cx + dvy0 * cy;
  o.vt0 = -dvx0 * cy + dvy0 * cx;
  o.vs0 = o.vt0;
  rel(cx, cy, o.vn1, o.vt1, o.vs1);
  o.wi = w.particles().w[0][w.slot_of(0)];
  o.wj = w.particles().w[0][w.slot_of(1)];
  return o;
}

// Gross sliding throughout: the slip velocity cannot reverse when 7 mu J_n / m < v_s0, i.e.
// tan(theta) > 7/2 mu (1 + e) (Maw, Barber & Fawcett 1976; Thornton 1997: the "sliding
// throughout" regime). Then J_t = mu J_n exactly and
//   v_t' = v_t - 2 mu J_n / m = v_t - mu (1 + e) v_n,   w_i = w_j = mu J_n r / I = 5/4 mu (1 + e) v_n / r.
TEST(ObliqueImpact, LargeAnglesSlideThroughoutWithTheCoulombImpulse) {
  const double mu = 0.3, e = 0.5, r = 2.5e-3, V = 0.1;
  for (double theta : {65.0, 80.0}) {
    ASSERT_GT(std::tan(theta * std::numbers::pi / 180), 3.5 * mu * (1 + e)) << "in the sliding regime";
    const Oblique o = oblique_impact(test::bed_material(490.0, e, mu), r, V, theta, NormalLaw::hertz, 0.05);
    const double vn = std::abs(o.vn0);
    const double dvt_expect = mu * (1 + e) * vn, w_expect = 1.25 * mu * (1 + e) * vn / r;
    const double dvt = std::abs(o.vt0) - std::abs(o.vt1);
    std::printf(
        "[measured] ObliqueImpact sliding, theta = %g deg: e_n = %.4f, dv_t = %.5e m/s vs %.5e (%+.3f %%), "
        "w = %.4f rad/s vs %.4f (%+.3f %%), max |F_t|/F_n = %.6f (mu = %g)\n",
        theta, std::abs(o.vn1) / vn, dvt, dvt_expect, 100 * (dvt / dvt_expect - 1), std::abs(o.wi), w_expect,
        100 * (std::abs(o.wi) / w_expect - 1), o.max_ratio, mu);
    EXPECT_NEAR(std::abs(o.vn1) / vn, e, 0.01 * e) << "normal restitution";
    EXPECT_NEAR(dvt, dvt_expect, 0.01 * dvt_expect) << "tangential impulse = mu x normal impulse";
    EXPECT_NEAR(std::abs(o.wi), w_expect, 0.01 * w_expect);
    EXPECT_NEAR(o.wi, o.wj, 1e-9 * w_expect) << "equal spins of equal spheres";
    EXPECT_GT(o.vs1 * o.vs0, 0.0) << "the slip did not reverse";
    EXPECT_LE(o.max_ratio, mu * (1 + 1e-9)) << "|F_t| <= mu F_n at every step";
  }
}

// Sticking, linear law (Cundall & Strack 1979), e = 1: with k_t = 2/7 k_n the tangential
// oscillator of the contact points, m_t = m/7, has the frequency of the normal one, m_n = m/2:
// sqrt(k_t / m_t) = sqrt(2 k_n / m). Both start at zero displacement and |F_t| / F_n = 2/7 tan(theta)
// stays constant, so for 2/7 tan(theta) < mu the contact sticks throughout and the slip velocity
// is exactly reversed after one normal half period: tangential restitution beta = -1 (the first
// and last steps, where F_n is near 0, touch the cap: a discretisation effect of O(dt)), i.e.
//   J_t = 2/7 m v_s0,  v_t' = 3/7 v_t,  w_i = w_j = 5/7 v_t / r.
TEST(ObliqueImpact, SmallAnglesStickAndReverseTheSlipLinearLaw) {
  const double mu = 0.5, r = 2.5e-3, V = 0.1;
  for (double theta : {20.0, 50.0}) {
    ASSERT_LT(2.0 / 7.0 * std::tan(theta * std::numbers::pi / 180), mu) << "in the sticking regime";
    const Oblique o = oblique_impact(test::bed_material(490.0, 1.0, mu), r, V, theta, NormalLaw::linear, 0.02);
    const double beta = o.vs1 / o.vs0;
    std::printf(
        "[measured] ObliqueImpact sticking (linear), theta = %g deg: beta = %.5f vs -1, v_t'/v_t = %.5f vs "
        "3/7 = %.5f, |F_t|/F_n max %.5f vs 2/7 tan = %.5f\n",
        theta, beta, o.vt1 / o.vt0, 3.0 / 7.0, o.max_ratio, 2.0 / 7.0 * std::tan(theta * std::numbers::pi / 180));
    EXPECT_NEAR(beta, -1.0, 0.01);
    EXPECT_NEAR(o.vt1 / o.vt0, 3.0 / 7.0, 0.01 * 3.0 / 7.0);
    EXPECT_NEAR(std::abs(o.wi), 5.0 / 7.0 * std::abs(o.vt0) / r, 0.01 * 5.0 / 7.0 * std::abs(o.vt0) / r);
    EXPECT_NEAR(std::abs(o.vn1 / o.vn0), 1.0, 1e-3) << "e = 1";
  }
}

// Hertz-Mindlin, no slip (mu large): the normal and tangential motions of the contact obey
//   m_n delta'' = -4/3 E* sqrt(R*) delta^{3/2}          (Hertz, Johnson eq. 4.23)
//   m_t xi''    = -8 G* sqrt(R* delta) xi                (Mindlin 1949 no-slip stiffness, k_t = 8 G* a)
// with m_n = m/2, m_t = m/7, delta(0) = 0, delta'(0) = v_n, xi(0) = 0, xi'(0) = v_s0. The
// tangential restitution beta = xi'(t_c) / v_s0 follows from integrating these two equations here
// (RK4, 20,000 steps per contact); it depends only on 4 G*/E* and the mass ratio 7/2, not on the
// angle (Maw, Barber & Fawcett 1976 show the same independence in their no-slip limit).
double mindlin_beta(double Es, double Gs, double Reff, double m) {
  const double mn = m / 2, mt = m / 7, vn = 0.1, vs = 0.05;
  auto f = [&](const std::array<double, 4>& y) {
    const double d = std::max(y[0], 0.0);
    return std::array<double, 4>{y[1], -4.0 / 3.0 * Es * std::sqrt(Reff) * std::pow(d, 1.5) / mn, y[3],
                                 -8 * Gs * std::sqrt(Reff * d) * y[2] / mt};
  };
  const double tc = 2.94328 * test::cf::hertz_max_overlap(mn, Reff, Es, vn) / vn;
  const double h = tc / 20000;
  std::array<double, 4> y{0, vn, 0, vs};
  for (int k = 0; k < 40000; ++k) {
    auto add = [](std::array<double, 4> a, const std::array<double, 4>& b, double c) {
      for (int i = 0; i < 4; ++i) a[i] += c * b[i];
      return a;
    };
    const auto k1 = f(y), k2 = f(add(y, k1, h / 2)), k3 = f(add(y, k2, h / 2)), k4 = f(add(y, k3, h));
    const auto prev = y;
    for (int i = 0; i < 4; ++i) y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if (y[0] < 0) {
      const double s = prev[0] / (prev[0] - y[0]);  // interpolate to delta = 0
      return (prev[3] + s * (y[3] - prev[3])) / vs;
    }
  }
  ADD_FAILURE() << "the reference contact did not end";
  return 0;
}

// The tangential history is integrated to first order in dt (xi += v_t dt with the velocity
// predicted at the end of the step), so beta converges linearly: measured -0.061, -0.012 and
// -0.002 of v_s0 at 0.05, 0.01 and 0.002 t_R. The test runs at 0.01 and 0.002 t_R (two particles,
// a few thousand steps) and checks both the value and the first-order convergence.
TEST(ObliqueImpact, HertzMindlinNoSlipTangentialRestitution) {
  const double r = 2.5e-3, V = 0.1, rho = 490;
  Material m = test::bed_material(rho, 1.0, 1000.0);  // mu so large that the contact never slides
  const double beta_ref =
      mindlin_beta(E_star(m.E, m.nu, m.E, m.nu), G_star(m.E, m.nu, m.E, m.nu), r / 2, sphere_mass(r, rho));
  for (double theta : {15.0, 40.0}) {
    double err[2];
    int k = 0;
    for (double dt : {0.01, 0.002}) {
      const Oblique o = oblique_impact(m, r, V, theta, NormalLaw::hertz, dt);
      const double beta = o.vs1 / o.vs0;
      err[k++] = beta - beta_ref;
      std::printf(
          "[measured] ObliqueImpact Hertz-Mindlin no-slip, theta = %g deg, dt = %g t_R: beta = %.5f vs ODE "
          "%.5f (%+.4f of v_s0)\n",
          theta, dt, beta, beta_ref, beta - beta_ref);
    }
    EXPECT_LT(std::abs(err[1]), 0.005) << "tangential restitution at 0.002 t_R, theta = " << theta;
    EXPECT_LT(std::abs(err[0]), 0.02) << "tangential restitution at 0.01 t_R, theta = " << theta;
    EXPECT_GT(std::abs(err[0]), 2.5 * std::abs(err[1])) << "first-order convergence towards the ODE";
  }
  // the regime is not trivial: beta is neither -1 (the linear law's) nor 0
  EXPECT_GT(std::abs(beta_ref + 1), 0.5);
  EXPECT_GT(std::abs(beta_ref), 0.5);
}

// ---- a sphere on a fixed sphere ---------------------------------------------------------------
//
// The "fixed" sphere: radius 100 m, mass 1000 kg (10^8 times the small one), resting on a
// frictionless floor; over the few millimetres the small sphere travels its surface is flat to
// 1e-5 rad. Both start at their static Hertz overlaps (computed here), so nothing oscillates; e = 1.
struct OnSphere {
  WorldSpec<2> spec;
  double r, m, Reff, Es, Gs, y_small;
};

OnSphere sphere_on_sphere(double mu, double mu_r, double x0) {
  OnSphere o;
  const double R = 100, M = 1000;
  o.r = 2.5e-3;
  Material small = test::bed_material(490.0, 1.0, mu), big = small, floor = small;
  small.rolling_friction = big.rolling_friction = mu_r;
  big.name = "fixed";
  big.rho = M / sphere_mass(R, 1.0);
  floor.name = "floor";
  floor.friction = 0;
  o.m = sphere_mass(o.r, 490.0);
  o.Reff = o.r * R / (o.r + R);
  o.Es = E_star(small.E, small.nu, big.E, big.nu);
  o.Gs = G_star(small.E, small.nu, big.E, big.nu);
  const double d_floor = test::cf::hertz_static_overlap((M + o.m) * g, R, E_star(big.E, big.nu, floor.E, floor.nu));
  const double d_top = test::cf::hertz_static_overlap(o.m * g, o.Reff, o.Es);
  auto& s = o.spec;
  s.config.rolling = mu_r > 0;
  s.materials = {small, big, floor};
  ParticleSpec<2> p, q;
  q.radius = R;
  q.material = 1;
  q.x = {0.0, R - d_floor};
  p.radius = o.r;
  const double dist = R + o.r - d_top;
  p.x = {x0, q.x[1] + std::sqrt(dist * dist - x0 * x0)};
  s.particles = {p, q};
  s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 2}};
  o.y_small = p.x[1];
  return o;
}

// Sliding: friction mu m g decelerates the centre, dv/dt = -mu g, and spins the sphere up,
// r dw/dt = -5/2 mu g, until the slip v + w r vanishes at t* = 2 v0 / (7 mu g), with v = 5/7 v0
// then (Routh). Over the slide the spring sits at the Coulomb cap, so its energy is
// 1/2 k_t xi^2 = (mu F_n)^2 / (2 k_t) and never more (k_t = 8 G* sqrt(R* delta)).
TEST(SphereOnSphere, SlidingDeceleratesAtMuGAndRollsAfterTwoSeventhsV0OverMuG) {
  for (double mu : {0.2, 0.5}) {
    OnSphere o = sphere_on_sphere(mu, 0.0, 0.0);
    World<2, double> w(o.spec);
    const double v0 = 0.2, t_slip = 2 * v0 / (7 * mu * g);
    w.set_velocity(0, {v0, 0.0}, {0.0});
    double t_end_slip = -1, sx = 0, sy = 0, sxx = 0, sxy = 0, worst_energy = 0;
    int nfit = 0;
    const std::int64_t steps = static_cast<std::int64_t>(1.5 * t_slip / w.dt());
    for (std::int64_t k = 0; k < steps; ++k) {
      w.step(true);
      const std::size_t a = w.slot_of(0);
      const double t = w.time(), v = w.particles().v[0][a];
      for (const auto& c : w.recorded_contacts()) {
        if (c.wall || c.fn <= 0) continue;
        if (t_end_slip < 0 && std::abs(double(c.ft)) < (1 - 1e-6) * mu * c.fn) t_end_slip = t;
        // the spring energy against its bound, from this contact's own overlap
        const double kt = 8 * o.Gs * std::sqrt(o.Reff * c.delta),
                     Fn = 4.0 / 3.0 * o.Es * std::sqrt(o.Reff) * std::pow(double(c.delta), 1.5);
        const double bound = (mu * Fn) * (mu * Fn) / (2 * kt);
        worst_energy = std::max(worst_energy, w.energy().tangential / bound);
      }
      if (t > 0.1 * t_slip && t < 0.9 * t_slip) {
        sx += t;
        sy += v;
        sxx += t * t;
        sxy += t * v;
        ++nfit;
      }
    }
    const double slope = (nfit * sxy - sx * sy) / (nfit * sxx - sx * sx);
    const auto& p = w.particles();
    const std::size_t a = w.slot_of(0);
    std::printf(
        "[measured] SphereOnSphere sliding mu = %g: dv/dt = %.5f m/s^2 vs -mu g = %.5f (%+.3f %%), slip "
        "ends at %.5e s vs 2 v0/(7 mu g) = %.5e (%+.3f %%), v_end/v0 = %.5f vs 5/7, spring energy / bound "
        "max %.6f\n",
        mu, slope, -mu * g, 100 * (slope / (-mu * g) - 1), t_end_slip, t_slip, 100 * (t_end_slip / t_slip - 1),
        p.v[0][a] / v0, worst_energy);
    EXPECT_NEAR(slope, -mu * g, 0.005 * mu * g);
    EXPECT_NEAR(t_end_slip, t_slip, 0.01 * t_slip);
    EXPECT_NEAR(p.v[0][a], 5.0 / 7.0 * v0, 0.005 * 5.0 / 7.0 * v0);
    EXPECT_NEAR(-p.w[0][a] * o.r, p.v[0][a], 1e-3 * v0) << "rolling without slip";
    EXPECT_LE(worst_energy, 1 + 1e-6) << "tangential spring energy above (mu F_n)^2 / (2 k_t)";
    EXPECT_GT(worst_energy, 0.99) << "the spring reached its cap while sliding";
  }
}

// Rolling resistance between two particles (the spring-dashpot-slider: torque R* mu_r F_n once
// the rolling spring has slid): rolling without slip, (m + I / r^2) dv/dt = -M / r with
// M = mu_r R* m g, so dv/dt = -5/7 mu_r g R* / r. The sphere starts 2.5 mm before the apex and
// passes it half way, so the big sphere's slope (1e-5 rad) cancels to first order.
TEST(SphereOnSphere, RollingResistanceBetweenTwoParticlesDeceleratesAtFiveSeventhsMuRG) {
  const double mu_r = 0.05, v0 = 0.2;
  OnSphere o = sphere_on_sphere(0.8, mu_r, -2.5e-3);
  World<2, double> w(o.spec);
  w.set_velocity(0, {v0, 0.0}, {-v0 / o.r});
  w.run(2000);  // the rolling spring loads up to its cap
  const double t1 = w.time(), v1 = w.particles().v[0][w.slot_of(0)];
  w.run(static_cast<std::int64_t>(0.025 / w.dt()));
  const double a = (w.particles().v[0][w.slot_of(0)] - v1) / (w.time() - t1);
  const double expect = -5.0 / 7.0 * mu_r * g * o.Reff / o.r;
  std::printf("[measured] SphereOnSphere rolling: dv/dt = %.6f m/s^2 vs -5/7 mu_r g R*/r = %.6f (%+.3f %%)\n", a,
              expect, 100 * (a / expect - 1));
  EXPECT_NEAR(a, expect, 0.01 * std::abs(expect));
  const auto& p = w.particles();
  EXPECT_NEAR(-p.w[0][w.slot_of(0)] * o.r, p.v[0][w.slot_of(0)], 1e-3 * v0) << "still rolling without slip";
}

}  // namespace
}  // namespace qs
