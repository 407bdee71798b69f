// Beds from LAMMPS / LIGGGHTS data files (issue 9 item 5, scene key bed.file; app/lammps_data.h):
// a bed written as a data file reads back as the same particles and runs as a quicksand bed;
// malformed files are refused naming the file and line, exit 2, before anything is written; the
// example scene on the benchmark bed sets up.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/bed_prep.h"
#include "app/lammps_data.h"
#include "app/scene.h"
#include "sim/core.h"
#include "tests/tiny_scene.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

fs::path temp_dir(const std::string& name) { return test::temp_dir("bedfile", name); }

// the tiny scene of the other tests (tests/tiny_scene.h), without pictures
Scene tiny(const fs::path& cache, double psi = 100) {
  Scene s = test::tiny_scene(cache, psi);
  s.render_enabled = false;
  return s;
}

const Log quiet = [](const std::string&) {};

TEST(BedFile, ABedWrittenAsLammpsDataReadsBackAsTheSameParticlesAndRunsReequilibrated) {
  const fs::path dir = temp_dir("roundtrip");
  const Scene gen = tiny(dir / "beds");
  const PreparedBed made = prepare_bed(gen, quiet);  // sedimented by quicksand
  const fs::path data = dir / "bed.data";
  write_lammps_data(data.string(), made.particles, gen.bed_width, 0.5, made.density);

  const LammpsBed b = read_lammps_bed(data.string());
  ASSERT_EQ(b.particles.size(), made.particles.size());
  for (std::size_t i = 0; i < b.particles.size(); ++i) {  // bitwise: full-precision text both ways
    EXPECT_EQ(b.particles[i].x, made.particles[i].x) << i;
    EXPECT_EQ(b.particles[i].radius, made.particles[i].radius) << i;
  }
  EXPECT_EQ(b.density, made.density);
  EXPECT_EQ(b.width, gen.bed_width);
  double rmax = 0, sum = 0;
  for (const auto& p : made.particles) rmax = std::max(rmax, p.radius), sum += 2 * p.radius;
  EXPECT_DOUBLE_EQ(b.mean_diameter, sum / 150);
  double dev = 0;  // the spread is the largest deviation from the file's own mean diameter
  for (const auto& p : made.particles) dev = std::max(dev, std::abs(2 * p.radius / b.mean_diameter - 1));
  EXPECT_EQ(b.spread, dev);
  EXPECT_LT(b.spread, gen.bed_spread + 0.01) << "the generated sizes are within +-10 % of the nominal mean";

  // the same bed as a scene key: count, sizes and width come from the file
  std::ofstream(dir / "s.toml") << "name = \"fromfile\"\n[bed]\nfile = \"" << data.string()
                                << "\"\n[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n[settle]\n"
                                   "speed = 1e-3\ncache = \""
                                << (dir / "beds2").string() << "\"\n[render]\nenabled = false\n";
  Scene s = load_scene((dir / "s.toml").string());
  validate_scene(s, "s.toml");
  EXPECT_EQ(s.bed_count, 150);
  EXPECT_EQ(s.bed_width, gen.bed_width);
  EXPECT_EQ(s.bed_diameter, b.mean_diameter);
  EXPECT_FALSE(s.explicitly_set.count("bed.count")) << "set from the file, not given";
  std::vector<std::string> log;
  const PreparedBed p = prepare_bed(s, [&](const std::string& m) { log.push_back(m); });
  EXPECT_TRUE(p.report.settled);
  EXPECT_FALSE(p.from_cache);
  EXPECT_EQ(p.density, 49.0);
  // a bed quicksand settled under the same law hardly moves when re-equilibrated
  double moved = 0;
  for (std::size_t i = 0; i < p.particles.size(); ++i)
    moved = std::max(
        moved, std::hypot(p.particles[i].x[0] - made.particles[i].x[0], p.particles[i].x[1] - made.particles[i].x[1]));
  EXPECT_LT(moved, 1e-3 * s.bed_diameter);
  std::string all;
  for (const auto& m : log) all += m + "\n";
  EXPECT_NE(all.find("150 particles from " + data.string()), std::string::npos) << all;
  EXPECT_NE(all.find("largest displacement"), std::string::npos) << all;
  // a second preparation loads the cached re-equilibrated bed bitwise; another density is another file
  const PreparedBed q = prepare_bed(s, quiet);
  EXPECT_TRUE(q.from_cache);
  for (std::size_t i = 0; i < p.particles.size(); ++i) EXPECT_EQ(q.particles[i].x, p.particles[i].x);
  Scene s10 = s;
  apply_setting(s10, "intruder.psi=10");
  EXPECT_EQ(bed_key(s10), p.key);
  const PreparedBed r = prepare_bed(s10, quiet);
  EXPECT_FALSE(r.from_cache);
  EXPECT_EQ(r.density, 490.0);
  EXPECT_LT(r.surface_shift, 0.0) << "ten times the weight compresses the bed";
  // the file's content is the bed's identity
  { std::ofstream(data, std::ios::app) << "\n"; }
  EXPECT_NE(bed_key(s), p.key);
  fs::remove_all(dir);
}

struct BedFileCli : ::testing::Test {
  fs::path dir;
  void SetUp() override { dir = temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name()); }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  int run(const std::string& args, const fs::path& cwd) {
    const std::string cmd = "cd " + cwd.string() + " && " + std::string(QS_BINARY) + " " + args + " > " +
                            (dir / "out.txt").string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() { return slurp(dir / "out.txt"); }
};

// three grains on the floor of a 3 cm box (d = 5 mm, density 49), then `tail`
std::string good_data(const std::string& atoms_extra = "", const std::string& header_extra = "") {
  return "LAMMPS data file\n\n3 atoms\n1 atom types\n" + header_extra +
         "\n0 0.03 xlo xhi\n0 0.1 ylo yhi\n-0.01 0.01 zlo zhi\n\nAtoms # sphere\n\n"
         "1 1 0.005 49 0.0025 0.0025 0 0 0 0\n"
         "2 1 0.005 49 0.0075 0.0025 0 0 0 0\n"
         "3 1 0.005 49 0.0125 0.0025 0 0 0 0\n" +
         atoms_extra;
}

TEST_F(BedFileCli, MalformedFilesAreRefusedNamingFileAndLineExitTwoNothingWritten) {
  struct Case {
    std::string name, data, expect;
  };
  const std::string hdr = "LAMMPS data file\n\n";
  auto replace = [](std::string s, const std::string& a, const std::string& b) {
    s.replace(s.find(a), a.size(), b);
    return s;
  };
  const std::string g = good_data();
  const std::vector<Case> cases = {
      {"count", replace(g, "3 atoms", "4 atoms"), "bad.data:10: the header says 4 atoms, the Atoms section holds 3"},
      {"overlap", replace(g, "0.0075 0.0025", "0.0070 0.0025"),
       "bad.data:13: atom 2 overlaps atom 1 (line 12) by 0.2 of the smaller radius"},
      {"outside", replace(g, "0.0125 0.0025", "0.0425 0.0025"),
       "bad.data:14: atom 3 at (0.0425, 0.0025, 0) is outside the box"},
      {"wall", replace(g, "0.0025 0.0025 0", "0.0015 0.0025 0"),
       "bad.data:12: atom 1 at (0.0015, 0.0025), radius 0.0025 m, reaches 0.4 radii into a wall"},
      {"floor", replace(g, "0.0125 0.0025", "0.0125 0.0015"), "bad.data:14: atom 3 at (0.0125, 0.0015)"},
      {"atomic", replace(g, "3 1 0.005 49 0.0125 0.0025 0 0 0 0", "3 1 0.0125 0.0025 0"),
       "bad.data:14: expected 'id type diameter density x y z [ix iy iz]' (atom_style sphere), found 5 values"},
      {"style", replace(g, "Atoms # sphere", "Atoms # atomic"), "bad.data:10: Atoms section of style 'atomic'"},
      {"number", replace(g, "2 1 0.005 49", "2 1 0.005x 49"), "bad.data:13: diameter '0.005x'"},
      {"nan", replace(g, "2 1 0.005 49 0.0075", "2 1 0.005 49 nan"), "bad.data:13: x y z: expected finite numbers"},
      {"zero", replace(g, "2 1 0.005 49", "2 1 0 49"), "bad.data:13: diameter '0': expected a finite number > 0"},
      {"duplicate", replace(g, "3 1 0.005", "2 1 0.005"), "bad.data:14: atom id 2 again (also at line 13)"},
      {"3d", replace(g, "0.0125 0.0025 0 0", "0.0125 0.0025 0.003 0"), "bad.data:14: atom 3 has z = 0.003"},
      {"density", replace(g, "3 1 0.005 49", "3 1 0.005 2500"), "bad.data:14: atom 3 has density 2500"},
      {"triclinic", good_data("", "0 0 0 xy xz yz\n"), "bad.data:5: a triclinic box"},
      {"nobox", replace(g, "0 0.03 xlo xhi\n", ""), "bad.data: no 'xlo xhi' and 'ylo yhi' header lines"},
      {"noatoms", hdr + "0 0.03 xlo xhi\n", "bad.data: no 'N atoms' header line"},
      {"header", replace(g, "1 atom types", "1 atom kinds"), "bad.data:4: unexpected header line"},
      {"more", good_data("4 1 0.005 49 0.0175 0.0025 0\n"), "bad.data:15: more atoms than the header's 3"},
      {"empty", "", "bad.data: empty file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::ofstream(dir / "bad.data", std::ios::trunc) << c.data;
    std::ofstream(dir / "s.toml", std::ios::trunc)
        << "name = \"x\"\n[bed]\nfile = \"bad.data\"\n[settle]\ncache = \"cache\"\n[render]\nenabled = false\n";
    EXPECT_EQ(run("bed s.toml", dir), 2) << output();
    const std::string out = output();
    EXPECT_NE(out.find("s.toml:3: "), std::string::npos) << out;  // the scene's line, then the file's
    EXPECT_NE(out.find(c.expect), std::string::npos) << out;
    EXPECT_EQ(out.find('\n'), out.size() - 1) << "one line: " << out;
    EXPECT_FALSE(fs::exists(dir / "cache")) << "refused before anything is written";
  }
  // the file decides the bed: its keys given as well are refused; so are a folder and a device
  std::ofstream(dir / "ok.data") << g;
  std::ofstream(dir / "s.toml", std::ios::trunc) << "name = \"x\"\n[settle]\ncache = \"cache\"\n";
  EXPECT_EQ(run("bed s.toml --set bed.file=ok.data --set bed.count=100", dir), 2) << output();
  EXPECT_NE(output().find("key 'bed.count' is given with bed.file = 'ok.data'"), std::string::npos) << output();
  EXPECT_EQ(run("bed s.toml --set bed.file=.", dir), 2) << output();
  EXPECT_NE(output().find("is a folder"), std::string::npos) << output();
  EXPECT_EQ(run("bed s.toml --set bed.file=/dev/zero", dir), 2) << output();
  EXPECT_NE(output().find("not a regular file"), std::string::npos) << output();
  EXPECT_EQ(run("bed s.toml --set bed.file=missing.data", dir), 2) << output();
  EXPECT_NE(output().find("missing.data: cannot open the LAMMPS data file"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "cache"));
}

TEST_F(BedFileCli, TheExampleSceneOnTheBenchmarkBedSetsUpAndRuns) {
  // examples/bed8k.toml, as a user runs it from the repository (bed.file is relative to there).
  // Its re-equilibration to 1e-5 m/s takes 0.104 s simulated (362,440 steps of 8,000 grains,
  // docs/lammps-engine.md): here it is cut at 3 ms, which sets the bed up the same way, then a 2 ms run.
  const std::string sets = " --set settle.cache=" + (dir / "beds").string() + " --set settle.reequilibrate_time=0.003";
  ASSERT_EQ(run("bed examples/bed8k.toml" + sets, QS_SOURCE_DIR), 0) << output();
  const std::string out = output();
  EXPECT_NE(out.find("8000 particles from examples/beds/bed8k_settled.data (rho 49 kg/m^3)"), std::string::npos) << out;
  EXPECT_NE(out.find("(settle.reequilibrate_time reached) in 0.003 s simulated"), std::string::npos) << out;
  // the packing LAMMPS settled hardly moves under quicksand's law: measured 2.6e-2 d_p after 0.1 s
  const auto at = out.find("largest displacement from the file's positions is ");
  ASSERT_NE(at, std::string::npos) << out;
  const double moved = std::stod(out.substr(out.find('(', at) + 1));
  EXPECT_LT(moved, 0.05) << out;
  ASSERT_EQ(run("run examples/bed8k.toml" + sets + " --set run.max_time=0.002 --set render.enabled=false -q -o " +
                    (dir / "run").string(),
                QS_SOURCE_DIR),
            0)
      << output();
  EXPECT_TRUE(fs::exists(dir / "run" / "run.h5"));
}

}  // namespace
}  // namespace qs
