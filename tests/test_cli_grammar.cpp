// The command line's one grammar (issue 16): the same flag means the same in every command
// (-o/--output and --overwrite wherever files are written, -s/--set, --gl), CLI11's errors in
// the tool's format with exit 2, the help without arguments, "did you mean" for a command;
// `info` on a folder, with units, "none" and --json; `export --format csv`; `keys` grouped and
// marked; the bed cache and the bundled files independent of the working directory; the README's
// code blocks naming only commands and flags that exist.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/h5md.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

struct Cli : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("qs-grammar-" + std::to_string(getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  // `quicksand ARGS` (in `cwd` if given, with `env` before it); stdout and stderr into out
  int run(const std::string& args, const std::string& cwd = "", const std::string& env = "") {
    const std::string cmd = (cwd.empty() ? "" : "cd '" + cwd + "' && ") + env + (env.empty() ? "" : " ") +
                            std::string(QS_BINARY) + " " + args + " > '" + (dir / "out.txt").string() + "' 2>&1";
    const int st = std::system(cmd.c_str());
    std::ifstream in(dir / "out.txt");
    out = std::string(std::istreambuf_iterator<char>(in), {});
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string help(const std::string& command) {
    EXPECT_EQ(run(command + " --help"), 0) << command << ": " << out;
    return out;
  }
  bool has(const std::string& s) const { return out.find(s) != std::string::npos; }
  std::string out;

  // A small result file written by the real writer: 4 particles, 1 frame, 5 samples (the last at a
  // velocity of -1e-9 m/s), an arrested run's /result with v_terminal = 0 (not applicable).
  fs::path write_run(const fs::path& folder) {
    fs::create_directories(folder);
    RunMeta m;
    m.parameters = {{"name", "grammar"}, {"intruder.psi", "100"}, {"intruder.zeta", "2"}, {"bed.count", "3"}};
    m.text_parameters = {"name"};
    m.scene_text = "name = \"grammar\"\n";
    m.code_version = "test";
    m.box_width = 0.04;
    m.box_height = 0.02;
    m.material_names = {"bed", "intruder", "wall"};
    m.wall_names = {"floor", "left", "right"};
    m.intruder_id = 3;
    m.n_particles = 4;
    m.z_surface = 0.015;
    m.dt = 1e-6;
    const fs::path h5 = folder / "run.h5";
    {
      auto w = H5mdWriter::create(h5.string(), m);
      Frame f;
      for (std::uint32_t i = 0; i < 4; ++i) {
        f.id.push_back(i);
        f.material.push_back(i == 3 ? 1 : 0);
        f.radius.push_back(i == 3 ? 5e-3 : 2.5e-3);
        f.x.push_back(0.005 + 0.01 * i);
        f.y.push_back(i == 3 ? 0.02 : 0.0025);
        f.vx.push_back(0);
        f.vy.push_back(0);
        f.w.push_back(0);
      }
      f.wall_fx = {0, 0, 0};
      f.wall_fy = {0, 0, 0};
      w.write_frame(f);
      for (int s = 0; s < 5; ++s)
        w.write_sample(
            {10 * s, 1e-3 * s, 1e-4 * s + 1.0 / 3.0 * 1e-6, s == 4 ? -1e-9 : 0.1 / (s + 1), -9.81 + s, 0.02 * s, s});
      w.close();
    }
    H5mdWriter::write_result(h5.string(),
                             {{"outcome", "finished"},
                              {"regime", "arrested"},
                              {"reason", "it stopped"},
                              {"z_max", "0.09556"},
                              {"v_peak", "0.1"},
                              {"v_terminal", "0"},
                              {"arrested", "true"},
                              {"steps", "40"},
                              {"state_hash", "00000000000000ff"}},
                             {"regime", "reason", "state_hash"});
    return h5;
  }
};

// the commands that write files, and the flags each must accept
const std::vector<std::string> kWriters = {
    "run",     "render",       "export",        "plot",   "model", "fit", "compare-experiments",
    "figures", "export-scene", "import-lammps", "imgdiff"};

TEST_F(Cli, EveryCommandThatWritesFilesTakesOutputAndOverwrite) {
  for (const std::string& c : kWriters) {
    const std::string h = help(c);
    EXPECT_NE(h.find("-o,--output"), std::string::npos) << c << ":\n" << h;
    EXPECT_NE(h.find("--overwrite"), std::string::npos) << c << ":\n" << h;
  }
  // a sweep folder is never replaced (--resume continues it), but it is still -o/--output
  EXPECT_NE(help("sweep").find("-o,--output"), std::string::npos) << out;
}

TEST_F(Cli, SetIsDashSEverywhereAndGlIsOneChoice) {
  for (const std::string c : {"run", "bed", "keys", "export-scene", "model", "fit"})
    EXPECT_NE(help(c).find("-s,--set KEY=VALUE"), std::string::npos) << c << ":\n" << out;
  for (const std::string c : {"run", "render", "plot", "model", "fit", "compare-experiments", "figures"}) {
    EXPECT_NE(help(c).find("--gl TEXT:{osmesa,egl}"), std::string::npos) << c << ":\n" << out;
    EXPECT_EQ(run(c + " --gl vulkan"), 2) << c << ": " << out;
    EXPECT_TRUE(has("quicksand: error: --gl: vulkan not in {osmesa,egl}")) << c << ": " << out;
  }
  // -s is --set: the keys listing marks the key as set
  ASSERT_EQ(run("keys -s run.threads=1 --set run.max_time=0.5"), 0) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  \* threads += 1( |\n))"))) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  \* max_time += 0.5( |\n))"))) << out;
  // run has render's --color-by and --camera, as the scene keys
  const std::string h = help("run");
  EXPECT_NE(h.find("--color-by"), std::string::npos) << h;
  EXPECT_NE(h.find("--camera"), std::string::npos) << h;
  // the bench's bed density has the scene key's name
  EXPECT_NE(help("bench").find("--bed.material.rho"), std::string::npos) << out;
}

TEST_F(Cli, NoHelpShowsABooleanDefaultInBraces) {
  ASSERT_EQ(run("--help"), 0);
  std::vector<std::string> commands;
  std::istringstream in(out);
  std::string line;
  bool sub = false;
  while (std::getline(in, line)) {
    if (line.rfind("Subcommands:", 0) == 0)
      sub = true;
    else if (sub && line.size() > 2 && line[0] == ' ' && line[2] != ' ')
      commands.push_back(line.substr(2, line.find(' ', 2) - 2));
  }
  ASSERT_GE(commands.size(), 15u) << out;
  for (const std::string& c : commands) {
    const std::string h = help(c);
    EXPECT_EQ(h.find("{false}"), std::string::npos) << c << ":\n" << h;
    EXPECT_EQ(h.find("{true}"), std::string::npos) << c << ":\n" << h;
  }
}

TEST_F(Cli, ExitCodesAndMessagesOfBadCommandLines) {
  EXPECT_EQ(run(""), 0) << out;  // no arguments: the help
  EXPECT_TRUE(has("Subcommands:")) << out;
  EXPECT_TRUE(has("run")) << out;
  EXPECT_EQ(run("runn"), 2) << out;
  EXPECT_TRUE(has("quicksand: error: unknown command 'runn'; did you mean 'run'?")) << out;
  EXPECT_EQ(run("exprt x.h5"), 2) << out;
  EXPECT_TRUE(has("did you mean 'export'?")) << out;
  EXPECT_EQ(run("zzzzzzzz"), 2) << out;
  EXPECT_TRUE(has("unknown command 'zzzzzzzz' (`quicksand --help` lists the commands)")) << out;
  EXPECT_EQ(run("run --set"), 2) << out;
  EXPECT_TRUE(has("quicksand: error: --set: 1 required KEY=VALUE missing (see `quicksand run --help`)")) << out;
  EXPECT_EQ(run("run --no-such-flag"), 2) << out;
  EXPECT_TRUE(has("quicksand: error: ")) << out;
  EXPECT_EQ(run("keys " + (dir / "x.toml").string()), 2) << out;
  EXPECT_TRUE(has("quicksand: error: ")) << out;
  EXPECT_TRUE(has("x.toml")) << out;
  EXPECT_EQ(run("info"), 2) << out;  // a required argument missing
  EXPECT_TRUE(has("quicksand: error: file is required (see `quicksand info --help`)")) << out;
  EXPECT_EQ(run("--version"), 0) << out;
  EXPECT_EQ(run("run --help"), 0) << out;
}

TEST_F(Cli, ImgdiffWritesWithOutputAndReplacesOnlyWithOverwrite) {
  const std::string golden = std::string(QS_SOURCE_DIR) + "/tests/golden/frame_small.png";
  const fs::path d = dir / "diff.png";
  ASSERT_EQ(run("imgdiff " + golden + " " + golden + " -o " + d.string()), 0) << out;
  ASSERT_TRUE(fs::exists(d));
  EXPECT_EQ(run("imgdiff " + golden + " " + golden + " --output " + d.string()), 2) << out;  // exists
  EXPECT_EQ(run("imgdiff " + golden + " " + golden + " -o " + d.string() + " --overwrite"), 0) << out;
  EXPECT_EQ(run("imgdiff " + golden + " " + golden + " --out " + (dir / "old.png").string()), 0) << out;
  EXPECT_TRUE(fs::exists(dir / "old.png")) << "the deprecated --out still works";
}

TEST_F(Cli, ExportAndPlotReplaceOnlyWithOverwriteAndKeepTheOldFileOnFailure) {
  const fs::path h5 = write_run(dir / "a");
  const fs::path csv = dir / "k.csv";
  ASSERT_EQ(run("export " + h5.string() + " --format csv -o " + (dir / "k").string()), 0) << out;
  std::ifstream in(csv);
  const std::string first(std::istreambuf_iterator<char>(in), {});
  EXPECT_EQ(run("export " + h5.string() + " --format csv -o " + (dir / "k").string()), 2) << out;
  EXPECT_TRUE(has("exists")) << out;
  EXPECT_EQ(run("export " + h5.string() + " --format csv --overwrite -o " + (dir / "k").string()), 0) << out;
  EXPECT_FALSE(fs::exists(dir / "k.csv.replaced~"));
  // a failing export with --overwrite leaves the old file in place
  std::ofstream(dir / "bad.h5") << "not HDF5";
  EXPECT_NE(run("export " + (dir / "bad.h5").string() + " --format csv --overwrite -o " + (dir / "k").string()), 0);
  std::ifstream again(csv);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(again), {}), first);
  if (!QS_WITH_GL) return;
  const fs::path png = dir / "p.png";
  ASSERT_EQ(run("plot " + h5.string() + " -o " + png.string()), 0) << out;
  EXPECT_EQ(run("plot " + h5.string() + " -o " + png.string()), 2) << out;
  EXPECT_EQ(run("plot " + h5.string() + " -o " + png.string() + " --overwrite"), 0) << out;
  EXPECT_TRUE(fs::exists(png));
}

TEST_F(Cli, InfoTakesAFolderPrintsUnitsNoneAndJson) {
  const fs::path h5 = write_run(dir / "a");
  ASSERT_EQ(run("info " + (dir / "a").string() + "/"), 0) << out;
  EXPECT_TRUE(has("4 particles")) << out;
  EXPECT_TRUE(has("1 frame (t = ")) << out;
  EXPECT_FALSE(has("1 frames")) << out;
  EXPECT_TRUE(has("5 kinematics samples")) << out;
  EXPECT_TRUE(has("result z_max = 0.09556 m\n")) << out;
  EXPECT_TRUE(has("result v_peak = 0.1 m/s\n")) << out;
  EXPECT_TRUE(has("result v_terminal = none\n")) << out;  // arrested: no terminal velocity
  EXPECT_TRUE(has("result regime = arrested\n")) << out;
  EXPECT_TRUE(has("v 0.0000 m/s")) << out;
  EXPECT_FALSE(has("-0.0000")) << out;
  // a folder without a run file
  fs::create_directories(dir / "empty");
  EXPECT_EQ(run("info " + (dir / "empty").string()), 2) << out;
  EXPECT_TRUE(has("no run.h5 in this folder")) << out;
  // --json, parsed by Python's json
  ASSERT_EQ(run("info --json " + h5.string()), 0) << out;
  std::ofstream(dir / "info.json") << out;
  const std::string py =
      "import json, sys\n"
      "d = json.load(open(sys.argv[1]))\n"
      "assert d['particles'] == 4 and d['frames'] == 1 and d['samples'] == 5, d\n"
      "assert d['result']['v_terminal'] is None, d['result']\n"
      "assert d['result']['z_max'] == 0.09556 and d['result']['arrested'] is True, d['result']\n"
      "assert d['result']['regime'] == 'arrested' and d['result']['state_hash'] == '00000000000000ff'\n"
      "assert d['parameters']['name'] == 'grammar' and d['parameters']['intruder.psi'] == 100\n"
      "assert abs(d['kinematics']['max_depth_m'] - 4e-4 - 1e-6 / 3) < 1e-15, d['kinematics']\n"
      "assert d['dt_s'] == 1e-6 and d['box_width_m'] == 0.04\n"
      "print('json ok')\n";
  std::ofstream(dir / "check.py") << py;
  const std::string cmd = "/usr/bin/python3 " + (dir / "check.py").string() + " " + (dir / "info.json").string() +
                          " > " + (dir / "py.txt").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream pin(dir / "py.txt");
  const std::string pout(std::istreambuf_iterator<char>(pin), {});
  EXPECT_EQ(rc, 0) << pout << "\n" << out;
  EXPECT_NE(pout.find("json ok"), std::string::npos) << pout;
}

TEST_F(Cli, ExportCsvHoldsTheKinematicsWithUnitsAtFullPrecision) {
  const fs::path h5 = write_run(dir / "a");
  ASSERT_EQ(run("export " + (dir / "a").string() + " --format csv"), 0) << out;  // default prefix: a/run
  std::ifstream in(dir / "a" / "run.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "step,t (s),depth (m),velocity (m/s),acceleration (m/s^2),resistance (N),contacts");
  const auto samples = H5mdReader(h5.string()).samples();
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(n, samples.size());
    std::stringstream ss(line);
    std::string f[7];
    for (auto& x : f) std::getline(ss, x, ',');
    EXPECT_EQ(std::stoll(f[0]), samples[n].step);
    EXPECT_EQ(std::strtod(f[1].c_str(), nullptr), samples[n].time);  // every bit
    EXPECT_EQ(std::strtod(f[2].c_str(), nullptr), samples[n].depth);
    EXPECT_EQ(std::strtod(f[3].c_str(), nullptr), samples[n].velocity);
    EXPECT_EQ(std::strtod(f[4].c_str(), nullptr), samples[n].acceleration);
    EXPECT_EQ(std::strtod(f[5].c_str(), nullptr), samples[n].force);
    EXPECT_EQ(std::stoi(f[6]), samples[n].contacts);
    ++n;
  }
  EXPECT_EQ(n, 5u);
  EXPECT_EQ(run("export " + h5.string() + " --format xyz"), 2) << out;
  EXPECT_TRUE(has("allowed: lammps-dump, lammps-data, mdanalysis, csv")) << out;
}

TEST_F(Cli, KeysAreGroupedWrappedAndMarkWhatTheSceneSet) {
  const fs::path scene = dir / "my-scene.toml";
  std::ofstream(scene) << "[bed]\ncount = 3000\n[intruder]\npsi = 50\n";
  ASSERT_EQ(run("keys " + scene.string(), "", "COLUMNS=72"), 0) << out;
  EXPECT_TRUE(has("\n[bed]\n")) << out;
  EXPECT_TRUE(has("\n[bed.material]\n")) << out;
  EXPECT_TRUE(has("\n[render]\n")) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  \* count += 3000( |\n))"))) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  \* psi += 50( |\n))"))) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n    width += 0.72( |\n))"))) << out;  // a default: no mark
  // the name is the file's; intruder.diameter and time.dt are unset, not an out-of-range 0
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n    name += my-scene( |\n))"))) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n    diameter += unset( |\n))"))) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n    dt += unset( |\n))"))) << out;
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {  // a value or the scene path is never broken
    if (line.find(" = ") == std::string::npos && line.find(scene.string()) == std::string::npos) {
      EXPECT_LE(line.size(), 72u) << line;
    }
  }
}

// A scene that sets no settle.cache: the per-user cache ($XDG_CACHE_HOME, else ~/.cache), the same
// from any working directory; a relative settle.cache in a scene file: against the file's folder.
// The second `bed` from another folder loads the bed the first one sedimented.
TEST_F(Cli, TheBedCacheIsTheSameFromTwoWorkingDirectories) {
  fs::create_directories(dir / "cwd1");
  fs::create_directories(dir / "cwd2");
  const std::string tiny =
      "[bed]\ncount = 50\nwidth = 0.04\n[bed.material]\nE = 3.37e7\n[wall.material]\nE = 3.37e7\n"
      "[settle]\nspeed = 5e-3\nmax_time = 0.5\n";
  // 1. default: XDG_CACHE_HOME
  std::ofstream(dir / "a.toml") << tiny;
  const std::string xdg = "XDG_CACHE_HOME='" + (dir / "xdg").string() + "'";
  ASSERT_EQ(run("bed " + (dir / "a.toml").string(), (dir / "cwd1").string(), xdg), 0) << out;
  EXPECT_TRUE(has("sedimenting")) << out;
  EXPECT_TRUE(has((dir / "xdg" / "quicksand" / "beds").string())) << out;
  ASSERT_EQ(run("bed ../a.toml", (dir / "cwd2").string(), xdg), 0) << out;
  EXPECT_TRUE(has("loaded from " + (dir / "xdg" / "quicksand" / "beds").string())) << out;
  EXPECT_FALSE(has("sedimenting")) << out;
  // 2. default without XDG_CACHE_HOME: HOME/.cache/quicksand/beds
  const std::string home = "env -u XDG_CACHE_HOME HOME='" + (dir / "home").string() + "'";
  ASSERT_EQ(run("bed " + (dir / "a.toml").string(), (dir / "cwd1").string(), home), 0) << out;
  EXPECT_TRUE(has((dir / "home" / ".cache" / "quicksand" / "beds").string())) << out;
  ASSERT_EQ(run("bed " + (dir / "a.toml").string(), (dir / "cwd2").string(), home), 0) << out;
  EXPECT_TRUE(has("loaded from " + (dir / "home" / ".cache" / "quicksand" / "beds").string())) << out;
  // 3. a relative settle.cache in the scene file: the file's folder
  fs::create_directories(dir / "scenes");
  std::ofstream(dir / "scenes" / "b.toml") << tiny << "cache = \"beds-here\"\n";
  ASSERT_EQ(run("bed " + (dir / "scenes" / "b.toml").string(), (dir / "cwd1").string(), xdg), 0) << out;
  ASSERT_EQ(run("bed ../scenes/b.toml", (dir / "cwd2").string(), xdg), 0) << out;
  EXPECT_TRUE(has("loaded from " + (dir / "scenes" / "beds-here").string())) << out;
  EXPECT_FALSE(fs::exists(dir / "cwd1" / "beds-here"));
  EXPECT_FALSE(fs::exists(dir / "cwd2" / "beds-here"));
}

// bench and compare-experiments find the bundled bed and data sets from any folder; an installed
// quicksand (cmake --install) reads them from <prefix>/share/quicksand.
TEST_F(Cli, BundledFilesAreFoundFromAnyFolderAndFromTheInstallation) {
  ASSERT_EQ(run("bench --steps 2 --repeat 1 --threads 1", dir.string()), 0) << out;
  EXPECT_TRUE(has("8001 particles")) << out;
  ASSERT_EQ(run("compare-experiments --no-plot", dir.string()), 0) << out;
  EXPECT_TRUE(has("Katsuragi")) << out;
  EXPECT_TRUE(has("Lohse")) << out;
  // install into a prefix; drop one shipped data set there: the installed binary no longer shows it
  const fs::path prefix = dir / "prefix";
  const std::string inst = "cmake --install '" + std::string(QS_BUILD_DIR) + "' --prefix '" + prefix.string() +
                           "' > '" + (dir / "install.txt").string() + "' 2>&1";
  ASSERT_EQ(std::system(inst.c_str()), 0) << "cmake --install failed";
  ASSERT_TRUE(fs::exists(prefix / "bin" / "quicksand"));
  ASSERT_TRUE(fs::exists(prefix / "share" / "quicksand" / "examples" / "beds" / "bed8k_settled.data"));
  int removed = 0;
  for (const auto& e : fs::directory_iterator(prefix / "share" / "quicksand" / "assets" / "experiments"))
    if (e.path().filename().string().find("lohse") != std::string::npos) removed += fs::remove(e.path()) ? 1 : 0;
  ASSERT_EQ(removed, 1);
  const std::string cmd = "cd '" + dir.string() + "' && '" + (prefix / "bin" / "quicksand").string() +
                          "' compare-experiments --no-plot > '" + (dir / "out.txt").string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(dir / "out.txt");
  out = std::string(std::istreambuf_iterator<char>(in), {});
  EXPECT_TRUE(has("Katsuragi")) << out;
  EXPECT_FALSE(has("Lohse")) << out;
}

// Every `quicksand CMD --flag` in the README's code blocks names a command and flags that exist.
TEST_F(Cli, ReadmeCodeBlocksNameOnlyCommandsAndFlagsThatExist) {
  std::ifstream in(std::string(QS_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in) << "README.md";
  std::string line;
  bool code = false;
  std::size_t checked = 0;
  std::map<std::string, std::string> helps;
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0) {
      code = !code;
      continue;
    }
    if (!code) continue;
    if (line.rfind("$ ", 0) == 0) line = line.substr(2);
    if (const auto hash = line.find(" #"); hash != std::string::npos) line.resize(hash);
    // each command of the line (split at && | ;)
    for (const std::string& part : {line}) {
      std::string rest = part;
      std::size_t at;
      while ((at = rest.find("quicksand ")) != std::string::npos) {
        const bool binary = at == 0 || rest[at - 1] == '/' || rest[at - 1] == ' ';
        rest = rest.substr(at + 10);
        if (!binary) continue;
        std::istringstream words(rest.substr(0, rest.find_first_of("|;&")));
        std::string cmd, w;
        words >> cmd;
        if (cmd.empty() || cmd[0] == '-') continue;
        if (!helps.count(cmd)) {
          EXPECT_EQ(run(cmd + " --help"), 0) << "README names `quicksand " << cmd << "`: " << out;
          helps[cmd] = out;
        }
        while (words >> w) {
          if (w.size() < 2 || w[0] != '-') continue;
          w = w.substr(0, w.find('='));
          const std::regex flag("(^|[ ,])" + std::regex_replace(w, std::regex(R"([.])"), R"(\.)") + "([ ,=\n]|$)");
          EXPECT_TRUE(std::regex_search(helps[cmd], flag))
              << "README: `quicksand " << cmd << " " << w << "` is not in `quicksand " << cmd << " --help`";
          ++checked;
        }
      }
    }
  }
  EXPECT_GE(checked, 10u) << "the README's code blocks name few flags: is the parser broken?";
}

}  // namespace
}  // namespace qs
