// The model's commands end to end: `quicksand model` (table, sweep CSV and plot, refused input,
// no silent overwrite), `compare-experiments` on the shipped data, and `fit` on a short run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "sim/core.h"
#include "sim/model/penetration.h"

namespace fs = std::filesystem;

namespace {

#if defined(QS_WITH_GL) && !QS_WITH_GL
constexpr bool kGl = false;
#else
constexpr bool kGl = true;
#endif

struct ModelCli : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("qs-model-" + std::to_string(getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  int run(const std::string& args) {
    const std::string cmd = "cd " + dir.string() + " && " + std::string(QS_BINARY) + " " + args + " > " +
                            (dir / "stdout.txt").string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() {
    std::ifstream f(dir / "stdout.txt");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  /// The number after `label` on its line of the output.
  double value_after(const std::string& label) {
    const std::string out = output();
    const auto at = out.find(label);
    EXPECT_NE(at, std::string::npos) << label << " in:\n" << out;
    if (at == std::string::npos) return 0;
    return std::stod(out.substr(at + label.size()));
  }
};

TEST_F(ModelCli, TableMatchesTheLibrary) {
  ASSERT_EQ(run("model"), 0) << output();
  const qs::model::Params p;
  EXPECT_NEAR(value_after("Z_max, Eq. 8 (m)"), qs::model::z_max_eq8(p).z_max, 1e-5 * qs::model::z_max_eq8(p).z_max);
  EXPECT_NEAR(value_after("Z_max, Eq. 10 (m)"), qs::model::z_max_eq10(p), 1e-5 * qs::model::z_max_eq10(p));
  EXPECT_NEAR(value_after("psi_c "), qs::model::psi_c(p), 1e-5 * qs::model::psi_c(p));
  EXPECT_NE(output().find("regime (floor at H)        arrested"), std::string::npos) << output();

  // beyond psi_c with drag: no arrest, a terminal velocity
  ASSERT_EQ(run("model --set zeta=3.5 --set psi=300 --set k=0.05"), 0) << output();
  EXPECT_NE(output().find("none: psi >= psi_c, no arrest"), std::string::npos) << output();
  qs::model::Params q;
  q.d_i = 3.5 * 0.005;
  q.rho_p = q.rho_i / 300;
  q.k = 0.05;
  EXPECT_NEAR(value_after("v_t (m/s)"), *qs::model::terminal_velocity(q), 1e-5 * *qs::model::terminal_velocity(q));
  // the slab area: slab grain layers of bed.diameter, A = d_i (slab d_p)
  ASSERT_EQ(run("model --set zeta=3.5 --set psi=30 --set slab=1 --set C_D=12"), 0) << output();
  qs::model::Params r;
  r.d_i = 3.5 * 0.005;
  r.rho_p = r.rho_i / 30;
  r.slab = 0.005;
  r.C_D = 12;
  EXPECT_NEAR(value_after("Z_max, Eq. 8 (m)"), qs::model::z_max_eq8(r).z_max, 1e-5 * qs::model::z_max_eq8(r).z_max);
  EXPECT_NEAR(value_after("psi_c "), qs::model::psi_c(r), 1e-5 * qs::model::psi_c(r));
}

TEST_F(ModelCli, KeysAreTheScenesNamesWithTheOldOnesAsAliases) {
  // issue 16: one name per quantity; the model's short names still work and mean the same
  ASSERT_EQ(run("model --set intruder.zeta=3.5 --set intruder.psi=300 --set k=0.05 --set bed.width=0.7"), 0)
      << output();
  const std::string scene_names = output();
  ASSERT_EQ(run("model --set zeta=3.5 --set psi=300 --set k=0.05 --set D=0.7"), 0) << output();
  EXPECT_EQ(output(), scene_names);
  EXPECT_EQ(run("model --set intruder.psi=100 --set rho_p=49"), 2);
  EXPECT_NE(output().find("intruder.psi and bed.material.rho"), std::string::npos) << output();
  EXPECT_EQ(run("model --help"), 0);
  EXPECT_NE(output().find("intruder.diameter: intruder diameter d_i, m (also d_i)"), std::string::npos) << output();
}

TEST_F(ModelCli, BadInputIsRefusedByName) {
  EXPECT_EQ(run("model --set eps=1.5"), 2);
  EXPECT_NE(output().find("eps = 1.5 is out of range"), std::string::npos) << output();
  EXPECT_EQ(run("model --set rho_p=-3"), 2);
  EXPECT_NE(output().find("rho_p"), std::string::npos) << output();
  EXPECT_EQ(run("model --set D=0"), 2);
  EXPECT_NE(output().find("D = 0 is out of range"), std::string::npos) << output();
  EXPECT_EQ(run("model --set foo=1"), 2);
  EXPECT_NE(output().find("unknown key 'foo'"), std::string::npos) << output();
  EXPECT_EQ(run("model --set psi=abc"), 2);
  EXPECT_NE(output().find("'abc' is not a finite number"), std::string::npos) << output();
  EXPECT_EQ(run("model --set zeta=2 --set d_i=0.01"), 2);
  EXPECT_NE(output().find("zeta or d_i, not both"), std::string::npos) << output();
  EXPECT_EQ(run("model --sweep psi=10:1"), 2);
  EXPECT_EQ(run("model --sweep psi=1:350:1"), 2);
  EXPECT_NE(output().find("n = 1 is out of range"), std::string::npos) << output();
}

TEST_F(ModelCli, SweepWritesCsvAndPlotAndNeverOverwrites) {
  ASSERT_EQ(run("model --sweep psi=1:350:50 --set zeta=3.5 -o s" + std::string(kGl ? "" : " --no-plot")), 0)
      << output();
  std::ifstream f(dir / "s.csv");
  std::string line;
  std::getline(f, line);
  // the swept key by its scene name, every column named once (it began "psi,psi,": issue 16)
  EXPECT_EQ(line.rfind("intruder.psi,psi,psi_c,z_max_eq8_m,z_max_eq10_m", 0), 0u) << line;
  {
    std::set<std::string> names;
    std::istringstream cols(line);
    for (std::string c; std::getline(cols, c, ',');) EXPECT_TRUE(names.insert(c).second) << "column twice: " << c;
  }
  int rows = 0, arrested = 0;
  double last_psi = 0, last_z = 0, psi_c = 0;
  while (std::getline(f, line)) {
    ++rows;
    std::stringstream ss(line);
    std::string psi, psi2, pc, z8;
    std::getline(ss, psi, ',');
    std::getline(ss, psi2, ',');
    std::getline(ss, pc, ',');
    std::getline(ss, z8, ',');
    EXPECT_GT(std::stod(psi), last_psi);
    last_psi = std::stod(psi);
    psi_c = std::stod(pc);
    if (!z8.empty()) {
      ++arrested;
      EXPECT_LT(std::stod(psi), psi_c);
      EXPECT_GT(std::stod(z8), last_z);  // grows with psi
      last_z = std::stod(z8);
    } else {
      EXPECT_GE(std::stod(psi), psi_c);
    }
  }
  EXPECT_EQ(rows, 50);
  EXPECT_GT(arrested, 10);
  EXPECT_LT(arrested, 50);  // zeta = 3.5: psi_c = 202 with the defaults, inside the sweep
  if (kGl) {
    EXPECT_GT(fs::file_size(dir / "s.png"), 1000u);
  }
  // a second sweep is refused, and the first CSV is left as it was
  const auto size = fs::file_size(dir / "s.csv");
  EXPECT_EQ(run("model --sweep psi=1:100:5 -o s --no-plot"), 2);
  EXPECT_NE(output().find("exists; refusing to overwrite"), std::string::npos) << output();
  EXPECT_EQ(fs::file_size(dir / "s.csv"), size);
  EXPECT_EQ(run("model --sweep psi=1:100:5 -o s --no-plot --overwrite"), 0) << output();
}

TEST_F(ModelCli, CompareExperimentsGivesEachSetsCD) {
  if (!kGl) {  // pictures are refused before anything is computed; the numbers alone work
    EXPECT_EQ(run("compare-experiments -o e.png"), 2);
    EXPECT_NE(output().find("--no-plot"), std::string::npos) << output();
  }
  ASSERT_EQ(run(std::string("compare-experiments -o e.png") + (kGl ? "" : " --no-plot")), 0) << output();
  // Lohse 2004: C_D = k / (pi d_i^2 rho_b g) = 13.3 / (pi 0.04^2 897 9.81)
  const double cd_lohse = 13.3 / (3.141592653589793 * 0.04 * 0.04 * 897 * 9.81);
  EXPECT_NEAR(value_after("k = 13.3 N/m -> C_D = k / (pi d_i^2 rho_b g) = "), cd_lohse, 1e-3 * cd_lohse);
  const double cd_kd = 71.97 / (3.141592653589793 * 0.0254 * 0.0254 * 1520 * 9.81);
  EXPECT_NEAR(value_after("k = 71.97 N/m -> C_D = k / (pi d_i^2 rho_b g) = "), cd_kd, 1e-3 * cd_kd);
  if (!kGl) return;
  EXPECT_GT(fs::file_size(dir / "e.png"), 1000u);
  EXPECT_EQ(run("compare-experiments -o e.png"), 2);  // no silent overwrite
}

TEST_F(ModelCli, FitsARun) {
  // a 150-particle bed, soft (a larger step), a heavy intruder: arrests within 0.3 s
  std::ofstream(dir / "tiny.toml") << "name = \"tiny\"\n"
                                      "[bed]\ncount = 150\nwidth = 0.04\n"
                                      "[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
                                      "[intruder]\npsi = 20.0\n"
                                      "[settle]\nspeed = 1e-3\nmax_time = 1.0\ndensity = 245.0\n"
                                      "[run]\nmax_time = 0.3\n"
                                      "[output]\nframe_interval = 0.05\nkinematics_interval = 5e-4\n"
                                      "[render]\nenabled = false\n";
  ASSERT_EQ(run("run tiny.toml -q"), 0) << output();
  if (!kGl) {
    EXPECT_EQ(run("fit out/tiny/run.h5 -o fit.png"), 2);
  }
  ASSERT_EQ(run(std::string("fit out/tiny/run.h5 -o fit.png") + (kGl ? "" : " --no-plot")), 0) << output();
  const std::string out = output();
  EXPECT_NE(out.find("fit 2, whole depth-time curves"), std::string::npos) << out;
  const double cd = value_after("absolute residuals): C_D = ");
  EXPECT_GT(cd, 0.01) << out;
  EXPECT_LT(cd, 100.0) << out;
  if (kGl) {
    EXPECT_GT(fs::file_size(dir / "fit.png"), 1000u);
  }
  EXPECT_EQ(run("fit out/tiny/run.h5 --set C_D=2 -o fit2.png --no-plot"), 2);  // C_D is what is fitted
  EXPECT_NE(output().find("only eps, mu_w, K, g and slab can be set"), std::string::npos) << output();
  // the slab area (one grain layer, A = d_i d_p): the same curves give C = pi zeta C_D (zeta = 2)
  ASSERT_EQ(run("fit out/tiny/run.h5 --set slab=1 --no-plot"), 0) << output();
  EXPECT_NEAR(value_after("absolute residuals): C_D = ") / (3.141592653589793 * 2 * cd), 1.0, 1e-3) << output();
  EXPECT_EQ(run("fit out/tiny/run.h5 --set slab=-1 --no-plot"), 2);
  EXPECT_NE(output().find("slab"), std::string::npos) << output();
}

}  // namespace
