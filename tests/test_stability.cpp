// Verification 6: stability at the extremes, and failure detection.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "sim/bed.h"
#include "tests/helpers.h"

namespace qs {
namespace {

// The paper's stiffest-lightest case: rho_p = 14 kg/m^3 bed particles, the rho = 4900 intruder
// arriving at 2 m/s.
WorldSpec<2> light_bed_impact(int count) {
  WorldSpec<2> s;
  s.materials = {test::bed_material(14.0, 0.5, 0.5), test::intruder_material(0.5, 0.5)};
  BedGenSpec b;
  b.count = count;
  b.width = 0.06;
  b.seed = 3;
  s.particles = generate_bed(b);
  s.walls = box_walls(b.width, 0.0, 0);
  double top = 0;
  for (const auto& p : s.particles) top = std::max(top, p.x[1] + p.radius);
  ParticleSpec<2> q;
  q.radius = 5e-3;
  q.material = 1;
  q.x = {0.5 * b.width, top + q.radius + 1e-6};
  q.v = {0.0, -2.0};
  s.particles.push_back(q);
  return s;
}

TEST(Stability, LightestBedParticleHitAt2MetresPerSecondRebounds) {
  // two bodies: the outcome has a closed form, v_b' = (1 + e) m_i v / (m_i + m_b)
  WorldSpec<2> s;
  s.config = test::no_gravity();
  s.materials = {test::bed_material(14.0, 0.5, 0.5), test::intruder_material(0.5, 0.5)};
  ParticleSpec<2> b, q;
  b.radius = 2.5e-3;
  q.radius = 5e-3;
  q.material = 1;
  q.x = {0.0, 7.5e-3 + 1e-7};
  q.v = {0.0, -2.0};
  s.particles = {b, q};
  World<2, double> w(s);
  EXPECT_DOUBLE_EQ(w.dt(), 0.2 * w.limits().rayleigh_min);  // the automatic step
  w.run(200);                                               // the contact lasts about 30 steps
  const double mb = test::sphere_mass(2.5e-3, 14.0), mi = test::sphere_mass(5e-3, 4900.0);
  const double e = 0.5, vb = -(1 + e) * mi * 2.0 / (mi + mb), vi = -2.0 + (1 + e) * mb * 2.0 / (mi + mb);
  const auto& p = w.particles();
  // 1 % of each body's velocity change (the intruder's is 0.5 % of its speed)
  const double dvi = vi + 2.0, got_b = p.v[1][w.slot_of(0)], got_dvi = p.v[1][w.slot_of(1)] + 2.0;
  std::printf(
      "[measured] Stability rebound: bed particle v' %.5f m/s vs %.5f (%+.3f %%), intruder dv %.4e vs %.4e "
      "(%+.3f %%)\n",
      got_b, vb, 100 * (got_b / vb - 1), got_dvi, dvi, 100 * (got_dvi / dvi - 1));
  EXPECT_NEAR(got_b, vb, 0.01 * std::abs(vb));
  EXPECT_NEAR(got_dvi, dvi, 0.01 * std::abs(dvi));
}

TEST(Stability, LightBedImpactRunsStablyAtTheAutomaticStep) {
  World<2, double> w(light_bed_impact(400));
  const double e0 = w.energy().conserved();
  ASSERT_NO_THROW(w.run(100000));  // 17 ms of impact: penetration, splash, bounce-back
  // the run dissipates: its energy stays below the initial one (the check allows +2 %)
  EXPECT_LT(w.energy().conserved(), e0);
  const auto& p = w.particles();
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_TRUE(std::isfinite(p.v[1][i]));
}

TEST(Stability, ThreeTimesTheStabilityLimitIsDetectedNotLeftToProduceNaN) {
  WorldSpec<2> s = light_bed_impact(400);
  const double limit = World<2, double>(s).limits().dt_limit;
  s.config.dt.mode = TimeStepMode::fixed;
  s.config.dt.value = 3 * limit;
  s.config.dt.allow_unstable = true;  // get past the set-up check to exercise the run-time one
  World<2, double> w(s);
  try {
    w.run(200000);
    FAIL() << "a step of 3x the stability limit ran to the end";
  } catch (const NumericalFailure& f) {
    const std::string what = f.what();
    EXPECT_GE(f.particle_id, 0);
    EXPECT_GT(f.step, 0);
    EXPECT_NE(what.find("step " + std::to_string(f.step)), std::string::npos) << what;
    EXPECT_NE(what.find("particle " + std::to_string(f.particle_id)), std::string::npos) << what;
    EXPECT_NE(what.find("time step too large"), std::string::npos) << what;
    const auto& p = w.particles();
    for (std::size_t i = 0; i < p.size(); ++i) EXPECT_TRUE(std::isfinite(p.x[1][i])) << "stopped before any NaN";
  }
}

TEST(Stability, SetUpRefusesAStepAboveTheLimit) {
  WorldSpec<2> s = light_bed_impact(50);
  const double limit = World<2, double>(s).limits().dt_limit;
  s.config.dt.mode = TimeStepMode::fixed;
  s.config.dt.value = 3 * limit;
  try {
    World<2, double> w(s);
    FAIL() << "accepted dt above the stability limit";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
  }
}

TEST(Stability, NonFiniteValueIsCaughtWithParticleAndStep) {
  WorldSpec<2> s = light_bed_impact(50);
  World<2, double> w(s);
  w.run(10);
  w.particles_mut().v[0][5] = std::numeric_limits<double>::quiet_NaN();
  const auto id = w.particles().id[5];
  try {
    w.run(10);
    FAIL() << "NaN not caught";
  } catch (const NumericalFailure& f) {
    EXPECT_EQ(f.kind, "non-finite");
    EXPECT_EQ(f.step, 11);
    EXPECT_EQ(f.particle_id, static_cast<std::int64_t>(id));
  }
}

TEST(Stability, EnergyGrowthInAnUndampedSystemIsCaught) {
  // e = 1, no friction: inject energy by hand behind the check's back and see it stop
  WorldSpec<2> s = light_bed_impact(50);
  s.materials[0].restitution = s.materials[1].restitution = 1.0;
  s.materials[0].friction = s.materials[1].friction = 0.0;
  s.config.energy_check_every = 10;
  World<2, double> w(s);
  w.run(100);
  auto& p = w.particles_mut();
  p.v[1][3] = 50.0;  // not through set_velocity: the reference is not reset
  const auto id = p.id[3];
  try {
    w.run(1000);
    FAIL() << "energy growth not caught";
  } catch (const NumericalFailure& f) {
    EXPECT_EQ(f.kind, "energy-growth");
    EXPECT_EQ(f.particle_id, static_cast<std::int64_t>(id));
    EXPECT_EQ(f.step, 110);
  }
}

// The non-finite and energy-growth failures name what was seen: with the step within its limit
// they say so (not "time step too large"), with the particle's contacts and the deepest overlap;
// above the limit (time.allow_unstable) they blame the step with the limit's reason.
std::string failure_message(World<2, double>& w, int steps) {
  try {
    w.run(steps);
  } catch (const NumericalFailure& f) {
    return f.what();
  }
  return "";
}

TEST(Stability, NonFiniteValueWithinTheLimitNamesTheValueAndWhatWasSeenNotTheStep) {
  World<2, double> w(light_bed_impact(50));
  w.run(10);
  // a NaN spin: the step's drift keeps the positions finite (a NaN or infinite velocity set
  // between steps would make them non-finite before the kick's check, which a run rules out, and
  // the neighbour grid is not made for them: UBSan reports the cast in NeighbourSearch::lay_grid);
  // its contact partners' velocities may turn NaN at the same kick, so the particle named is the
  // first non-finite one, not necessarily this one
  w.particles_mut().w[0][5] = std::numeric_limits<double>::quiet_NaN();
  const std::string o = failure_message(w, 10);
  EXPECT_NE(o.find("non-finite value of particle "), std::string::npos) << o;
  EXPECT_NE(o.find(" = nan)"), std::string::npos) << o;
  EXPECT_NE(o.find("the time step is within its stability limit (dt = "), std::string::npos) << o;
  // the automatic step, 0.2 t_R, against the damped limit
  EXPECT_NE(o.find(format_number(w.dt() / w.limits().dt_limit) + " of the limit " + format_number(w.limits().dt_limit)),
            std::string::npos)
      << o;
  EXPECT_NE(o.find("seen at this step: particle "), std::string::npos) << o;
  EXPECT_NE(o.find("likely cause: neither the step nor an overlap"), std::string::npos) << o;
  EXPECT_EQ(o.find("time step too large"), std::string::npos) << o;
}

TEST(Stability, NonFiniteValueNextToADeepOverlapNamesTheSoftMaterial) {
  // two grains created 0.04 of the radius into each other (the limit 0.05 not reached), one of
  // them a soft material: the deepest overlap and the softer material are named
  WorldSpec<2> s;
  s.config = test::no_gravity();
  Material soft = test::bed_material(49.0, 0.5, 0.5);
  soft.name = "soft";
  soft.E = 1e4;
  s.materials = {test::bed_material(49.0, 0.5, 0.5), soft};
  ParticleSpec<2> a, b;
  a.radius = b.radius = 2.5e-3;
  b.material = 1;
  b.x = {2 * 2.5e-3 - 0.04 * 2.5e-3, 0.0};
  s.particles = {a, b};
  World<2, double> w(s);
  // a NaN spin: the positions stay finite at this step, so the overlap is still there to be seen
  w.particles_mut().w[0][0] = std::numeric_limits<double>::quiet_NaN();
  const std::string o = failure_message(w, 1);
  EXPECT_NE(o.find("non-finite value of particle"), std::string::npos) << o;
  EXPECT_NE(o.find(" = nan)"), std::string::npos) << o;
  EXPECT_NE(o.find("the time step is within its stability limit"), std::string::npos) << o;
  EXPECT_NE(o.find(" has 1 contact,"), std::string::npos) << o;
  const std::string seen = "the deepest overlap is ";
  const std::size_t at = o.find(seen);
  ASSERT_NE(at, std::string::npos) << o;
  EXPECT_NEAR(std::stod(o.substr(at + seen.size())), 0.04, 0.002) << o;  // one step of a grain at rest
  EXPECT_NE(o.find("likely cause: a contact too soft for the load or impact it carries (material 'soft'"),
            std::string::npos)
      << o;
  EXPECT_EQ(o.find("time step too large"), std::string::npos) << o;
}

TEST(Stability, EnergyGrowthWithinTheLimitNamesWhatWasSeenNotTheStep) {
  WorldSpec<2> s = light_bed_impact(50);
  s.materials[0].restitution = s.materials[1].restitution = 1.0;
  s.materials[0].friction = s.materials[1].friction = 0.0;
  s.config.energy_check_every = 10;
  World<2, double> w(s);
  w.run(100);
  w.particles_mut().v[1][3] = 50.0;  // behind the check's back
  const std::string id = std::to_string(w.particles().id[3]);
  const std::string o = failure_message(w, 1000);
  EXPECT_NE(o.find("total energy grew from "), std::string::npos) << o;
  EXPECT_NE(o.find("fastest particle " + id + " at "), std::string::npos) << o;
  EXPECT_NE(o.find("the time step is within its stability limit"), std::string::npos) << o;
  EXPECT_NE(o.find("seen at this step: particle " + id + " has "), std::string::npos) << o;
  EXPECT_NE(o.find("likely cause: neither the step nor an overlap"), std::string::npos) << o;
  EXPECT_EQ(o.find("time step too large"), std::string::npos) << o;
}

TEST(Stability, NonFiniteAndEnergyGrowthAboveTheLimitBlameTheStepWithTheLimitsReason) {
  for (const bool energy : {false, true}) {
    WorldSpec<2> s = light_bed_impact(50);
    if (energy) {
      s.materials[0].restitution = s.materials[1].restitution = 1.0;
      s.materials[0].friction = s.materials[1].friction = 0.0;
      s.config.energy_check_every = 10;
    }
    const double limit = World<2, double>(s).limits().dt_limit;
    s.config.dt.mode = TimeStepMode::fixed;
    s.config.dt.value = 1.2 * limit;
    s.config.dt.allow_unstable = true;
    World<2, double> w(s);
    w.run(energy ? 100 : 10);  // the lattice not yet touching: nothing to go unstable
    if (energy)
      w.particles_mut().v[1][3] = 50.0;
    else
      w.particles_mut().w[0][5] = std::numeric_limits<double>::quiet_NaN();  // a spin: positions stay finite
    const std::string o = failure_message(w, energy ? 1000 : 10);
    EXPECT_NE(o.find(energy ? "total energy grew" : "non-finite value of particle"), std::string::npos) << o;
    EXPECT_NE(o.find("likely cause: time step too large for this stiffness: dt = "), std::string::npos) << o;
    EXPECT_NE(o.find("is above the stability limit"), std::string::npos) << o;
    EXPECT_NE(o.find("Rayleigh time of material"), std::string::npos) << o;
    EXPECT_EQ(o.find("within its stability limit"), std::string::npos) << o;
  }
}

}  // namespace
}  // namespace qs
