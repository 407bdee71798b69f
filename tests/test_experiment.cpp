// The experiment end to end: scene files, bed reuse across densities, the free surface, output
// that never changes the physics, resume equal to an uninterrupted run, kill-and-read.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <thread>

#include "app/bed_prep.h"
#include "app/experiment.h"
#include "app/h5md.h"
#include "app/scene.h"
#include "tests/closed_forms.h"
#include "tests/tiny_scene.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

// a fresh temporary folder per test
fs::path temp_dir(const std::string& name) { return test::temp_dir("test", name); }

// The tiny scene (tests/tiny_scene.h) with frequent output and checkpoints.
Scene tiny_scene(const fs::path& cache, double psi = 100) {
  Scene s = test::tiny_scene(cache, psi);
  s.output_kinematics_interval = 2e-4;
  s.output_frame_interval = 2e-3;
  s.output_checkpoint_interval = 5e-3;
  validate_scene(s, "tiny");
  return s;
}

Log quiet = [](const std::string&) {};

// ---- scene files --------------------------------------------------------------------------

TEST(SceneFile, ExamplesParseAndValidate) {
  for (const char* f : {"paper-zeta2-psi100.toml", "paper-zeta3.5-psi100.toml", "quick.toml"}) {
    const Scene s = load_scene(std::string(QS_SOURCE_DIR) + "/examples/" + f);
    EXPECT_NO_THROW(validate_scene(s, f)) << f;
  }
  const Scene p = load_scene(std::string(QS_SOURCE_DIR) + "/examples/paper-zeta2-psi100.toml");
  EXPECT_EQ(p.bed_count, 24000);
  EXPECT_DOUBLE_EQ(p.bed_density(), 49.0);
  EXPECT_DOUBLE_EQ(p.intruder_d(), 0.01);
  const Scene z = load_scene(std::string(QS_SOURCE_DIR) + "/examples/paper-zeta3.5-psi100.toml");
  EXPECT_DOUBLE_EQ(z.intruder_d(), 0.0175);
}

TEST(SceneFile, DefaultsAreThePapersValues) {
  const Scene s;
  EXPECT_EQ(s.bed_count, 24000);
  EXPECT_DOUBLE_EQ(s.bed_diameter, 5e-3);
  EXPECT_DOUBLE_EQ(s.bed_material.E, 3.37e9);
  EXPECT_DOUBLE_EQ(s.bed_material.nu, 0.15);
  EXPECT_DOUBLE_EQ(s.intruder_material.E, 210e9);
  EXPECT_DOUBLE_EQ(s.intruder_material.nu, 0.3);
  EXPECT_DOUBLE_EQ(s.intruder_material.rho, 4900);
  EXPECT_DOUBLE_EQ(s.intruder_zeta, 2.0);
  EXPECT_DOUBLE_EQ(s.settle_speed, 1e-5);
}

void expect_scene_error(const std::string& text, const std::string& expect) {
  try {
    Scene s = parse_scene(text, "bad.toml");
    validate_scene(s, "bad.toml");
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
  }
}

TEST(SceneFile, BadInputIsRefusedWithFileLineAndKey) {
  expect_scene_error("[bed]\ncount = 100\ncolour = 3\n", "bad.toml:3: unknown key 'bed.colour'");
  expect_scene_error("[bed]\ncuont = 100\n", "did you mean 'bed.count'?");
  expect_scene_error("[bed]\ncount = \"many\"\n", "bad.toml:2: key 'bed.count': expected an integer");
  expect_scene_error("[bed]\ncount = 1.5\n", "key 'bed.count': expected an integer");
  expect_scene_error("[contact]\nrolling = 1\n", "key 'contact.rolling': expected true or false");
  expect_scene_error("[bed.material]\nE = -3.0\n", "key 'bed.material': E = -3 is out of range; allowed: E > 0");
  expect_scene_error("[bed]\nspread = 0.7\n", "key 'bed.spread' = 0.7 is out of range; allowed: 0 <= spread < 0.5");
  expect_scene_error("[intruder]\npsi = 10\n[bed.material]\nrho = 490\n", "are both given");
  expect_scene_error("[time]\ndt = 1e-7\n", "key 'time.dt' needs time.rule = \"fixed\"");
  expect_scene_error("[contact]\nlaw = \"jkr\"\n", "allowed: hertz, linear");
  expect_scene_error("[bed.material]\nrolling_friction = 0.1\n", "needs contact.rolling = true");
  expect_scene_error("[bed\ncount = 1\n", "bad.toml:1: TOML syntax");
  expect_scene_error("[intruder]\nzeta = 200\n", "intruder diameter");
  expect_scene_error("[output]\nframe_interval = 0\n", "key 'output.frame_interval' = 0 is out of range");
  // the default box is 0.72 m wide and the intruder 10 mm: the centre may move by 0.355 m at most
  expect_scene_error(
      "[intruder]\noffset = -0.36\n",
      "key 'intruder.offset' = -0.36 is out of range; allowed: |offset| <= bed.width / 2 - d_i / 2 = 0.355 m");
}

// ---- bed preparation -------------------------------------------------------------------------

TEST(Bed, FreeSurfaceIsWhereTheLoweredIntruderFirstTouches) {
  // two discs of radius r side by side at height r; an intruder of radius R over the gap between
  // them touches both: y0 = r + sqrt((R + r)^2 - r^2) exactly
  const double r = 2.5e-3, R = 5e-3;
  std::vector<ParticleSpec<2>> bed(2);
  bed[0].x = {0.01 - r, r};
  bed[1].x = {0.01 + r, r};
  bed[0].radius = bed[1].radius = r;
  EXPECT_NEAR(intruder_release_height(bed, 0.01, R), r + std::sqrt((R + r) * (R + r) - r * r), 1e-15);
  // a third disc on top decides alone
  bed.push_back(bed[0]);
  bed[2].x = {0.01, 0.02};
  EXPECT_NEAR(intruder_release_height(bed, 0.01, R), 0.02 + R + r, 1e-15);
  EXPECT_NEAR(surface_top_mean(bed, 0.01, 2 * r, 2 * r), 0.5 * (2 * r + 0.02 + r), 1e-15);
}

TEST(Bed, SettledOnceAndReusedForEveryDensity) {
  const fs::path cache = temp_dir("bed-reuse");
  Scene s100 = tiny_scene(cache, 100);  // rho_p = 49 = settle.density: the sedimented bed itself
  const PreparedBed a = prepare_bed(s100, quiet);
  EXPECT_FALSE(a.from_cache);
  EXPECT_TRUE(a.report.settled);
  const fs::path base = cache / (a.key + ".bed");
  ASSERT_TRUE(fs::exists(base));
  const auto base_time = fs::last_write_time(base);

  // another density: the same key, the base bed loaded (not sedimented again), re-equilibrated
  Scene s10 = tiny_scene(cache, 10);  // rho_p = 490
  EXPECT_EQ(bed_key(s10), a.key) << "the density is not part of the bed's identity";
  std::vector<std::string> lines;
  const PreparedBed b = prepare_bed(s10, [&](const std::string& m) { lines.push_back(m); });
  EXPECT_EQ(fs::last_write_time(base), base_time);
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.front().find("loaded from"), std::string::npos) << lines.front();
  EXPECT_DOUBLE_EQ(b.density, 490.0);
  EXPECT_TRUE(b.report.settled) << "re-equilibrated to the same criterion";
  // ten times the weight compresses the Hertz contacts: the surface goes down, by far less than
  // a particle radius (Hertz: overlap ~ load^(2/3))
  EXPECT_LT(b.surface_shift, 0.0);
  EXPECT_GT(b.surface_shift, -0.2 * s10.bed_diameter);
  // the same packing: every particle within a small fraction of a diameter of where it was
  double worst = 0;
  for (std::size_t i = 0; i < a.particles.size(); ++i)
    worst = std::max(worst,
                     std::hypot(a.particles[i].x[0] - b.particles[i].x[0], a.particles[i].x[1] - b.particles[i].x[1]));
  EXPECT_LT(worst, 0.2 * s10.bed_diameter);
  // a second run at that density loads exactly that bed
  const PreparedBed c = prepare_bed(s10, quiet);
  EXPECT_TRUE(c.from_cache);
  ASSERT_EQ(c.particles.size(), b.particles.size());
  for (std::size_t i = 0; i < b.particles.size(); ++i) {
    EXPECT_EQ(c.particles[i].x, b.particles[i].x);
    EXPECT_EQ(c.particles[i].radius, b.particles[i].radius);
  }
  EXPECT_EQ(c.pairs, b.pairs);
  // a different packing parameter is a different bed
  Scene other = s10;
  other.bed_seed = 2;
  EXPECT_NE(bed_key(other), a.key);
  fs::remove_all(cache);
}

// ---- the run ------------------------------------------------------------------------------------

struct MemorySink final : RunSink {
  std::vector<KinematicsSample> samples;
  std::vector<Frame> frames;
  int flushes = 0;
  void sample(const KinematicsSample& s) override { samples.push_back(s); }
  void frame(const Frame& f) override { frames.push_back(f); }
  void flush() override { ++flushes; }
};

TEST(Experiment, IntruderIsReleasedAtRestTouchingTheSurfaceAndSinks) {
  const fs::path cache = temp_dir("exp");
  const Scene s = tiny_scene(cache);
  const PreparedBed bed = prepare_bed(s, quiet);
  Experiment e(s, bed);
  MemorySink sink;
  ExperimentOptions o;
  o.sink = &sink;
  const ExperimentResult r = e.run(o);
  ASSERT_FALSE(sink.samples.empty());
  EXPECT_EQ(sink.samples.front().depth, 0.0);
  EXPECT_EQ(sink.samples.front().velocity, 0.0);
  EXPECT_NEAR(r.release_y - 0.5 * s.intruder_d(), r.z_surface, 1e-15);
  // it starts in free fall: a(0) = g until the contacts load up
  EXPECT_NEAR(sink.samples[1].acceleration, 9.81, 0.5);
  EXPECT_GT(r.regime.z_max, 0.0);
  // samples every sample_every steps, frames every frame_every steps, the release included
  EXPECT_EQ(static_cast<std::int64_t>(sink.samples.size()), 1 + r.steps / e.sample_every());
  EXPECT_EQ(static_cast<std::int64_t>(sink.frames.size()), 1 + r.steps / e.frame_every());
  EXPECT_FALSE(sink.frames.back().contacts.empty());
  EXPECT_EQ(sink.frames.back().x.size(), bed.particles.size() + 1);
  fs::remove_all(cache);
}

TEST(Experiment, AnOffsetReleasesTheIntruderThereOnTheSameBedTouchingTheSurfaceBelowIt) {
  const fs::path cache = temp_dir("offset");
  Scene s = tiny_scene(cache);
  const PreparedBed bed = prepare_bed(s, quiet);
  s.intruder_offset = -2 * s.bed_diameter;
  s.explicitly_set.insert("intruder.offset");
  validate_scene(s, "test");
  EXPECT_EQ(prepare_bed(s, quiet).key, bed.key) << "the release position is not part of the bed";
  const Experiment e(s, bed);
  const auto& p = e.world().particles();
  const std::size_t i = e.world().slot_of(static_cast<std::uint32_t>(bed.particles.size()));
  EXPECT_EQ(p.x[0][i], 0.5 * s.bed_width - 2 * s.bed_diameter);
  EXPECT_EQ(p.x[1][i], intruder_release_height(bed.particles, s.release_x(), 0.5 * s.intruder_d()));
  EXPECT_EQ(e.release_y(), p.x[1][i]);
  fs::remove_all(cache);
}

TEST(Experiment, WritingOutputNeverChangesThePhysics) {
  const fs::path cache = temp_dir("noout");
  const Scene s = tiny_scene(cache);
  const PreparedBed bed = prepare_bed(s, quiet);
  Experiment quiet_run(s, bed), loud_run(s, bed);
  MemorySink sink;
  ExperimentOptions none, all;
  all.sink = &sink;
  all.checkpoint_path = (cache / "ck.bin").string();
  const ExperimentResult a = quiet_run.run(none), b = loud_run.run(all);
  EXPECT_GT(sink.frames.size(), 5u);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.state_hash, b.state_hash) << "output on and off end in different states";
  fs::remove_all(cache);
}

TEST(Experiment, ResumeFromCheckpointEqualsUninterrupted) {
  const fs::path cache = temp_dir("resume");
  const Scene s = tiny_scene(cache);
  const PreparedBed bed = prepare_bed(s, quiet);
  Experiment whole(s, bed);
  const ExperimentResult ref = whole.run({});
  // a run at its stopping state (as a checkpoint written on its stopping step restores it) stops
  // there: the stop rules are applied before the first step too, so no step is added
  const ExperimentResult again = whole.run({});
  EXPECT_EQ(again.steps, ref.steps);
  EXPECT_EQ(again.state_hash, ref.state_hash);
  EXPECT_EQ(again.samples.size(), ref.samples.size());
  EXPECT_EQ(again.regime.regime, ref.regime.regime);

  // interrupted after 1234 steps (a checkpoint is written there), then continued from the file
  Experiment first(s, bed);
  ExperimentOptions o;
  o.checkpoint_path = (cache / "ck.bin").string();
  o.stop_after_steps = 1234;
  const ExperimentResult part = first.run(o);
  EXPECT_TRUE(part.interrupted);
  EXPECT_EQ(part.steps, 1234);
  Experiment second = Experiment::from_checkpoint(s, o.checkpoint_path);
  EXPECT_EQ(second.world().step_count(), 1234);
  const ExperimentResult rest = second.run({});
  EXPECT_EQ(rest.steps, ref.steps);
  EXPECT_EQ(rest.state_hash, ref.state_hash) << "resumed run ends in a different state";
  ASSERT_EQ(rest.samples.size(), ref.samples.size());
  for (std::size_t i = 0; i < ref.samples.size(); ++i) {
    EXPECT_EQ(rest.samples[i].depth, ref.samples[i].depth) << i;
    EXPECT_EQ(rest.samples[i].velocity, ref.samples[i].velocity) << i;
  }
  EXPECT_EQ(rest.regime.regime, ref.regime.regime);
  // a checkpoint of another scene is refused
  Scene other = s;
  other.bed_material.friction = 0.3;
  EXPECT_THROW(Experiment::from_checkpoint(other, o.checkpoint_path), ParameterError);
  fs::remove_all(cache);
}

// ---- the experiment's rules in real runs ---------------------------------------------------------

// The floor-impact decision: each condition, on its own, turns an impact into a numerical failure.
TEST(ExperimentRules, AnOverlapIsTheFloorImpactOnlyInTheFloorZoneUnderTheIntruderWithinTheStepLimit) {
  FloorImpactCheck c;  // the 8k map's psi = 350, zeta = 2 impact: a pair 12 mm under the intruder
  c.kind = "overlap";
  c.grain = 0.0055;
  c.radius = 0.005;
  c.gap = 0.0142;
  c.dx = 0.0013, c.dy = -0.0122;
  c.dt = 1.534e-6, c.dt_limit = 4.823e-6;
  EXPECT_TRUE(is_floor_impact(c));
  auto with = [&](auto change) {
    FloorImpactCheck d = c;
    change(d);
    return is_floor_impact(d);
  };
  EXPECT_FALSE(with([](auto& d) { d.kind = "non-finite"; }));
  EXPECT_FALSE(with([](auto& d) { d.gap = 0.0215 + 1e-6; }));  // above the floor zone, R + 3 grains = 21.5 mm
  EXPECT_TRUE(with([](auto& d) { d.gap = 0.0215 - 1e-6; }));
  // the seed-2 zeta = 5 impact (R = 12.5 mm) 26.5 mm up: inside R + 3 grains (29 mm), outside 3 grains
  EXPECT_TRUE(with([](auto& d) { d.radius = 0.0125, d.gap = 0.0265; }));
  EXPECT_FALSE(with([](auto& d) { d.radius = 0.0125, d.gap = 0.0291; }));
  EXPECT_FALSE(with([](auto& d) { d.dt = 1.0001 * d.dt_limit; }));  // a step above its limit
  EXPECT_TRUE(with([](auto& d) { d.dt = d.dt_limit; }));
  EXPECT_FALSE(with([](auto& d) { d.dy = +0.002; }));                    // above the intruder's centre
  EXPECT_FALSE(with([](auto& d) { d.dx = -(0.005 + 0.0055) - 1e-6; }));  // off the column under it
  EXPECT_TRUE(with([](auto& d) { d.dx = -(0.005 + 0.0055) + 1e-6; }));
  EXPECT_TRUE(with([](auto& d) { d.is_intruder = true, d.dx = 0, d.dy = 0; }));  // the intruder's own overlap
}

// A light intruder (psi = 5) on the tiny bed must stop by the DEM stop rule: after it first moved,
// its mean speed over the last run.arrest_time (20 ms) below run.arrest_speed (1 mm/s), i.e. its
// depth within 20 um over that window. Checked on the run's own samples: the run ends at the first
// sample that completes such a window (not at the time limit), and Z_max is the deepest sample.
TEST(ExperimentRules, ALightIntruderArrestsByTheStopRuleRegime1) {
  const fs::path cache = temp_dir("arrest");
  Scene s = tiny_scene(cache, 5);
  s.run_max_time = 0.5;
  validate_scene(s, "arrest");
  const PreparedBed bed = prepare_bed(s, quiet);
  Experiment e(s, bed);
  const ExperimentResult r = e.run({});
  ASSERT_GT(r.samples.size(), 10u);
  EXPECT_TRUE(r.arrested);
  EXPECT_FALSE(r.time_limit) << "stopped by the time limit, not by the stop rule";
  EXPECT_FALSE(r.reached_bottom);
  EXPECT_EQ(r.regime.regime, Regime::arrested);
  // the stop rule, re-derived from the samples: the depth range over the trailing window
  const auto& k = r.samples;
  auto window_range = [&](std::size_t last) {  // -1: the window [t_last - T, t_last] is not covered
    double lo = k[last].depth, hi = lo;
    for (std::size_t i = last + 1; i-- > 0;) {
      lo = std::min(lo, k[i].depth), hi = std::max(hi, k[i].depth);
      if (k[i].time <= k[last].time - s.run_arrest_time) return hi - lo;
    }
    return -1.0;
  };
  const double limit = s.run_arrest_speed * s.run_arrest_time;
  const double range = window_range(k.size() - 1);
  EXPECT_GE(range, 0.0) << "the window is covered";
  EXPECT_LE(range, limit);
  std::size_t moved = 0;
  while (moved < k.size() && std::abs(k[moved].velocity) < s.run_arrest_speed) ++moved;
  ASSERT_LT(moved, k.size()) << "it moved before it stopped";
  for (std::size_t i = moved; i + 1 < k.size(); ++i) {
    const double ri = window_range(i);
    EXPECT_FALSE(ri >= 0 && ri <= limit) << "the run went on after the rule was met at t = " << k[i].time;
  }
  double zmax = 0;
  for (const auto& q : k) zmax = std::max(zmax, q.depth);
  EXPECT_EQ(r.regime.z_max, zmax) << "Z_max is the deepest sample";
  EXPECT_GT(zmax, 0.0);
  EXPECT_LT(zmax, r.bed_depth);

  // a checkpoint written on the stopping step: resumed, the run stops there (no step added); with a
  // stricter arrest speed (a run.* key: the same physics), --again re-derives it as not at rest and
  // the run goes on
  const std::string ck = (cache / "stop.ck").string();
  e.save_checkpoint(ck);
  const ExperimentResult same = Experiment::from_checkpoint(s, ck).run({});
  EXPECT_EQ(same.steps, r.steps);
  EXPECT_EQ(same.state_hash, r.state_hash);
  EXPECT_TRUE(same.arrested);
  EXPECT_EQ(same.samples.size(), r.samples.size());
  Scene strict = s;
  strict.run_arrest_speed = 1e-6 / s.run_arrest_time;  // a depth range of at most 1 um over the window
  strict.run_max_time = r.time + 0.01;
  const ExperimentResult longer = Experiment::from_checkpoint(strict, ck).run({});
  EXPECT_GT(longer.steps, r.steps) << "the stricter rule does not see it at rest at the old stop";
  EXPECT_GT(longer.samples.size(), r.samples.size());
  std::printf(
      "[measured] ExperimentRules arrest: stopped at t = %.4f s, depth range %.3g um over the last %.g s, Z_max = %.3f "
      "mm\n",
      r.time, 1e6 * range, s.run_arrest_time, 1e3 * zmax);
  fs::remove_all(cache);
}

// time.rule = contact: dt = fraction x the shortest Hertz contact duration at time.impact_speed
// over the pairs that can meet (bed-bed at the smallest radius, bed-intruder, bed-wall,
// intruder-wall; not intruder-intruder: there is one intruder), computed here by Johnson eq.
// 11.24; time.rule = rayleigh: dt = fraction x the shortest t_R = pi r sqrt(rho/G) / (0.1631 nu +
// 0.8766) (Li, Xu & Thornton 2005, eq. 22) over the particle materials at their smallest radius.
// The simulator's t_c coefficient is the rounded 2.87 (exact 2.8683): 0.06 %.
TEST(ExperimentRules, TimeStepRulesChooseTheStepTheyShould) {
  for (const std::string rule : {"contact", "rayleigh"}) {
    Scene s = tiny_scene(fs::temp_directory_path(), 10);
    s.time_rule = rule;
    const double fraction = rule == "contact" ? 0.05 : 0.1;  // 0.1 of t_c would be above the stability limit
    s.time_dt_fraction = fraction;
    s.time_impact_speed = 1.5;
    validate_scene(s, "dt");
    // the run's World (scene_world_spec: materials bed, intruder, wall; box walls) on a few
    // particles of the bed's size range and the intruder
    std::vector<ParticleSpec<2>> ps;
    for (int i = 0; i < 8; ++i) {
      ParticleSpec<2> p;
      p.radius = 0.5 * s.bed_diameter * (1 + s.bed_spread * (i / 3.5 - 1));
      p.x = {0.005 + 0.0065 * (i % 4), 0.01 + 0.007 * (i / 4)};
      ps.push_back(p);
    }
    ParticleSpec<2> q;
    q.radius = 0.5 * s.intruder_d();
    q.material = 1;
    q.x = {0.02, 0.03};
    ps.push_back(q);
    const World<2, double> world(scene_world_spec(s, ps, s.bed_density(), 0.0));
    double rmin = 1;
    for (std::size_t i = 0; i + 1 < ps.size(); ++i) rmin = std::min(rmin, ps[i].radius);
    const Material &b = s.bed_material, &in = s.intruder_material, &w = s.wall_material;
    const double rho_b = s.bed_density(), ri = 0.5 * s.intruder_d();
    const double mb = test::cf::sphere_mass(rmin, rho_b), mi = test::cf::sphere_mass(ri, in.rho);
    using test::cf::E_star;
    const double v = s.time_impact_speed;
    const double tc = std::min(
        {test::cf::hertz_duration(mb / 2, rmin / 2, E_star(b.E, b.nu, b.E, b.nu), v),
         test::cf::hertz_duration(mb * mi / (mb + mi), rmin * ri / (rmin + ri), E_star(b.E, b.nu, in.E, in.nu), v),
         test::cf::hertz_duration(mb, rmin, E_star(b.E, b.nu, w.E, w.nu), v),
         test::cf::hertz_duration(mi, ri, E_star(in.E, in.nu, w.E, w.nu), v)});
    auto rayleigh = [](double r, double rho, const Material& M) {
      const double G = M.E / (2 * (1 + M.nu));
      return std::numbers::pi * r * std::sqrt(rho / G) / (0.1631 * M.nu + 0.8766);
    };
    // the shortest over the particle materials (here the steel intruder's, 3.4x shorter than the bed's)
    const double tR = std::min(rayleigh(rmin, rho_b, b), rayleigh(ri, in.rho, in));
    const double expect = fraction * (rule == "contact" ? tc : tR);
    std::printf("[measured] ExperimentRules time.rule = %s: dt = %.6e s vs %.6e s (%+.3f %%)\n", rule.c_str(),
                world.dt(), expect, 100 * (world.dt() / expect - 1));
    EXPECT_NEAR(world.dt(), expect, 1e-3 * expect) << rule;
  }
}

// ---- state completeness --------------------------------------------------------------------------

// The hash that the resume and output tests compare covers every part of the state that shapes
// the rest of the trajectory, the rolling histories of pairs and walls included.
TEST(StateHash, CoversPositionsVelocitiesSpinsAndEveryHistory) {
  WorldSpec<2> spec;
  Material m;
  m.E = 3.37e8;
  m.rho = 490;
  m.rolling_friction = 0.1;
  spec.materials = {m};
  spec.config.rolling = true;
  // three discs on the floor, pressed together and spinning: every history is loaded
  for (int i = 0; i < 3; ++i) {
    ParticleSpec<2> p;
    p.x = {0.01 + 0.004999 * i, 0.002499};
    p.w = {i % 2 ? 3.0 : -2.0};
    p.v = {-0.02 * i, -0.01};
    spec.particles.push_back(p);
  }
  spec.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 0}};
  World<2, double> w(spec);
  w.run(10);
  const auto ph = w.pair_histories();
  const auto wh = w.wall_histories();
  ASSERT_FALSE(ph.empty());
  ASSERT_FALSE(wh.empty());
  ASSERT_NE(ph.front().xi_r, 0.0);
  ASSERT_NE(wh.front().xi_r, 0.0);
  const std::uint64_t h0 = state_hash(w);
  auto changed = [&](auto&& edit) {
    World<2, double> c = w;
    EXPECT_EQ(state_hash(c), h0);
    edit(c);
    return state_hash(c) != h0;
  };
  EXPECT_TRUE(changed([](World<2, double>& c) { c.particles_mut().x[0][1] += 1e-12; })) << "position";
  EXPECT_TRUE(changed([](World<2, double>& c) { c.particles_mut().v[1][2] += 1e-12; })) << "velocity";
  EXPECT_TRUE(changed([](World<2, double>& c) { c.particles_mut().w[0][0] += 1e-9; })) << "spin";
  EXPECT_TRUE(changed([&](World<2, double>& c) {
    auto h = ph;
    h.front().xi *= 1.001;
    c.set_pair_histories(h);
  })) << "tangential pair history";
  EXPECT_TRUE(changed([&](World<2, double>& c) {
    auto h = ph;
    h.front().xi_r *= 1.001;
    c.set_pair_histories(h);
  })) << "rolling pair history";
  EXPECT_TRUE(changed([&](World<2, double>& c) {
    auto h = wh;
    h.front().xi *= 1.001;
    c.set_wall_histories(h);
  })) << "tangential wall history";
  EXPECT_TRUE(changed([&](World<2, double>& c) {
    auto h = wh;
    h.front().xi_r *= 1.001;
    c.set_wall_histories(h);
  })) << "rolling wall history";
}

// Resume with rolling resistance on: the rolling histories are checkpointed, and the resumed run
// ends in bitwise the same state (hash over every history) as the uninterrupted one.
TEST(Experiment, ResumeWithRollingOnEqualsUninterrupted) {
  const fs::path cache = temp_dir("resume-rolling");
  Scene s = tiny_scene(cache);
  s.contact_rolling = true;
  s.bed_material.rolling_friction = 0.1;
  s.intruder_material.rolling_friction = 0.1;
  s.wall_material.rolling_friction = 0.1;
  validate_scene(s, "rolling");
  const PreparedBed bed = prepare_bed(s, quiet);
  Experiment whole(s, bed);
  const ExperimentResult ref = whole.run({});
  std::size_t rolling_loaded = 0;
  for (const auto& h : whole.world().pair_histories()) rolling_loaded += h.xi_r != 0;
  for (const auto& h : whole.world().wall_histories()) rolling_loaded += h.xi_r != 0;
  EXPECT_GT(rolling_loaded, 10u) << "the rolling springs are in use";
  Experiment first(s, bed);
  ExperimentOptions o;
  o.checkpoint_path = (cache / "ck.bin").string();
  o.stop_after_steps = 1234;
  ASSERT_TRUE(first.run(o).interrupted);
  Experiment second = Experiment::from_checkpoint(s, o.checkpoint_path);
  EXPECT_EQ(second.world().pair_histories(), first.world().pair_histories()) << "histories restored";
  const ExperimentResult rest = second.run({});
  EXPECT_EQ(rest.steps, ref.steps);
  EXPECT_EQ(rest.state_hash, ref.state_hash) << "resumed run with rolling ends in a different state";
  fs::remove_all(cache);
}
}  // namespace
}  // namespace qs
