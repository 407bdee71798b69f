// Verification 7: bad parameters are refused with a message naming the parameter and its
// allowed range, in the library and on the command line (non-zero exit).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>

#include "app/commands.h"
#include "app/scene.h"
#include "render/render_options.h"
#include "sim/bed.h"
#include "sim/material.h"
#include "sim/ranges.h"
#include "tests/helpers.h"

namespace qs {
namespace {

WorldSpec<2> valid_spec() {
  WorldSpec<2> s;
  s.materials = {test::bed_material(), test::intruder_material()};
  ParticleSpec<2> p;
  p.x = {0.0, 2.5e-3};
  s.particles = {p};
  s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 0}};
  return s;
}

// The key table's row of key.
SceneKey row(const std::string& key) {
  for (const SceneKey& k : scene_keys())
    if (k.key == key) return k;
  throw std::runtime_error("no key " + key);
}

void expect_refused(const std::function<void(WorldSpec<2>&)>& spoil, const std::string& key,
                    const std::string& allowed) {
  WorldSpec<2> s = valid_spec();
  spoil(s);
  try {
    World<2, double> w(s);
    ADD_FAILURE() << "accepted a bad " << key;
  } catch (const ParameterError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(key), std::string::npos) << what;
    EXPECT_NE(what.find("allowed: " + allowed), std::string::npos) << what;
  }
}

TEST(Validation, ValidSpecIsAccepted) { EXPECT_NO_THROW((World<2, double>(valid_spec()))); }

TEST(Validation, MaterialRanges) {
  expect_refused([](auto& s) { s.materials[0].E = 0; }, "material 'bed': E = 0", "E > 0");
  expect_refused([](auto& s) { s.materials[0].E = -3e9; }, "E = -3e+09", "E > 0");
  expect_refused([](auto& s) { s.materials[0].nu = 0.5; }, "nu = 0.5", "-1 < nu < 0.5");
  expect_refused([](auto& s) { s.materials[1].nu = -1.0; }, "material 'intruder': nu = -1", "-1 < nu < 0.5");
  expect_refused([](auto& s) { s.materials[0].restitution = 0; }, "restitution = 0", "0 < e <= 1");
  expect_refused([](auto& s) { s.materials[0].restitution = 1.2; }, "restitution = 1.2", "0 < e <= 1");
  expect_refused([](auto& s) { s.materials[0].friction = -0.1; }, "friction = -0.1", "mu >= 0");
  expect_refused([](auto& s) { s.materials[0].rolling_friction = -1; }, "rolling_friction = -1", "mu_r >= 0");
  expect_refused([](auto& s) { s.materials[0].rho = 0; }, "rho = 0", "rho > 0");
}

TEST(Validation, ParticleAndWallRanges) {
  expect_refused([](auto& s) { s.particles[0].radius = 0; }, "particle 0: radius = 0", "> 0");
  expect_refused([](auto& s) { s.particles[0].radius = -1e-3; }, "radius = -0.001", "> 0");
  expect_refused([](auto& s) { s.particles[0].material = 7; }, "particle 0: material = 7", "0..1");
  expect_refused([](auto& s) { s.walls[0].normal = {0.0, 0.0}; }, "wall 'floor': |normal| = 0", "a non-zero");
  expect_refused([](auto& s) { s.config.skin = 0; }, "skin = 0", "skin > 0");
  expect_refused([](auto& s) { s.config.max_overlap_fraction = 1.5; }, "max_overlap_fraction", "0 < f < 1");
}

TEST(Validation, TimeStepRanges) {
  expect_refused(
      [](auto& s) {
        s.config.dt.mode = TimeStepMode::fixed;
        s.config.dt.value = -1e-7;
      },
      "dt = -1e-07", "> 0");
  expect_refused([](auto& s) { s.config.dt.value = 1.5; }, "dt_fraction = 1.5", "0 < fraction <= 1");
  expect_refused(
      [](auto& s) {
        s.config.dt.mode = TimeStepMode::fixed;
        s.config.dt.value = 1e-4;
      },
      "above the stability limit", "0 < dt <= ");
}

TEST(Validation, DensityDependsOnlyOnParticleMaterials) {
  // a wall-only material needs no density
  WorldSpec<2> s = valid_spec();
  s.materials.push_back(Material{"steel-wall", 200e9, 0.3, 0.0, 0.5, 0.5, 0.0});
  s.walls[0].material = 2;
  EXPECT_NO_THROW((World<2, double>(s)));
}

TEST(Validation, SceneKeysRefuseUnknownKeysAndBadValues) {
  Scene sc;
  auto refused = [&](const std::string& set, const std::string& expect) {
    try {
      apply_setting(sc, set);
      ADD_FAILURE() << "accepted " << set;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  refused("bed.colour=red", "unknown key 'bed.colour'");
  refused("bed.count=many", "expected an integer");
  refused("bed.count=0", "allowed: 1 .. 10000000");
  refused("bed.material.E=soft", "expected a finite number");
  refused("contact.law=jkr", "allowed: hertz, linear");
  refused("contact.rolling=maybe", "expected true or false");
  refused("noequals", "expected key=value");
}

// The command line: the same refusals, a non-zero exit and the message on stderr.
int run_cli(const std::string& args, std::string& err) {
  const std::string cmd = std::string(QS_BINARY) + " " + args + " 2>&1 >/dev/null";
  FILE* f = popen(cmd.c_str(), "r");
  err.clear();
  char buf[4096];
  while (fgets(buf, sizeof buf, f)) err += buf;
  const int status = pclose(f);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Validation, CommandLineExitsNonZeroNamingTheParameter) {
  struct Case {
    const char* set;
    const char* expect;
  };
  const Case cases[] = {
      {"bed.material.E=-1", "key 'bed.material': E = -1 is out of range; allowed: E > 0"},
      {"bed.material.nu=0.7", "nu = 0.7 is out of range; allowed: -1 < nu < 0.5"},
      {"wall.material.restitution=0", "key 'wall.material': restitution = 0 is out of range; allowed: 0 < e <= 1"},
      {"bed.material.friction=-0.2", "friction = -0.2 is out of range; allowed: mu >= 0"},
      {"bed.material.rho=0", "rho = 0 is out of range; allowed: rho > 0"},
      {"bed.diameter=-0.005", "key 'bed.diameter' = -0.005 is out of range; allowed: > 0 (m)"},
      {"time.rule=fixed --set time.dt=1e-3", "above the stability limit"},
      {"time.dt=1e-7", "key 'time.dt' needs time.rule = \"fixed\""},
      {"intruder.zeta=3.5 --set intruder.diameter=0.01", "are both given"},
      {"bed.typo=1", "unknown key 'bed.typo'"},
  };
  for (const Case& c : cases) {
    std::string err;
    const int code = run_cli(std::string("run -q --no-output --set ") + c.set, err);
    EXPECT_EQ(code, 2) << c.set << ": " << err;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.set << ": " << err;
  }
}

// The key table is the one validator: every numeric row's range is checked from the row, sim's
// ranges are sim's (sim/ranges.h), and a derived key is "unset" until given.
// The bed generator, the world's set-up and the frame renderer refuse at the bounds the key table
// shows: both read them from one declaration (sim/ranges.h, render/render_options.h)
TEST(Validation, SimAndTheRendererRefuseAtTheKeyTablesBounds) {
  EXPECT_EQ(row("bed.spread").range->text(), ranges::bed_spread.text());
  EXPECT_EQ(row("bed.diameter").range->text(), ranges::bed_diameter.text());
  EXPECT_EQ(row("settle.lattice_gap").range->text(), ranges::lattice_gap.text());
  EXPECT_EQ(row("numerics.freeze_speed").range->text(), ranges::sleep_speed.text());
  auto shows = [&](const std::string& key, const std::string& allowed) {
    EXPECT_NE(row(key).help.find("[" + allowed + "]"), std::string::npos) << key << ": " << row(key).help;
  };
  shows("bed.count", "1 .. " + std::to_string(ranges::kMaxBedCount));
  shows("render.height", std::to_string(kMinImageHeight) + " .. " + std::to_string(kMaxImageSize));
  shows("run.parallel_grain", "1 .. " + std::to_string(ranges::kMaxParallelGrain));
  shows("numerics.energy_check_interval", "0 .. " + std::to_string(ranges::kMaxEnergyCheckEvery));

  const auto refuses = [](const std::function<void()>& f, const std::string& text) {
    try {
      f();
      ADD_FAILURE() << "not refused: " << text;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  BedGenSpec b;
  b.spread = 0.5;  // sim allowed up to 1 before; the table 0.5
  refuses([&] { validate_bed(b); }, "bed.spread = 0.5 is out of range; allowed: " + ranges::bed_spread.text());
  b.spread = std::nextafter(0.5, 0.0);
  EXPECT_NO_THROW(validate_bed(b));
  b = BedGenSpec{};
  b.count = ranges::kMaxBedCount + 1;
  refuses([&] { validate_bed(b); }, "bed.count");
  b = BedGenSpec{};
  b.lattice_gap = 0.0005;
  refuses([&] { validate_bed(b); }, ranges::lattice_gap.text());

  RenderOptions o;
  o.width = 64;
  o.height = kMinImageHeight - 1;  // the renderer allowed 1 before; the table 16
  refuses([&] { check_render_options(o); }, "height = " + std::to_string(kMinImageHeight - 1));
  o.height = kMinImageHeight;
  EXPECT_NO_THROW(check_render_options(o));

  expect_refused([](auto& s) { s.config.parallel_grain = ranges::kMaxParallelGrain + 1; }, "parallel_grain",
                 "1 .. " + std::to_string(ranges::kMaxParallelGrain));
  expect_refused(
      [](auto& s) {
        s.config.sleep.enabled = true;
        s.config.sleep.speed = 0;
      },
      "sleep.speed = 0", ranges::sleep_speed.text());
}

TEST(Validation, KeyTableHoldsEveryRangeAndShowsUnsetKeys) {
  const Scene def;
  int ranged = 0;
  for (const SceneKey& k : scene_keys()) {
    if (k.type == SceneKey::real && k.range) {
      ++ranged;
      ASSERT_TRUE(k.number) << k.key;
      EXPECT_NE(k.help.find(k.range->text()), std::string::npos) << k.key << ": " << k.help;
      // the default lies in its own range unless the key is unset by default
      if (k.unset.empty()) {
        EXPECT_TRUE(k.range->contains(k.number(def))) << k.key << " = " << k.get(def);
      }
    }
    if (!k.unset.empty()) {
      EXPECT_EQ(k.shown(def), "unset") << k.key;
    }
  }
  EXPECT_GE(ranged, 40);
  // sim's ranges are referred to, not copied
  EXPECT_EQ(row("contact.skin").range->text(), ranges::skin.text());
  EXPECT_EQ(row("bed.material.nu").range->text(), ranges::nu.text());
  EXPECT_EQ(row("regime.min_speed").range->text(), ranges::min_speed.text());
  // and so are the renderer's (render/render_options.h)
  EXPECT_EQ(row("render.zoom").range->text(), render_ranges::zoom.text());
  EXPECT_EQ(row("render.chain_threshold").range->text(), render_ranges::chain_threshold.text());
  EXPECT_EQ(row("render.chain_force").range->text(), render_ranges::chain_force.text());
  EXPECT_EQ(row("intruder.diameter").shown(def), "unset");
  EXPECT_EQ(row("time.dt").shown(def), "unset");
  Scene given = def;
  apply_setting(given, "intruder.diameter=0.012");
  EXPECT_EQ(row("intruder.diameter").shown(given), "0.012");
  // a row's range refuses out-of-range values, naming the key and the range
  for (const auto& [set, expect] : std::vector<std::pair<std::string, std::string>>{
           {"contact.skin=0", "key 'contact.skin' = 0 is out of range; allowed: skin > 0 (m)"},
           {"settle.lattice_gap=0.0001", "key 'settle.lattice_gap' = 0.0001 is out of range; allowed: >= 0.001"},
           {"output.checkpoint_interval=-1", "allowed: >= 0 (s)"},
           {"regime.plateau_fraction=1.5", "allowed: 0 < plateau_fraction <= 1"},
           {"render.zoom=0", "key 'render.zoom' = 0 is out of range; allowed: zoom > 0"},
           {"render.zoom=-2", "key 'render.zoom' = -2 is out of range; allowed: zoom > 0"},
           {"render.chain_threshold=-0.5",
            "key 'render.chain_threshold' = -0.5 is out of range; allowed: chain_threshold >= 0"},
           {"render.chain_force=-1", "key 'render.chain_force' = -1 is out of range; allowed: chain_force >= 0 (N)"}}) {
    Scene s = quick_scene();
    apply_setting(s, set);
    try {
      validate_scene(s, "test");
      ADD_FAILURE() << "accepted " << set;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << set << ": " << e.what();
    }
  }
}

TEST(Validation, RangeTextAndBounds) {
  EXPECT_EQ(ranges::E.text(), "E > 0 (Pa)");
  EXPECT_EQ(ranges::nu.text(), "-1 < nu < 0.5");
  EXPECT_EQ(ranges::restitution.text(), "0 < e <= 1");
  EXPECT_EQ(ranges::background_damping.text(), ">= 0 (1/s)");
  EXPECT_TRUE(ranges::restitution.contains(1.0));
  EXPECT_FALSE(ranges::restitution.contains(0.0));
  EXPECT_FALSE(ranges::friction.contains(std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(ranges::friction.contains(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_TRUE(ranges::friction.contains(0.0));
}

// A run's parameters come back typed through the same table: scene_parameters, then
// scene_from_parameters, gives the same values and the resolved density and diameter.
TEST(Validation, SceneFromParametersRoundTrips) {
  Scene s = quick_scene();
  apply_setting(s, "intruder.psi=37.5");
  apply_setting(s, "intruder.zeta=3.5");
  apply_setting(s, "bed.material.friction=0.3");
  const auto params = scene_parameters(s);
  const Scene back = scene_from_parameters(params, "run.h5");
  EXPECT_EQ(back.bed_density(), s.bed_density());
  EXPECT_EQ(back.intruder_d(), s.intruder_d());
  EXPECT_EQ(back.bed_material.friction, 0.3);
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(mixed_friction(back.bed_material.friction, back.wall_material.friction), std::sqrt(0.3 * 0.5));
  auto bad = params;
  bad.emplace_back("bed.colour", "red");
  try {
    scene_from_parameters(bad, "run.h5");
    ADD_FAILURE() << "accepted an unknown key";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("run.h5: parameters: unknown key 'bed.colour'"), std::string::npos)
        << e.what();
  }
}

// The scene.toml a run writes (every key given) re-reads as the same scene, for the built-in quick
// scene too: `quicksand run` with no scene file, Ctrl-C, `run --resume` found "a different scene"
// when the file held only its name (the quick scene's own values fell back to the file defaults).
TEST(SceneToml, TheWrittenSceneReReadsAsTheSameSceneForTheBuiltInQuickSceneAndAFile) {
  Scene quick = quick_scene();
  apply_setting(quick, "intruder.zeta=3");
  const Scene back = parse_scene(scene_toml(quick), "scene.toml");
  EXPECT_EQ(scene_parameters(back), scene_parameters(quick));
  EXPECT_EQ(back.name, "quick");
  EXPECT_EQ(back.bed_count, 800);

  // a key the quick scene's own value excludes is still allowed, and takes its place
  Scene dense = quick_scene();
  apply_setting(dense, "bed.material.rho=100");
  validate_scene(dense, "quick + rho");
  // (every parameter but intruder.psi, which the given density makes moot: the run's fingerprint
  // leaves it out then)
  auto without_psi = [](const Scene& x) {
    auto p = scene_parameters(x);
    std::erase_if(p, [](const auto& kv) { return kv.first == "intruder.psi"; });
    return p;
  };
  EXPECT_EQ(without_psi(parse_scene(scene_toml(dense), "scene.toml")), without_psi(dense));
  EXPECT_EQ(parse_scene(scene_toml(dense), "scene.toml").bed_density(), 100.0);

  const Scene file = parse_scene("name = \"f\"\nbed.count = 300\nintruder.psi = 35\n", "f.toml");
  EXPECT_EQ(scene_parameters(parse_scene(scene_toml(file), "scene.toml")), scene_parameters(file));
}

}  // namespace
}  // namespace qs
