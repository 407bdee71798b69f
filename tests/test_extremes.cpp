// Stability at the extremes (issue 12): psi = 1 and 350, zeta = 1 .. 10, E softened to 1e-3,
// restitution 0.05 and 1, friction 0 and 1, the step at 0.95 of the stability limit, and the fast
// and accurate presets. Each extreme is checked twice:
//  1. the first impact: the intruder hits one bed particle of the extreme's materials head-on at
//     1 m/s (no gravity); both velocities afterwards against the closed form of a two-body
//     collision with restitution e, v_b' = (1 + e) m_i v / (m_i + m_b), v_i' = v - (1 + e) m_b v /
//     (m_i + m_b), within a stated fraction of each velocity change, and the total momentum
//     conserved;
//  2. the bed: a settled patch of the shipped bed (examples/beds/bed8k_settled.data) with the
//     extreme's materials, the intruder arriving at 1 m/s, 10 ms (at most 60,000 steps) with the
//     energy-growth check every 100 steps and the overlap check every step: it must run to the end
//     with every value finite (the checks quiet), or stop with a NumericalFailure naming its cause
//     before any non-finite value.
// The measured values are printed ([measured] lines); docs/trade.md has the table.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/bed_prep.h"
#include "app/lammps_data.h"
#include "app/scene.h"
#include "sim/bed.h"
#include "tests/helpers.h"

namespace qs {
namespace {

struct Extreme {
  std::string name;
  double rho_p = 49.0;       // kg/m^3
  double zeta = 2.0;         // d_i / d_p
  double E_scale = 1.0;      // E of every material x this
  double e = 0.5, mu = 0.5;  // restitution, friction (every material)
  double dt_of_limit = 0;    // > 0: a fixed step of this fraction of the stability limit
  double tolerance = 0.01;   // of each velocity change, first impact
  bool allow_unstable = false;
};

std::vector<Material> materials(const Extreme& x) {
  Material b = test::bed_material(x.rho_p, x.e, x.mu), i = test::intruder_material(x.e, x.mu);
  b.E *= x.E_scale;
  i.E *= x.E_scale;
  return {b, i};
}

void set_step(WorldSpec<2>& s, const Extreme& x) {
  if (x.dt_of_limit <= 0) return;
  WorldSpec<2> probe = s;
  probe.config.dt.allow_unstable = true;  // only to read the limit
  const double limit = World<2, double>(probe).limits().dt_limit;
  s.config.dt.mode = TimeStepMode::fixed;
  s.config.dt.value = x.dt_of_limit * limit;
  s.config.dt.allow_unstable = x.allow_unstable;
}

// 1. the first impact against the closed form
void first_impact(const Extreme& x) {
  WorldSpec<2> s;
  s.config = test::no_gravity();
  s.materials = materials(x);
  ParticleSpec<2> b, q;
  b.radius = 2.5e-3;
  q.radius = 0.5 * x.zeta * 5e-3;
  q.material = 1;
  q.x = {0.0, b.radius + q.radius + 1e-7};
  q.v = {0.0, -1.0};
  s.particles = {b, q};
  set_step(s, x);
  World<2, double> w(s);
  const double mb = test::sphere_mass(b.radius, x.rho_p), mi = test::sphere_mass(q.radius, 4900.0);
  // run until the bodies separate (plus a margin): at most 20 contact durations' worth of steps
  std::int64_t k = 0;
  bool touched = false;
  for (; k < 2000000; ++k) {
    w.step();
    const bool touching = w.contact_count() > 0;
    touched |= touching;
    if (touched && !touching) break;
  }
  ASSERT_TRUE(touched) << x.name;
  const auto& p = w.particles();
  const double vb = p.v[1][w.slot_of(0)], vi = p.v[1][w.slot_of(1)];
  const double vb_cf = -(1 + x.e) * mi / (mi + mb), vi_cf = -1.0 + (1 + x.e) * mb / (mi + mb);
  const double dvi = vi + 1.0, dvi_cf = vi_cf + 1.0;
  const double p0 = -mi, p1 = mb * vb + mi * vi;
  std::printf(
      "[measured] Extremes.%s first impact (%lld steps): bed particle v' %+.3f %%, intruder dv %+.3f %% of the "
      "closed form; momentum %.1e relative\n",
      x.name.c_str(), static_cast<long long>(k), 100 * (vb / vb_cf - 1), 100 * (dvi / dvi_cf - 1),
      std::abs(p1 - p0) / std::abs(p0));
  EXPECT_NEAR(vb, vb_cf, x.tolerance * std::abs(vb_cf)) << x.name;
  EXPECT_NEAR(dvi, dvi_cf, x.tolerance * std::abs(dvi_cf)) << x.name;
  EXPECT_NEAR(p1, p0, 1e-9 * std::abs(p0)) << x.name << ": momentum";
}

// a settled patch of the shipped bed: x in [0.06, 0.18] m, y < 0.05 m (about 380 particles)
std::vector<ParticleSpec<2>> patch(double& width) {
  static const std::vector<ParticleSpec<2>> bed = [] {
    const LammpsData d = read_lammps_data(std::string(QS_SOURCE_DIR) + "/examples/beds/bed8k_settled.data");
    std::vector<ParticleSpec<2>> out;
    for (const LammpsAtom& a : d.atoms) {
      const double x = a.x - d.xlo, y = a.y - d.ylo, r = 0.5 * a.diameter;
      if (x - r >= 0.06 && x + r <= 0.18 && y + r < 0.05) {
        ParticleSpec<2> p;
        p.x = {x - 0.06, y};
        p.radius = r;
        out.push_back(p);
      }
    }
    return out;
  }();
  width = 0.12;
  return bed;
}

// 2. the bed impact: runs to the end with the checks quiet and every value finite, or throws a
// NumericalFailure naming its cause with every value still finite (returned as its kind)
std::string bed_impact(const Extreme& x, const std::vector<Material>& mats, const SimConfig<2>* config = nullptr) {
  WorldSpec<2> s;
  if (config) s.config = *config;
  s.materials = mats;
  double width = 0;
  s.particles = patch(width);
  s.walls = box_walls(width, 0.0, 0);
  ParticleSpec<2> q;
  q.radius = 0.5 * x.zeta * 5e-3;
  q.material = 1;
  q.x = {0.5 * width, intruder_release_height(s.particles, 0.5 * width, q.radius) + 1e-6};
  q.v = {0.0, -1.0};
  s.particles.push_back(q);
  s.config.energy_check_every = 100;
  set_step(s, x);
  World<2, double> w(s);
  const std::int64_t steps = std::min<std::int64_t>(60000, std::llround(0.01 / w.dt()));
  std::string outcome = "ran";
  try {
    w.run(steps);
  } catch (const NumericalFailure& f) {
    outcome = f.kind;
    EXPECT_NE(std::string(f.what()).find("likely cause"), std::string::npos) << x.name << ": " << f.what();
  }
  const auto& p = w.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    EXPECT_TRUE(std::isfinite(p.x[0][i]) && std::isfinite(p.x[1][i]) && std::isfinite(p.v[0][i]) &&
                std::isfinite(p.v[1][i]))
        << x.name << ": particle " << p.id[i] << " is not finite";
  const auto iq = w.slot_of(static_cast<std::uint32_t>(p.size() - 1));
  std::printf(
      "[measured] Extremes.%s bed impact: %s, %lld steps of %.3g s, %zu particles, intruder %.2f mm down, "
      "v %.3f m/s, %zu contacts\n",
      x.name.c_str(), outcome.c_str(), static_cast<long long>(w.step_count()), w.dt(), p.size(),
      1e3 * (q.x[1] - p.x[1][iq]), -p.v[1][iq], w.contact_count());
  return outcome;
}

void check(const Extreme& x) {
  first_impact(x);
  EXPECT_EQ(bed_impact(x, materials(x)), "ran") << x.name << " did not run stably";
}

TEST(Extremes, PsiOneHeaviestBed) { check({"PsiOne", 4900.0}); }
TEST(Extremes, Psi350LightestBed) { check({"Psi350", 14.0}); }
TEST(Extremes, ZetaOneToTen) {
  for (double z : {1.0, 3.5, 10.0}) check({"Zeta" + std::to_string(static_cast<int>(z * 10)), 49.0, z});
}
TEST(Extremes, StiffnessSoftenedTo1e3) { check({"Esoft1e-3", 49.0, 2.0, 1e-3}); }
TEST(Extremes, Restitution005) {
  // the default step, 0.2 t_R, is above the damped limit of so heavy a dashpot (about 0.13 t_R):
  // refused at set-up, naming it; at 0.95 of the damped limit it runs
  Extreme x{"Restitution0.05", 49.0, 2.0, 1.0, 0.05};
  WorldSpec<2> s;
  s.materials = materials(x);
  double width = 0;
  s.particles = patch(width);
  try {
    World<2, double> w(s);
    ADD_FAILURE() << "e = 0.05 at 0.2 t_R was accepted";
  } catch (const ParameterError& err) {
    std::printf("[measured] Extremes.Restitution0.05 at the default step: refused: %s\n", err.what());
    EXPECT_NE(std::string(err.what()).find("damping factor"), std::string::npos) << err.what();
  }
  x.dt_of_limit = 0.95;
  x.tolerance = 0.05;
  check(x);
}
TEST(Extremes, Restitution1) { check({"Restitution1", 49.0, 2.0, 1.0, 1.0}); }
TEST(Extremes, FrictionZero) { check({"Friction0", 49.0, 2.0, 1.0, 0.5, 0.0}); }
TEST(Extremes, FrictionOne) { check({"Friction1", 49.0, 2.0, 1.0, 0.5, 1.0}); }
TEST(Extremes, StepAt095OfTheLimit) {
  // the restitution at such a step is coarse (the contact lasts a few steps): 5 % of each change
  check({"Dt0.95", 49.0, 2.0, 1.0, 0.5, 0.5, 0.95, 0.05});
  check({"Dt0.95Restitution0.05", 49.0, 2.0, 1.0, 0.05, 0.5, 0.95, 0.05});
}

TEST(Extremes, AStepJustAboveTheLimitIsRefusedAtSetUpOrCaughtWithItsCause) {
  for (double e : {0.5, 0.05}) {
    Extreme x{"Dt1.05", 49.0, 2.0, 1.0, e};
    WorldSpec<2> s;
    s.materials = materials(x);
    double width = 0;
    s.particles = patch(width);
    s.walls = box_walls(width, 0.0, 0);
    x.dt_of_limit = 1.05;
    set_step(s, x);
    try {
      World<2, double> w(s);
      ADD_FAILURE() << "accepted dt = 1.05 x the stability limit (e = " << e << ")";
    } catch (const ParameterError& err) {
      EXPECT_NE(std::string(err.what()).find("stability limit"), std::string::npos) << err.what();
    }
    // past the set-up check (allow_unstable), 3x the limit in the bed impact: the run-time checks
    // stop it with its cause before any NaN, or it stays finite with the checks quiet (the limit
    // is a bound: a Hertz contact is softer at small overlaps, its dashpot grows from zero)
    Extreme y{e == 0.5 ? "Dt3x" : "Dt3xRestitution0.05", 49.0, 2.0, 1.0, e};
    y.dt_of_limit = 3;
    y.allow_unstable = true;
    const std::string outcome = bed_impact(y, materials(y));
    EXPECT_TRUE(outcome == "ran" || outcome == "overlap" || outcome == "energy-growth" || outcome == "non-finite")
        << outcome;
  }
}

// The presets' numerics (run_scene: E x numerics.stiffness_scale, the step it allows, and for
// fast the frozen far field, as the run's World gets them) on the same bed impact.
void preset_case(const std::string& preset) {
  Scene s = quick_scene();
  apply_setting(s, "preset=" + preset);
  apply_setting(s, "intruder.psi=35");
  validate_scene(s, "test");
  const Scene r = run_scene(s);
  const WorldSpec<2> ws = scene_world_spec(r, {}, s.bed_density(), 0.0);
  Extreme x{"Preset" + preset, s.bed_density(), s.intruder_zeta, s.numerics_stiffness_scale};
  first_impact(x);
  SimConfig<2> c = ws.config;
  c.threads = 1;
  if (s.numerics_frozen_far_field) {
    c.sleep.enabled = true;
    c.sleep.awake_distance = s.numerics_freeze_distance * s.intruder_d();
    c.sleep.speed = s.numerics_freeze_speed;
  }
  const std::vector<Material> mats = {ws.materials[0], ws.materials[1]};
  EXPECT_EQ(bed_impact(x, mats, &c), "ran") << preset;
}
TEST(Extremes, FastPreset) { preset_case("fast"); }
TEST(Extremes, AccuratePreset) { preset_case("accurate"); }

}  // namespace
}  // namespace qs
