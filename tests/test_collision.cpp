// Verification 1 and 2: binary collisions against closed forms.
//  1. rebound-to-impact speed ratio = e within 1 %, both laws, e in {0.1, 0.5, 0.9, 0.99},
//     impact speeds 0.01 .. 2 m/s;
//  2. Hertz contact duration at e = 1 = 2.87 (m*^2 / (R* E*^2 v))^{1/5} within 2 %, for
//     bed-bed, intruder-bed and particle-wall.
#include <gtest/gtest.h>

#include <tuple>

#include "sim/restitution.h"
#include "sim/timestep.h"
#include "tests/closed_forms.h"
#include "tests/helpers.h"

namespace qs {
namespace {

class Restitution : public ::testing::TestWithParam<std::tuple<NormalLaw, double, double>> {};

// Resolved step: 0.05 t_R for Hertz (about 120 steps per contact at 2 m/s), 0.01 t_R for the
// linear law, whose dashpot switches on discontinuously at first touch (an O(dt) error in e of
// about alpha omega dt / 2 per collision; README, "Accuracy of the restitution").
TEST_P(Restitution, ReboundRatioMatchesEWithin1Percent) {
  const auto [law, e, v] = GetParam();
  const Material m = test::bed_material(49.0, e, 0.5);
  auto spec = test::binary_collision(m, m, 2.5e-3, 2.5e-3, v, law);
  spec.config.dt.value = law == NormalLaw::hertz ? 0.05 : 0.01;
  World<2, double> w(spec);
  const test::CollisionResult r = test::collide(w, false, v);
  std::printf("[measured] Restitution %s e = %g v = %g m/s: rebound ratio %.5f (%+.3f %%)\n",
              law == NormalLaw::hertz ? "hertz" : "linear", e, v, r.ratio, 100 * (r.ratio / e - 1));
  EXPECT_NEAR(r.ratio, e, 0.01 * e) << "law " << (law == NormalLaw::hertz ? "hertz" : "linear") << " v = " << v;
}

// At the default step (0.2 t_R) the Hertz law keeps e within 1 % for e >= 0.5.
class RestitutionDefaultStep : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(RestitutionDefaultStep, HertzWithin1Percent) {
  const auto [e, v] = GetParam();
  const Material m = test::bed_material(49.0, e, 0.5);
  World<2, double> w(test::binary_collision(m, m, 2.5e-3, 2.5e-3, v, NormalLaw::hertz));
  ASSERT_DOUBLE_EQ(w.dt(), 0.2 * w.limits().rayleigh_min);
  const test::CollisionResult r = test::collide(w, false, v);
  std::printf("[measured] RestitutionDefaultStep e = %g v = %g m/s: rebound ratio %.5f (%+.3f %%)\n", e, v, r.ratio,
              100 * (r.ratio / e - 1));
  EXPECT_NEAR(r.ratio, e, 0.01 * e) << " v = " << v;
}

INSTANTIATE_TEST_SUITE_P(Hertz, RestitutionDefaultStep,
                         ::testing::Combine(::testing::Values(0.5, 0.9, 0.99),
                                            ::testing::Values(0.01, 0.1, 0.5, 1.0, 2.0)));

INSTANTIATE_TEST_SUITE_P(BothLaws, Restitution,
                         ::testing::Combine(::testing::Values(NormalLaw::hertz, NormalLaw::linear),
                                            ::testing::Values(0.1, 0.5, 0.9, 0.99),
                                            ::testing::Values(0.01, 0.1, 0.5, 1.0, 2.0)));

TEST(Restitution, IntruderBedPairMatchesMixedE) {
  // different materials: e_pair = sqrt(e_a e_b) (stated mixing rule)
  const Material bed = test::bed_material(49.0, 0.4), intr = test::intruder_material(0.9);
  World<2, double> w(test::binary_collision(intr, bed, 5e-3, 2.5e-3, 1.0, NormalLaw::hertz));
  const test::CollisionResult r = test::collide(w, false, 1.0);
  EXPECT_NEAR(r.ratio, std::sqrt(0.4 * 0.9), 0.01 * std::sqrt(0.36));
}

TEST(Restitution, CalibrationInvertsAndConverges) {
  for (NormalLaw law : {NormalLaw::hertz, NormalLaw::linear})
    for (double e : {0.05, 0.1, 0.5, 0.9, 0.99}) {
      const double a = alpha_for_restitution(law, e);
      EXPECT_NEAR(restitution_for_alpha(law, a), e, 1e-8);
    }
  // without the no-attraction clamp the linear law has e = exp(-pi c / sqrt(4 - c^2)), i.e.
  // c = -2 ln e / sqrt(ln^2 e + pi^2); the clamp cuts the attractive tail, which raises e, so the
  // calibrated alpha is slightly larger (0.2 % at e = 0.99)
  const double e = 0.99, l = std::log(e);
  const double closed = -2 * l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
  EXPECT_GT(alpha_for_restitution(NormalLaw::linear, e), closed);
  EXPECT_NEAR(alpha_for_restitution(NormalLaw::linear, e), closed, 0.005 * closed);
  const double a_unclamped = 1.0;  // check the integrator against the closed form where it applies:
  // with c = 1 the unclamped e is exp(-pi / sqrt(3)); the clamped one must be larger
  EXPECT_GT(restitution_for_alpha(NormalLaw::linear, a_unclamped), std::exp(-std::numbers::pi / std::sqrt(3.0)));
  // the LIGGGHTS closed form for Hertz, alpha = -2 sqrt(5/6) ln e / sqrt(ln^2 e + pi^2) (same
  // S_n = 2 E* sqrt(R* delta)), rebounds with an e clearly above the one asked for: this is why
  // quicksand calibrates
  const double l5 = std::log(0.5);
  const double lig = -2 * std::sqrt(5.0 / 6.0) * l5 / std::sqrt(l5 * l5 + std::numbers::pi * std::numbers::pi);
  EXPECT_GT(restitution_for_alpha(NormalLaw::hertz, lig), 0.52);
}

TEST(Restitution, ScaledIntegrationIsConverged) {
  // the calibration's own integrator: the undamped Hertz collision has the closed-form scaled
  // duration 2 * 1.4716 * (5/4)^{2/5} (Johnson eq. 11.24 in these units) and rebounds with e = 1
  const double t = scaled_contact_duration(NormalLaw::hertz, 0.0);
  EXPECT_NEAR(t, 2 * 1.4716 * std::pow(1.25, 0.4), 1e-4 * t);
  EXPECT_NEAR(restitution_for_alpha(NormalLaw::hertz, 0.0), 1.0, 1e-9);
  EXPECT_NEAR(scaled_contact_duration(NormalLaw::linear, 0.0), std::numbers::pi, 1e-6);
}

// ---- contact duration ----------------------------------------------------------------------

// The expected durations come from tests/closed_forms.h (Johnson eq. 11.24, E* by Johnson eq.
// 4.22), written independently of the simulator's effective_modulus() and timestep.h.
double expected_duration(double ma, double mb, double ra, double rb, double Eeff, double v) {
  const double meff = mb > 0 ? ma * mb / (ma + mb) : ma;
  const double Reff = rb > 0 ? ra * rb / (ra + rb) : ra;
  return test::cf::hertz_duration(meff, Reff, Eeff, v);
}

class Duration : public ::testing::TestWithParam<double> {};

TEST_P(Duration, BedBed) {
  const double v = GetParam();
  const Material m = test::bed_material(49.0, 1.0, 0.0);
  World<2, double> w(test::binary_collision(m, m, 2.5e-3, 2.5e-3, v, NormalLaw::hertz));
  const test::CollisionResult r = test::collide(w, false, v);
  const double mb = test::sphere_mass(2.5e-3, 49.0);
  const double tc = expected_duration(mb, mb, 2.5e-3, 2.5e-3, test::cf::E_star(m.E, m.nu, m.E, m.nu), v);
  std::printf("[measured] Duration.BedBed v = %g m/s: t_c %.4e s vs %.4e s (%+.2f %%)\n", v, r.duration, tc,
              100 * (r.duration / tc - 1));
  EXPECT_NEAR(r.duration, tc, 0.02 * tc);
  EXPECT_NEAR(r.ratio, 1.0, 1e-3) << "e = 1 must be elastic";
}

TEST_P(Duration, IntruderBed) {
  const double v = GetParam();
  const Material bed = test::bed_material(14.0, 1.0, 0.0), intr = test::intruder_material(1.0, 0.0);
  World<2, double> w(test::binary_collision(intr, bed, 5e-3, 2.5e-3, v, NormalLaw::hertz));
  const test::CollisionResult r = test::collide(w, false, v);
  const double tc = expected_duration(test::sphere_mass(5e-3, 4900.0), test::sphere_mass(2.5e-3, 14.0), 5e-3, 2.5e-3,
                                      test::cf::E_star(bed.E, bed.nu, intr.E, intr.nu), v);
  std::printf("[measured] Duration.IntruderBed v = %g m/s: t_c %.4e s vs %.4e s (%+.2f %%)\n", v, r.duration, tc,
              100 * (r.duration / tc - 1));
  EXPECT_NEAR(r.duration, tc, 0.02 * tc);
}

TEST_P(Duration, ParticleWall) {
  const double v = GetParam();
  const Material bed = test::bed_material(49.0, 1.0, 0.0);
  Material wall = bed;
  wall.name = "wall";
  wall.E = 70e9;  // a different wall material
  wall.nu = 0.25;
  WorldSpec<2> s;
  s.config = test::no_gravity();
  s.materials = {bed, wall};
  ParticleSpec<2> p;
  p.x = {0.0, 2.5e-3 + 1e-6};
  p.v = {0.0, -v};
  p.radius = 2.5e-3;
  s.particles = {p};
  s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 1}};
  World<2, double> w(s);
  const test::CollisionResult r = test::collide(w, true, v);
  const double tc = expected_duration(test::sphere_mass(2.5e-3, 49.0), 0, 2.5e-3, 0,
                                      test::cf::E_star(bed.E, bed.nu, wall.E, wall.nu), v);
  std::printf("[measured] Duration.ParticleWall v = %g m/s: t_c %.4e s vs %.4e s (%+.2f %%)\n", v, r.duration, tc,
              100 * (r.duration / tc - 1));
  EXPECT_NEAR(r.duration, tc, 0.02 * tc);
  EXPECT_NEAR(r.ratio, 1.0, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(ImpactSpeeds, Duration, ::testing::Values(0.01, 0.1, 1.0, 2.0));

TEST(Duration, LinearLawMatchesHarmonicHalfPeriod) {
  // undamped linear spring: t_c = pi sqrt(m*/k_n) exactly
  const Material m = test::bed_material(49.0, 1.0, 0.0);
  auto spec = test::binary_collision(m, m, 2.5e-3, 2.5e-3, 0.5, NormalLaw::linear);
  spec.config.linear_kn = 2e4;
  World<2, double> w(spec);
  const test::CollisionResult r = test::collide(w, false, 0.5);
  const double meff = 0.5 * test::sphere_mass(2.5e-3, 49.0);
  const double tc = std::numbers::pi * std::sqrt(meff / 2e4);
  EXPECT_NEAR(r.duration, tc, 0.01 * tc);
}

TEST(Duration, MaxOverlapMatchesHertz) {
  const Material m = test::bed_material(49.0, 1.0, 0.0);
  World<2, double> w(test::binary_collision(m, m, 2.5e-3, 2.5e-3, 1.0, NormalLaw::hertz));
  const test::CollisionResult r = test::collide(w, false, 1.0);
  const double mb = test::sphere_mass(2.5e-3, 49.0);
  const double dmax = test::cf::hertz_max_overlap(0.5 * mb, 1.25e-3, test::cf::E_star(m.E, m.nu, m.E, m.nu), 1.0);
  std::printf("[measured] Duration.MaxOverlapMatchesHertz: %.5e m vs %.5e m (%+.3f %%)\n", r.max_overlap, dmax,
              100 * (r.max_overlap / dmax - 1));
  EXPECT_NEAR(r.max_overlap, dmax, 0.01 * dmax);
}

}  // namespace
}  // namespace qs
