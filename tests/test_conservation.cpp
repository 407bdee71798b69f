// Verification 3, 4 and 5: energy conservation and second order, sliding-to-rolling at 5/7,
// static Hertz overlap; plus the rolling-resistance piece against its closed form.
#include <gtest/gtest.h>

#include "sim/bed.h"
#include "sim/timestep.h"
#include "tests/closed_forms.h"
#include "tests/helpers.h"

namespace qs {
namespace {

// A closed box (four walls) of a few hundred elastic, frictionless particles, no gravity,
// random velocities: nothing dissipates, so the total energy is a constant of motion.
WorldSpec<2> elastic_gas(double dt_fraction) {
  WorldSpec<2> s;
  s.config = test::no_gravity();
  s.config.dt.value = dt_fraction;
  s.materials = {test::bed_material(49.0, 1.0, 0.0)};
  BedGenSpec b;
  b.count = 300;
  b.width = 0.1;
  b.lattice_gap = 0.05;
  b.speed = 0.5;
  b.seed = 7;
  s.particles = generate_bed(b);
  double top = 0;
  for (const auto& p : s.particles) top = std::max(top, p.x[1] + p.radius);
  s.walls = box_walls(b.width, 0.0, 0);
  s.walls.push_back(WallSpec<2>{"ceiling", {0.0, top + 1e-4}, {0.0, -1.0}, 0});
  return s;
}

struct Drift {
  double max_rel;  // max |E(t) - E(0)| / E(0)
  std::int64_t steps;
};

Drift energy_drift(double dt_fraction, double t_end) {
  World<2, double> w(elastic_gas(dt_fraction));
  const double e0 = w.energy().total();
  const std::int64_t steps = static_cast<std::int64_t>(std::llround(t_end / w.dt()));
  const std::int64_t every = std::max<std::int64_t>(1, steps / 200);
  double worst = 0;
  for (std::int64_t k = 1; k <= steps; ++k) {
    w.step();
    if (k % every == 0) worst = std::max(worst, std::abs(w.energy().total() - e0) / e0);
  }
  return {worst, steps};
}

TEST(Energy, ElasticFrictionlessBoxConservesEnergyAtSecondOrder) {
  // 1e5 steps at 0.2 t_R, then the same simulated time at half the step
  World<2, double> probe(elastic_gas(0.2));
  const double t_end = 1e5 * probe.dt();
  const Drift d1 = energy_drift(0.2, t_end);
  const Drift d2 = energy_drift(0.1, t_end);
  const Drift d3 = energy_drift(0.05, t_end);
  EXPECT_EQ(d1.steps, 100000);
  EXPECT_LT(d1.max_rel, 1e-3);
  const double r12 = d1.max_rel / d2.max_rel, r23 = d2.max_rel / d3.max_rel;
  std::printf("max energy error: %.3e at 0.2 t_R, %.3e at 0.1 t_R, %.3e at 0.05 t_R; ratios %.2f, %.2f\n", d1.max_rel,
              d2.max_rel, d3.max_rel, r12, r23);
  // second order: halving the step divides the error by about 4 once the contacts are resolved
  // (measured 3.4 from 0.1 to 0.05 t_R); from 0.2 to 0.1 t_R the error falls faster than that
  // (measured 5.7), the largest transient of the coarsest step being pre-asymptotic
  EXPECT_GT(r23, 3.0);
  EXPECT_LT(r23, 5.5);
  EXPECT_GT(r12, 3.0);
  EXPECT_LT(r12, 8.0);
}

TEST(Friction, SlidingSphereEndsRollingAtFiveSevenths) {
  for (double mu : {0.2, 0.5}) {
    WorldSpec<2> s;
    s.materials = {test::bed_material(49.0, 0.5, mu)};
    const double r = 2.5e-3;
    ParticleSpec<2> p;
    p.radius = r;
    p.x = {0.0, r};
    s.particles = {p};
    s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 0}};
    World<2, double> w(s);
    w.run(20000);  // come to rest on the floor
    const double v0 = 0.5;
    w.set_velocity(0, {v0, 0.0}, {0.0});
    // sliding lasts 2 v0 / (7 mu g); run well past it
    const double t_slide = 2 * v0 / (7 * mu * 9.81);
    w.run(static_cast<std::int64_t>(2 * t_slide / w.dt()));
    const auto& q = w.particles();
    std::printf("[measured] Friction mu = %g: v_end / v0 = %.5f vs 5/7 = %.5f (%+.3f %%)\n", mu, q.v[0][0] / v0,
                5.0 / 7.0, 100 * (q.v[0][0] / (5.0 / 7.0 * v0) - 1));
    EXPECT_NEAR(q.v[0][0], 5.0 / 7.0 * v0, 0.01 * 5.0 / 7.0 * v0) << "mu = " << mu;
    EXPECT_NEAR(-q.w[0][0] * r, q.v[0][0], 1e-3 * v0) << "rolling without slip";
  }
}

TEST(Static, RestingParticleSettlesToHertzOverlap) {
  // a bed particle and an intruder on a floor of bed material, under gravity
  for (int which = 0; which < 2; ++which) {
    WorldSpec<2> s;
    const Material bed = test::bed_material(490.0, 0.5), intr = test::intruder_material(0.5);
    s.materials = {bed, intr};
    const double r = which == 0 ? 2.5e-3 : 5e-3;
    ParticleSpec<2> p;
    p.radius = r;
    p.x = {0.0, r};
    p.material = which;
    s.particles = {p};
    s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 0}};
    World<2, double> w(s);
    w.run(200000);
    const double m = test::sphere_mass(r, which == 0 ? 490.0 : 4900.0);
    // Johnson eq. 4.23 inverted, E* by eq. 4.22 (tests/closed_forms.h), not the simulator's rule
    const Material& M = s.materials[which];
    const double expect = test::cf::hertz_static_overlap(m * 9.81, r, test::cf::E_star(M.E, M.nu, bed.E, bed.nu));
    const double delta = r - w.particles().x[1][0];
    std::printf("[measured] Static %s: overlap %.5e m vs %.5e m (%+.3f %%)\n", which == 0 ? "bed particle" : "intruder",
                delta, expect, 100 * (delta / expect - 1));
    EXPECT_NEAR(delta, expect, 0.01 * expect) << (which == 0 ? "bed particle" : "intruder");
    EXPECT_LT(std::abs(w.particles().v[1][0]), 1e-6) << "at rest";
  }
}

TEST(Rolling, ResistanceDeceleratesARollingSphereAtFiveSeventhsMuRG) {
  // constant rolling torque M = mu_r R m g on a sphere rolling without slip:
  // (I / R + m R) a = -M  =>  a = -5/7 mu_r g
  const double mu_r = 0.05, r = 2.5e-3, v0 = 0.2;
  WorldSpec<2> s;
  Material m = test::bed_material(490.0, 0.5, 0.8);
  m.rolling_friction = mu_r;
  s.materials = {m};
  s.config.rolling = true;
  ParticleSpec<2> p;
  p.radius = r;
  p.x = {0.0, r};
  s.particles = {p};
  s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 0}};
  World<2, double> w(s);
  w.run(20000);
  w.set_velocity(0, {v0, 0.0}, {-v0 / r});
  w.run(2000);  // let the rolling spring load up
  const double t1 = w.time(), v1 = w.particles().v[0][0];
  w.run(50000);
  const double a = (w.particles().v[0][0] - v1) / (w.time() - t1);
  const double expect = -5.0 / 7.0 * mu_r * 9.81;
  std::printf("[measured] Rolling (wall): a = %.5f m/s^2 vs %.5f (%+.3f %%)\n", a, expect, 100 * (a / expect - 1));
  EXPECT_NEAR(a, expect, 0.01 * std::abs(expect));
}

TEST(Rolling, OffByDefaultAndNoEffectWhenMuRZero) {
  SimConfig<2> c;
  EXPECT_FALSE(c.rolling);
  // a rolling sphere keeps its speed without the rolling piece
  WorldSpec<2> s;
  s.materials = {test::bed_material(490.0, 0.5, 0.8)};
  ParticleSpec<2> p;
  p.radius = 2.5e-3;
  p.x = {0.0, 2.5e-3};
  s.particles = {p};
  s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 0}};
  World<2, double> w(s);
  w.run(20000);
  w.set_velocity(0, {0.2, 0.0}, {-0.2 / 2.5e-3});
  w.run(50000);
  EXPECT_NEAR(w.particles().v[0][0], 0.2, 1e-4);
}

}  // namespace
}  // namespace qs
