// The experiment end to end: scene files, bed reuse across densities, the free surface, output
// that never changes the physics, resume equal to an uninterrupted run, kill-and-read.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "app/bed_prep.h"
#include "app/experiment.h"
#include "app/h5md.h"
#include "app/scene.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

// a fresh temporary folder per test
fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("qs-test-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A small, quick scene: 150 particles in a 4 cm box, a zeta = 2 intruder; bed and walls 10x
// softer than the paper's (a 3x larger step), which these mechanism tests do not depend on.
Scene tiny_scene(const fs::path& cache, double psi = 100) {
  Scene s;
  s.name = "tiny";
  s.bed_count = 150;
  s.bed_width = 0.04;
  s.bed_material.E = s.wall_material.E = 3.37e8;
  s.psi = psi;
  s.settle_speed = 1e-3;
  s.settle_max_time = 1.0;
  s.bed_cache = cache.string();
  s.max_time = 0.02;
  s.kinematics_interval = 2e-4;
  s.frame_interval = 2e-3;
  s.checkpoint_interval = 5e-3;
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
  EXPECT_DOUBLE_EQ(s.zeta, 2.0);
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
  other.seed = 2;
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

}  // namespace
}  // namespace qs
