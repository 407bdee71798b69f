// LAMMPS as the engine: export-scene writes a deck Debian's LAMMPS (`lmp`) runs, import-lammps
// brings its dumps back as H5MD that quicksand reads, and at first contact the intruder's force
// and velocity agree with quicksand's own run of the same scene. Skipped when lmp is absent.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>
#include <vector>

#include "app/h5md.h"
#include "app/lammps_dump.h"
#include "app/lammps_engine.h"
#include "app/scene.h"
#include "sim/core.h"
#include "sim/restitution.h"
#include "tests/helpers.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

// What writing the dump fuzz target found in the importer (docs/faults.md, "Fuzzing"): each is
// refused naming the file and line, where it was undefined behaviour or silently accepted.
TEST(LammpsDump, BadStepsCountsNumbersIdsAndTypesAreRefusedNamingFileAndLine) {
  const std::string head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: ATOMS id type radius x y vx vy omegaz\n";
  const std::string rows = "1 1 0.0025 0.01 0.0025 0 0 0\n2 1 0.0025 0.015 0.0025 0 0 0\n3 2 0.005 0.0125 0.01 0 0 0\n";
  auto refused = [](const std::string& text, const std::string& expect) {
    try {
      (void)parse_dump(text, "p.dump");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  EXPECT_EQ(parse_dump(head + rows, "p.dump").size(), 1u);
  refused("ITEM: TIMESTEP\n1e300\n", "p.dump:2: the step 1e300 is not an integer >= 0");  // was a cast of 1e300
  refused("ITEM: TIMESTEP\n-3\n", "p.dump:2: the step -3");
  refused("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1e12\n", "p.dump:4: a count of '1e12'");
  refused("ITEM: TIME\nnan\n", "p.dump:2: expected a finite time");  // stod took nan and inf
  refused(head + "1 1 0.0025 inf 0.0025 0 0 0\n", "p.dump:6: expected a finite number, found 'inf'");
  refused(head + rows.substr(0, 20), "p.dump:6: a row of");

  Scene s = quick_scene();
  s.bed_count = 2;
  LammpsExportFacts ex;
  ex.dt = 1e-5, ex.release_y = 0.05, ex.bed_particles = 2;
  const std::string kin = "0 0 0.05 0 -0.0001 0\n10 0.0001 0.04999 -0.1 -0.0002 1\n";
  auto convert = [&](const std::string& k, const std::string& dump, const std::string& contacts,
                     const std::string& expect) {
    try {
      (void)convert_lammps_run(s, ex, k, "intruder.txt", parse_dump(dump, "p.dump"), "p.dump",
                               parse_dump(contacts, "c.dump"), "c.dump");
      if (!expect.empty()) ADD_FAILURE() << "accepted, expected: " << expect;
    } catch (const ParameterError& e) {
      EXPECT_FALSE(expect.empty()) << e.what();
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  const std::string c0 = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: ENTRIES a b c d\n";
  convert(kin, head + rows, c0 + "1 3 0.0074 0.01\n", "");
  convert(kin, head + "1 7 0.0025 0.01 0.0025 0 0 0\n" + rows.substr(rows.find('\n') + 1), "",
          "p.dump: step 0: atom 1 has type 7");  // was species 6, then 255 for type 0
  convert(kin, head + rows, c0 + "2 2 0.0 1\n", "c.dump: step 0: a contact of atoms 2 and 2");
  convert(kin, head + rows, c0 + "1.5 3 0.0 1\n", "not whole");
  convert("0 0 0.05 0 -0.0001 1e300\n10 0.0001 0.04999 -0.1 -0.0002 1\n", head + rows, "",
          "intruder.txt:1: the step and the contact count must be whole numbers");  // a cast of 1e300
}

TEST(LammpsEngine, TsujiInverseAndTheMatchedDamping) {
  // Tsuji's polynomial as LAMMPS evaluates it, at e = 0.5: 1.2728 - 4.2783/2 + 11.087/4 - 22.348/8
  // + 27.467/16 - 18.022/32 + 4.8218/64
  const double a05 = 1.2728 - 4.2783 / 2 + 11.087 / 4 - 22.348 / 8 + 27.467 / 16 - 18.022 / 32 + 4.8218 / 64;
  EXPECT_NEAR(tsuji_alpha(0.5), a05, 1e-14);
  for (double e : {0.05, 0.3, 0.5, 0.9, 0.999}) EXPECT_NEAR(tsuji_restitution_for(tsuji_alpha(e)), e, 1e-12) << e;
  EXPECT_THROW(tsuji_restitution_for(2.0), ParameterError);
  // the e the deck gives LAMMPS makes eta_n = alpha_T sqrt(m* 4/3 E* a) equal quicksand's
  // alpha sqrt(m* 2 E* a): alpha_T = sqrt(3/2) alpha
  const double alpha = alpha_for_restitution(NormalLaw::hertz, 0.5);
  EXPECT_NEAR(tsuji_alpha(tsuji_restitution_for(std::sqrt(1.5) * alpha)) * std::sqrt(4.0 / 3.0), alpha * std::sqrt(2.0),
              1e-12);
}

struct LammpsCli : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    if (std::system("command -v lmp > /dev/null 2>&1") != 0) {
      // in CI the clients are installed by .ci/run: a missing one is a failure, not a skip
      if (std::getenv("CI")) FAIL() << "CI is set but LAMMPS (lmp) is missing";
      GTEST_SKIP() << "LAMMPS (lmp) is not installed: setup.sh --clients installs Debian's lammps";
    }
    dir = fs::temp_directory_path() / ("qs-lmp-" + std::to_string(getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "tiny.toml") << "name = \"tiny\"\n[bed]\ncount = 150\nwidth = 0.04\n"
                                        "[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
                                        "[settle]\nspeed = 1e-3\nmax_time = 1.0\ncache = \""
                                     << (dir / "beds").string()
                                     << "\"\n[run]\nmax_time = 0.01\n"
                                        "[output]\nframe_interval = 2e-3\nkinematics_interval = 1e-4\n"
                                        "[render]\nenabled = false\n";
  }
  void TearDown() override {
    if (!dir.empty()) fs::remove_all(dir);
  }
  int sh(const std::string& cmd) {
    const int st = std::system(("cd " + dir.string() + " && " + cmd + " > out.txt 2>&1").c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() {
    std::ifstream in(dir / "out.txt");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
};

// The mean contact force on the intruder over the first 2 ms, and its speed at 2 ms.
std::pair<double, double> first_contact(const std::string& h5) {
  const auto s = H5mdReader(h5).samples();
  double f = 0, v = 0;
  int n = 0;
  for (const auto& k : s) {
    if (k.time > 2e-3 + 1e-12) break;
    f += k.force, ++n, v = k.velocity;
  }
  EXPECT_GT(n, 10) << h5;
  return {f / n, v};
}

TEST_F(LammpsCli, ExportedSceneRunsInLammpsAndAgreesAtFirstContact) {
  const std::string Q = QS_BINARY;
  ASSERT_EQ(sh(Q + " export-scene tiny.toml -o deck"), 0) << output();
  for (const char* f : {"in.quicksand.lmp", "bed.data", "scene.toml", "export.txt"})
    EXPECT_TRUE(fs::exists(dir / "deck" / f)) << f;
  EXPECT_EQ(sh(Q + " export-scene tiny.toml -o deck"), 2) << "an existing deck is not overwritten";
  ASSERT_EQ(sh("cd deck && lmp -in in.quicksand.lmp -log log.lammps -screen none"), 0) << output();
  ASSERT_EQ(sh(Q + " import-lammps deck/particles.dump deck/contacts.dump -o lammps.h5"), 0) << output();
  ASSERT_EQ(sh(Q + " run tiny.toml -o qs -q"), 0) << output();

  const H5mdReader rd((dir / "lammps.h5").string());
  EXPECT_EQ(rd.meta().n_particles, 151u);
  EXPECT_GE(rd.counts().frames, 5);  // t = 0, 2, ... ms up to the last kinematics sample
  // the box holds every particle of every frame, and the contacts came back with their forces
  bool some_contact = false;
  for (std::int64_t k = 0; k < rd.counts().frames; ++k) {
    const Frame f = rd.frame(k);
    for (std::size_t i = 0; i < f.y.size(); ++i) EXPECT_LE(f.y[i] + f.radius[i], rd.meta().box_height + 1e-12);
    for (const auto& c : f.contacts) some_contact |= c.fn > 0;
  }
  EXPECT_TRUE(some_contact);
  ASSERT_EQ(sh(Q + " info lammps.h5"), 0) << output();
  // the result keeps every digit (it had 4: dt 4.85e-07, Z_max to 0.01 mm): dt is the deck's step
  {
    std::ifstream deck(dir / "deck" / "in.quicksand.lmp");
    std::string line, dt;
    while (std::getline(deck, line))
      if (line.rfind("timestep ", 0) == 0) dt = line.substr(9);
    std::string stored;
    for (const auto& [k, v] : rd.result())
      if (k == "dt") stored = v;
    ASSERT_FALSE(dt.empty() || stored.empty())
        << "the deck's timestep '" << dt << "', the result's dt '" << stored << "'";
    EXPECT_EQ(std::stod(stored), std::stod(dt));
  }
  // quicksand's own tools take the LAMMPS run: fit (the model to its depth-time curve) and, with
  // GL, render (its frames, force chains from the contact dump)
  ASSERT_EQ(sh(Q + " fit lammps.h5 -o fit.png"), 0) << output();
  EXPECT_NE(output().find("whole depth-time curves (" +
                          std::to_string(H5mdReader((dir / "lammps.h5").string()).samples().size()) + " samples"),
            std::string::npos)
      << output();
  EXPECT_TRUE(fs::exists(dir / "fit.png"));
#if QS_WITH_GL
  ASSERT_EQ(sh(Q + " render lammps.h5 -o frames --last 1"), 0) << output();
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_000000.png") && fs::exists(dir / "frames" / "frame_000001.png"));
#endif

  // First contact: one Hertz contact under the released intruder, with E*, G*, the damping (through
  // Tsuji's e), mu and dt matched. What differs: LAMMPS starts without the cached bed's tangential
  // history, resets the spring on slip by its own rule, and does not clamp wall forces. Over the
  // first 2 ms these move the supporting grains by far less than their overlap: 2 % on the mean
  // force and 1 % on the speed hold that (measured: 0.4 % and 0.05 %).
  const auto [f_l, v_l] = first_contact((dir / "lammps.h5").string());
  const auto [f_q, v_q] = first_contact((dir / "qs" / "run.h5").string());
  std::printf("first 2 ms: mean force LAMMPS %.6g N, quicksand %.6g N (%.3f %%); v(2 ms) %.6g vs %.6g m/s (%.3f %%)\n",
              f_l, f_q, 100 * (f_l / f_q - 1), v_l, v_q, 100 * (v_l / v_q - 1));
  EXPECT_NEAR(f_l, f_q, 0.02 * f_q);
  EXPECT_NEAR(v_l, v_q, 0.01 * v_q);

  // the same deck on 2 MPI processes (when Open MPI is installed): it runs, and agrees as well
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) {
    std::printf("mpirun not installed: the 2-process run is skipped\n");
    return;
  }
  ASSERT_EQ(sh("cp -r deck deck2 && cd deck2 && rm -f *.dump intruder.txt && OMPI_ALLOW_RUN_AS_ROOT=1 "
               "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np 2 lmp -in in.quicksand.lmp -log log.lammps -screen none"),
            0)
      << output();
  ASSERT_EQ(sh(Q + " import-lammps deck2/particles.dump deck2/contacts.dump -o lammps2.h5"), 0) << output();
  const auto [f_2, v_2] = first_contact((dir / "lammps2.h5").string());
  std::printf("2 MPI processes: mean force %.6g N (%.3f %%), v(2 ms) %.6g m/s (%.3f %%)\n", f_2, 100 * (f_2 / f_q - 1),
              v_2, 100 * (v_2 / v_q - 1));
  EXPECT_NEAR(f_2, f_q, 0.02 * f_q);
  EXPECT_NEAR(v_2, v_q, 0.01 * v_q);
}

// The restitution LAMMPS actually achieves with the deck's contact law (issue 12 asks for it when
// the two codes are compared): the deck's own pair_coeff, timestep and floor lines, one head-on
// collision at a time with no gravity, for the bed-bed pair, the bed-intruder pair and a grain on
// the floor, at 0.1 and 1 m/s, with the deck's grain (the median of bed.data), intruder, densities
// and step, and quicksand's own collision of the same bodies at the same fixed step. Tsuji's
// polynomial is a fit, so the e it achieves is checked, not assumed: each code within 1 % of the
// scene's e (the tolerance of quicksand's Restitution* tests), and the two within 0.5 % of each
// other. Measured: LAMMPS -0.61 to -0.08 %, quicksand -0.32 to +0.20 %; LAMMPS lower by 0.14 to
// 0.37 % of e in all six.
TEST_F(LammpsCli, TheDecksContactLawAchievesTheScenesRestitutionInLammps) {
  const std::string Q = QS_BINARY;
  ASSERT_EQ(sh(Q + " export-scene tiny.toml -o deck"), 0) << output();
  std::ifstream deck(dir / "deck" / "in.quicksand.lmp");
  std::string line, law, floor;
  while (std::getline(deck, line)) {
    if (line.rfind("pair_style", 0) == 0 || line.rfind("pair_coeff", 0) == 0 || line.rfind("timestep", 0) == 0)
      law += line + "\n";
    if (line.rfind("fix floor", 0) == 0) floor = line + "\n";
  }
  ASSERT_NE(law.find("pair_coeff 1 2"), std::string::npos) << law;
  ASSERT_NE(floor.find("yplane 0.0"), std::string::npos) << "the deck's floor is the plane y = 0: " << floor;
  const double e = 0.5;  // tiny.toml's restitution (the default), the same for every material
  // the bodies as the deck has them (bed.data: id type diameter density x y z): a median bed grain
  // and the intruder, so each contact is resolved by as many of the deck's steps as in the scene
  std::array<double, 3> diameter{}, density{};  // m and kg/m^3 by atom type (1 bed, 2 intruder)
  {
    std::ifstream data(dir / "deck" / "bed.data");
    std::vector<double> grains;
    bool atoms = false;
    while (std::getline(data, line)) {
      if (line.rfind("Atoms", 0) == 0) atoms = true;
      std::istringstream f(line);
      long id = 0;
      int type = 0;
      double d = 0, rho = 0;
      if (!atoms || !(f >> id >> type >> d >> rho) || type < 1 || type > 2) continue;
      if (type == 1) grains.push_back(d);
      diameter[type] = d, density[type] = rho;
    }
    ASSERT_GT(grains.size(), 100u) << "bed.data's grains";
    std::nth_element(grains.begin(), grains.begin() + grains.size() / 2, grains.end());
    diameter[1] = grains[grains.size() / 2];
    ASSERT_GT(density[1] * density[2] * diameter[2], 0) << "bed.data holds a bed grain and the intruder";
    ASSERT_NEAR(density[2] / density[1], 100.0, 1e-9) << "tiny.toml's psi (the default)";
  }

  // type b = 0 is the floor; the pair closes at v along x (along y onto the floor), the gap 1 um
  auto measure = [&](int a, int b, double v) {
    const double r = diameter[a] / 2, rb = b == 0 ? 0.0 : diameter[b] / 2;
    std::ostringstream in;
    in.precision(17);
    in << "units si\ndimension 2\natom_style sphere\natom_modify map array\nboundary f f p\n"
          "comm_modify vel yes\nregion box block -0.05 0.05 -0.05 0.05 -0.5 0.5\ncreate_box 2 box\n";
    if (b == 0) {
      in << "create_atoms " << a << " single 0 " << r + 1e-6 << " 0\nset atom 1 diameter " << 2 * r << " density "
         << density[a] << "\nvelocity all set 0 " << -v << " 0\n";
    } else {
      in << "create_atoms " << a << " single " << -(r + 5e-7) << " 0.01 0\ncreate_atoms " << b << " single "
         << rb + 5e-7 << " 0.01 0\nset atom 1 diameter " << 2 * r << " density " << density[a]
         << "\nset atom 2 diameter " << 2 * rb << " density " << density[b]
         << "\nvelocity all set 0 0 0\nset atom 1 vx " << v / 2 << "\nset atom 2 vx " << -v / 2 << "\n";
    }
    in << law << (b == 0 ? floor : "") << "neighbor 0.001 bin\nfix integ all nve/sphere\nfix 2d all enforce2d\n";
    if (b == 0)
      in << "variable gap equal y[1]-" << r << "\nvariable dv equal vy[1]\n";
    else
      in << "variable gap equal x[2]-x[1]-" << r + rb << "\nvariable dv equal vx[2]-vx[1]\n";
    in << "variable n equal round(0.02/dt)\nrun ${n}\nprint \"RESULT $(v_gap:%.10g) $(v_dv:%.17g)\"\n";
    const std::string name = "pair" + std::to_string(a) + std::to_string(b) + "_" + std::to_string(v);
    std::ofstream(dir / (name + ".in")) << in.str();
    const int rc = sh("lmp -in " + name + ".in -log " + name + ".log -screen none");
    std::ifstream log(dir / (name + ".log"));
    std::string text;
    double gap = -1, dv = 0;
    while (std::getline(log, line)) {
      text += line + "\n";
      if (line.rfind("RESULT ", 0) == 0) std::istringstream(line.substr(7)) >> gap >> dv;
    }
    EXPECT_EQ(rc, 0) << name << ".in:\n" << in.str() << "its log:\n" << text;
    EXPECT_GT(gap, 0) << name << ": the bodies are apart again at the end";
    EXPECT_GT(dv, 0) << name << ": the bodies separate";
    return dv / v;
  };
  // quicksand's own collisions of the same bodies at the same fixed step (tiny.toml's materials)
  const double dt = std::stod(law.substr(law.find("timestep ") + 9));
  const Material bed{"bed", 3.37e8, 0.15, density[1], e, 0.5, 0.0},
      intr{"intruder", 210e9, 0.3, density[2], e, 0.5, 0.0}, wall{"wall", 3.37e8, 0.15, 1.0, e, 0.5, 0.0};
  auto quicksand = [&](int a, int b, double v) {
    const double r = diameter[a] / 2;
    WorldSpec<2> spec;
    if (b == 0) {
      spec.config = test::no_gravity();
      spec.materials = {bed, wall};
      ParticleSpec<2> p;
      p.x = {0.0, r + 1e-6};
      p.v = {0.0, -v};
      p.radius = r;
      spec.particles = {p};
      spec.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 1}};
    } else {
      spec = test::binary_collision(bed, b == 2 ? intr : bed, r, diameter[b] / 2, v, NormalLaw::hertz);
    }
    spec.config.dt = {TimeStepMode::fixed, dt};
    World<2, double> w(spec);
    return test::collide(w, b == 0, v).ratio;
  };
  for (double v : {0.1, 1.0})
    for (auto [a, b, what] :
         {std::tuple{1, 1, "bed-bed"}, std::tuple{1, 2, "bed-intruder"}, std::tuple{1, 0, "grain-floor"}}) {
      const double got = measure(a, b, v), own = quicksand(a, b, v);
      std::printf("[measured] %s e at %g m/s, dt %.4g s: LAMMPS %.5f (%+.3f %%), quicksand %.5f (%+.3f %%)\n", what, v,
                  dt, got, 100 * (got / e - 1), own, 100 * (own / e - 1));
      EXPECT_NEAR(got, e, 0.01 * e) << what << " at " << v << " m/s";
      EXPECT_NEAR(own, e, 0.01 * e) << what << " at " << v << " m/s";
      EXPECT_NEAR(got, own, 0.005 * e) << what << " at " << v << " m/s: the two codes' e";
    }
}

// examples/lammps-crosscheck.sh, the cross-check of issue 12, on two release positions of the tiny
// scene: it exports and runs each finished quicksand run in LAMMPS, writes one CSV line per case,
// skips a case it has (it resumes), and summarises the positions in crosscheck.md. Over these
// 10 ms the two codes agree within 0.4 % in Z_max (measured +0.32 and -0.15 %); 5 % holds it.
TEST_F(LammpsCli, TheCrosscheckScriptComparesBothCodesOverTheReleasePositions) {
  const std::string Q = QS_BINARY, script = std::string(QS_SOURCE_DIR) + "/examples/lammps-crosscheck.sh";
  ASSERT_EQ(sh(Q + " run tiny.toml -o qs0 -q"), 0) << output();
  ASSERT_EQ(sh(Q + " run tiny.toml -o qs1 -q --set intruder.offset=0.004"), 0) << output();
  ASSERT_EQ(sh("QS=" + Q + " sh " + script + " out qs0 qs1"), 0) << output();
  std::ifstream csv(dir / "out" / "crosscheck.csv");
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line.rfind("case,zeta,psi,offset_m,z_max_quicksand_m,z_max_lammps_m,dz_rel,", 0), 0) << line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 14u) << line;
    EXPECT_EQ(f[0], rows.empty() ? "qs0" : "qs1");
    EXPECT_DOUBLE_EQ(std::stod(f[3]), rows.empty() ? 0.0 : 0.004) << line;
    EXPECT_NEAR(std::stod(f[6]), std::stod(f[5]) / std::stod(f[4]) - 1, 1e-12) << "dz_rel: " << line;
    EXPECT_LT(std::abs(std::stod(f[6])), 0.05) << "Z_max, LAMMPS against quicksand: " << line;
    EXPECT_EQ(f[10], f[11]) << "the same regime: " << line;
    rows.push_back(f);
  }
  ASSERT_EQ(rows.size(), 2u);
  // the summary row, from the two CSV rows: means and sample sds (n - 1), the paired SE sd / sqrt(2)
  auto col = [&](int k, int c) { return std::stod(rows[k][c]); };
  const double q0 = 1e3 * col(0, 4), q1 = 1e3 * col(1, 4), l0 = 1e3 * col(0, 5), l1 = 1e3 * col(1, 5);
  const double d0 = col(0, 6), d1 = col(1, 6), sd = std::abs(d0 - d1) / std::sqrt(2.0);
  char want[512];
  std::snprintf(want, sizeof want,
                "| %g | %g | 2 | %.1f +- %.1f | %.1f +- %.1f | %+.1f %% | %+.1f %% +- %.1f %% | %.1f %% | 2 of 2 |",
                col(0, 1), col(0, 2), (q0 + q1) / 2, std::abs(q0 - q1) / std::sqrt(2.0), (l0 + l1) / 2,
                std::abs(l0 - l1) / std::sqrt(2.0), 100 * ((l0 + l1) / (q0 + q1) - 1), 100 * (d0 + d1) / 2,
                100 * sd / std::sqrt(2.0), 100 * sd);
  std::ifstream md(dir / "out" / "crosscheck.md");
  const std::string summary(std::istreambuf_iterator<char>(md), {});
  EXPECT_NE(summary.find(std::string("\n") + want + "\n"), std::string::npos) << summary << "\nwanted\n" << want;
  // a case of the same name from another folder cannot join this OUT (nothing runs)
  ASSERT_EQ(sh("mkdir -p other && cp -r qs0 other/"), 0);
  EXPECT_EQ(sh("QS=" + Q + " sh " + script + " out other/qs0"), 2) << output();
  EXPECT_NE(output().find("already holds a case named qs0 from "), std::string::npos) << output();
  ASSERT_EQ(sh("QS=" + Q + " sh " + script + " out qs0 qs1"), 0) << output();
  EXPECT_NE(output().find("qs0: done before\nqs1: done before"), std::string::npos) << output();
  // while another instance holds OUT, a second is refused before it touches anything
  EXPECT_EQ(sh("flock out/.lock env QS=" + Q + " sh " + script + " out qs0 qs1"), 2) << output();
  EXPECT_NE(output().find("out is in use by another lammps-crosscheck.sh"), std::string::npos) << output();
}

// A 3D scene (bed.dimension = 3) is LAMMPS' job: run and bed refuse it, export-scene writes the
// loose 3D lattice and a deck that sediments it, releases the intruder and runs; import-lammps
// brings it back as a projection on x-y. Physics check: the sedimented bed's solid fraction,
// from the particle centres in a slab away from the floor and the surface, lies between the
// lattice's (0.30, nothing settled) and random close packing of spheres (0.64, Scott & Kilgour
// 1969): measured 0.54 (the side walls, 8 d_p apart, loosen it below the bulk 0.58-0.60).
TEST_F(LammpsCli, A3DSceneIsSedimentedAndRunByLammpsAndComesBackAsAProjection) {
  const std::string Q = QS_BINARY;
  std::ofstream(dir / "s3.toml") << "name = \"tiny3d\"\n[bed]\ndimension = 3\ncount = 500\nwidth = 0.04\n"
                                    "depth = 0.04\n[bed.material]\nE = 3.37e7\n[intruder.material]\nE = 2.1e9\n"
                                    "[settle]\ndamping = 20.0\nspeed = 5e-3\nmax_time = 1.0\n"
                                    "[run]\nmax_time = 0.03\n[output]\nframe_interval = 0.01\n"
                                    "kinematics_interval = 0.001\n[render]\nenabled = false\n";
  // quicksand itself refuses it, up front, naming the way out; the depth key belongs to 3D only
  EXPECT_EQ(sh(Q + " run s3.toml -o x"), 2) << output();
  EXPECT_NE(output().find("export-scene s3.toml --format lammps"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_EQ(sh(Q + " bed s3.toml"), 2) << output();
  EXPECT_EQ(sh(Q + " export-scene tiny.toml -s bed.depth=0.04 -o d0"), 2) << output();
  EXPECT_NE(output().find("bed.depth"), std::string::npos) << output();
  EXPECT_EQ(sh(Q + " export-scene tiny.toml -s bed.dimension=3 -o d0"), 2) << output();
  EXPECT_NE(output().find("needs 'bed.depth'"), std::string::npos) << output();

  ASSERT_EQ(sh(Q + " export-scene s3.toml -o deck"), 0) << output();
  const double W = 0.04, D = 0.04;
  {  // the lattice: 500 spheres inside the 3D box, none overlapping
    std::ifstream in(dir / "deck" / "bed.data");
    std::string line;
    std::vector<std::array<double, 4>> p;  // x y z r
    bool atoms = false;
    while (std::getline(in, line)) {
      if (line.rfind("Atoms", 0) == 0) atoms = true;
      std::istringstream ls(line);
      double id, type, d, rho, x, y, z;
      if (atoms && (ls >> id >> type >> d >> rho >> x >> y >> z)) p.push_back({x, y, z, 0.5 * d});
    }
    ASSERT_EQ(p.size(), 500u);
    for (std::size_t i = 0; i < p.size(); ++i) {
      EXPECT_TRUE(p[i][0] >= p[i][3] && p[i][0] <= W - p[i][3] && p[i][2] >= p[i][3] && p[i][2] <= D - p[i][3]) << i;
      for (std::size_t j = 0; j < i; ++j) {
        const double dx = p[i][0] - p[j][0], dy = p[i][1] - p[j][1], dz = p[i][2] - p[j][2];
        EXPECT_GE(std::sqrt(dx * dx + dy * dy + dz * dz), p[i][3] + p[j][3]) << i << " " << j;
      }
    }
  }
  const bool mpi = std::system("command -v mpirun > /dev/null 2>&1") == 0;
  ASSERT_EQ(sh(std::string("cd deck && ") +
               (mpi ? "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np 2 " : "") +
               "lmp -in in.quicksand.lmp -log log.lammps -screen none"),
            0)
      << output();
  for (const char* f : {"settled.data", "release.txt", "intruder.txt", "particles.dump"})
    EXPECT_TRUE(fs::exists(dir / "deck" / f)) << f;
  ASSERT_EQ(sh(Q + " import-lammps deck/particles.dump deck/contacts.dump -o lammps3d.h5"), 0) << output();
  const H5mdReader rd((dir / "lammps3d.h5").string());
  EXPECT_EQ(rd.meta().n_particles, 501u);
  EXPECT_GE(rd.counts().frames, 3);
  const auto k = rd.samples();
  ASSERT_GE(k.size(), 20u);
  EXPECT_NEAR(k.front().depth, 0.0, 1e-9);  // released touching the surface, at rest
  EXPECT_LT(std::abs(k.front().velocity), 0.05);
  EXPECT_GT(k.back().depth, 0.0) << "the intruder sank";

  // the solid fraction of the sedimented bed at the release (frame 0 of the dump, with z)
  const auto frames = read_dump((dir / "deck" / "particles.dump").string());
  ASSERT_FALSE(frames.empty());
  const DumpBlock& f0 = frames.front();
  const auto col = [&](const char* c) { return dump_column(f0, c, "particles.dump"); };
  const std::size_t cr = col("radius"), cy = col("y"), cz = col("z"), ct = col("type"), cx = col("x");
  double top = 0;
  for (const auto& r : f0.rows)
    if (r[ct] == 1) top = std::max(top, r[cy] + r[cr]);
  const double lo = 0.01, hi = top - 0.01;  // 2 d_p from the floor and from the surface
  ASSERT_GT(hi - lo, 0.005) << "the bed is " << top << " m deep";
  double vol = 0;
  for (const auto& r : f0.rows) {
    EXPECT_TRUE(r[cz] > 0 && r[cz] < D && r[cx] > 0 && r[cx] < W) << "a particle outside the 3D box";
    if (r[ct] == 1 && r[cy] >= lo && r[cy] < hi) vol += 4.0 / 3.0 * M_PI * r[cr] * r[cr] * r[cr];
  }
  const double phi = vol / (W * D * (hi - lo));
  std::printf("3D bed: %.4g m deep, solid fraction %.3f between y = %.3g and %.3g m\n", top, phi, lo, hi);
  EXPECT_GT(phi, 0.45);
  EXPECT_LT(phi, 0.64);
}

}  // namespace
}  // namespace qs
