// Sweeps: expansion and refusal of sweep files, the --refine bisection on a synthetic regime
// function, and `quicksand sweep` end to end on the tiny bed: skip finished, resume interrupted
// (equal to an uninterrupted sweep), a failing case that does not stop the others, one sweep per
// folder.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>
#include <vector>

#include "app/sweep.h"
#include "app/sweep_folder.h"
#include "sim/core.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- sweep files ----

TEST(SweepSpec, ExpandsTheProductInFileOrderWithRanges) {
  const SweepSpec s = parse_sweep(
      "[vary]\n"
      "intruder.psi = [10, 100]\n"
      "intruder.zeta = { from = 2, to = 3, n = 3 }\n"
      "bed.seed = { from = 1, to = 2, step = 1 }\n"
      "[set]\nrun.max_time = 0.5\n",
      "s.toml");
  ASSERT_EQ(s.axes.size(), 3u);
  EXPECT_EQ(s.axes[1].values, (std::vector<std::string>{"2", "2.5", "3"}));
  EXPECT_EQ(s.axes[2].values, (std::vector<std::string>{"1", "2"}));
  ASSERT_EQ(s.sets.size(), 1u);
  EXPECT_EQ(s.sets[0], (std::pair<std::string, std::string>{"run.max_time", "0.5"}));
  const auto cases = expand_sweep(s);
  ASSERT_EQ(cases.size(), 12u);  // 2 x 3 x 2
  EXPECT_EQ(cases[0].name, "psi=10_zeta=2_seed=1");
  EXPECT_EQ(cases[1].name, "psi=10_zeta=2_seed=2");  // the last key varies fastest
  EXPECT_EQ(cases[2].name, "psi=10_zeta=2.5_seed=1");
  EXPECT_EQ(cases[11].name, "psi=100_zeta=3_seed=2");
}

// [[skip]] leaves out the corners of the product a sweep knows it need not run (the 8k map's
// crushed corner, run at another preset in its own sweep): a case is left out when every key of
// an entry takes one of the entry's values; the others keep their order and names.
TEST(SweepSpec, SkipEntriesLeaveOutTheCasesTheyMatchAndNothingElse) {
  const SweepSpec s = parse_sweep(
      "[vary]\n"
      "intruder.psi = [10, 200, 350]\n"
      "intruder.zeta = [2, 2.5, 5]\n"
      "[[skip]]\n"
      "intruder.psi = 350\n"
      "intruder.zeta = [2.5, 5]\n"
      "[[skip]]\n"
      "[skip.intruder]\n"  // nested form of the same kind of key
      "psi = [200]\n"
      "zeta = 5\n",
      "s.toml");
  ASSERT_EQ(s.skips.size(), 2u);
  std::size_t skipped = 99;
  const auto cases = expand_sweep(s, &skipped);
  EXPECT_EQ(skipped, 3u);
  std::vector<std::string> names;
  for (const auto& c : cases) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"psi=10_zeta=2", "psi=10_zeta=2.5", "psi=10_zeta=5", "psi=200_zeta=2",
                                             "psi=200_zeta=2.5", "psi=350_zeta=2"}));
  std::size_t none = 99;
  EXPECT_EQ(expand_sweep(parse_sweep("[vary]\nintruder.psi = [10, 200]\n", "s.toml"), &none).size(), 2u);
  EXPECT_EQ(none, 0u);
}

TEST(SweepSpec, LogRangesEndExactlyAndNestedTablesAreKeys) {
  const SweepSpec s = parse_sweep("[vary.intruder]\npsi = { from = 1, to = 350, n = 5, scale = \"log\" }\n", "s.toml");
  ASSERT_EQ(s.axes.size(), 1u);
  EXPECT_EQ(s.axes[0].key, "intruder.psi");
  ASSERT_EQ(s.axes[0].values.size(), 5u);
  EXPECT_EQ(s.axes[0].values.front(), "1");
  EXPECT_EQ(s.axes[0].values.back(), "350");
  // 350^(1/4) = 4.3253..., the geometric progression
  EXPECT_NEAR(std::stod(s.axes[0].values[1]), std::pow(350.0, 0.25), 1e-12);
}

TEST(SweepSpec, CaseNamesUseWholeKeysWhereLeavesCollide) {
  EXPECT_EQ(case_name({{"bed.material.mu", "0.3"}, {"intruder.material.mu", "0.5"}}),
            "bed-material-mu=0.3_intruder-material-mu=0.5");
  EXPECT_EQ(case_name({{"render.gl", "a/b c"}}), "gl=a_b_c");
}

// Each bad sweep file is refused with the file, the line and the key at fault.
TEST(SweepSpec, EveryShippedSweepFileExpandsIntoValidScenes) {
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(QS_SOURCE_DIR) / "examples")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("sweep-", 0) != 0 || e.path().extension() != ".toml") continue;
    ++files;
    SCOPED_TRACE(name);
    const auto cases = expand_sweep(parse_sweep(slurp(e.path()), e.path().string()));  // checks every case
    EXPECT_GE(cases.size(), 2u);
  }
  EXPECT_GE(files, 4);
}

TEST(SweepSpec, BadFilesAreRefusedByName) {
  struct Bad {
    std::string text;
    const char* expect;  // regex on the message
  };
  const Bad bad[] = {
      {"[vary]\nintruder.psii = [1, 2]\n", "s\\.toml:2.*intruder\\.psii"},
      {"[vary]\nintruder.psi = [10, -1]\n", "s\\.toml:2.*psi"},
      {"[vary]\nintruder.psi = []\n", "s\\.toml:2.*empty"},
      {"[vary]\nintruder.psi = [10, 10]\n", "s\\.toml:2.*twice"},
      {"[vary]\nintruder.psi = 10\n", "s\\.toml:2.*\\[set\\]"},
      {"[vary]\nintruder.psi = { from = 1, to = 5 }\n", "s\\.toml:2.*n"},
      {"[vary]\nintruder.psi = { from = 1, to = 5, n = 3, scale = \"cubic\" }\n", "s\\.toml:2.*scale"},
      {"[vary]\nintruder.psi = { from = 0, to = 5, n = 3, scale = \"log\" }\n", "s\\.toml:2.*log"},
      {"[vary]\nintruder.psi = { from = 1, to = 5, bogus = 3 }\n", "s\\.toml:2.*bogus"},
      {"[vary]\nintruder.psi = [1, 2]\n[set]\nintruder.psi = 3\n", "s\\.toml:2.*both varied and set"},
      {"[set]\nrun.max_time = 1\n", "s\\.toml.*nothing to vary"},
      {"bases = \"x.toml\"\n[vary]\nintruder.psi = [1]\n", "s\\.toml:1.*bases"},
      {"[vary]\nintruder.psi = [1, 2]\n[set]\nrun.max_tim = 1\n", "run\\.max_tim"},
      {"base = \"/nonexistent/scene.toml\"\n[vary]\nintruder.psi = [1]\n", "nonexistent"},
      // a name longer than the file system allows (fuzz_sweep found the uncaught filesystem_error)
      {"base = \"" + std::string(300, 'x') + ".toml\"\n[vary]\nintruder.psi = [1]\n", "s\\.toml.*not a readable file"},
      {"[vary\n", "s\\.toml:1.*TOML"},
      // [[skip]]: varied keys only, their own values, not empty, not everything
      {"[vary]\nintruder.psi = [1, 2]\n[[skip]]\nintruder.zeta = 2\n",
       "s\\.toml:3.*'intruder\\.zeta' is not a varied key"},
      {"[vary]\nintruder.psi = [1, 2]\n[[skip]]\nintruder.psi = 3\n",
       "s\\.toml:3.*3 is not one of its \\[vary\\] values"},
      {"[vary]\nintruder.psi = [1, 2]\n[[skip]]\nintruder.psi = []\n", "s\\.toml:3.*empty list"},
      {"[vary]\nintruder.psi = [1, 2]\n[[skip]]\n", "s\\.toml:3.*empty \\[\\[skip\\]\\]"},
      {"[vary]\nintruder.psi = [1, 2]\n[[skip]]\nintruder.psi = [1, 2]\n", "s\\.toml.*every case is skipped"},
      {"skip = 3\n[vary]\nintruder.psi = [1, 2]\n", "s\\.toml:1.*\\[\\[skip\\]\\] tables"},
  };
  for (const Bad& b : bad) {
    try {
      expand_sweep(parse_sweep(b.text, "s.toml"));
      ADD_FAILURE() << "accepted: " << b.text;
    } catch (const ParameterError& e) {
      EXPECT_TRUE(std::regex_search(e.what(), std::regex(b.expect))) << b.text << " -> " << e.what();
    }
  }
}

// ---- --refine on a synthetic regime function ----

TEST(SweepRefine, BisectsEachBoundaryToTheStatedWidth) {
  // arrested below 37.3, terminal velocity below 81, accelerating above: two boundaries
  auto regime = [](double psi) { return psi < 37.3 ? 1 : (psi < 81.0 ? 3 : 2); };
  std::vector<std::pair<double, int>> known;
  for (double p : {1.0, 2.0, 5.0, 10.0, 20.0, 35.0, 50.0, 70.0, 100.0, 150.0, 200.0, 350.0})
    known.emplace_back(p, regime(p));
  int runs = 0;
  for (int round = 0; round < 20; ++round) {
    const auto next = refine_points(known, 0.1);
    if (next.empty()) break;
    for (double p : next) known.emplace_back(p, regime(p)), ++runs;
  }
  EXPECT_TRUE(refine_points(known, 0.1).empty());
  std::sort(known.begin(), known.end());
  int boundaries = 0;
  for (std::size_t i = 0; i + 1 < known.size(); ++i) {
    if (known[i].second == known[i + 1].second) continue;
    ++boundaries;
    const double lo = known[i].first, hi = known[i + 1].first;
    EXPECT_LE((hi - lo) / lo, 0.1) << lo << " .. " << hi;
    EXPECT_TRUE((lo < 37.3 && 37.3 <= hi) || (lo < 81.0 && 81.0 <= hi)) << lo << " .. " << hi;
  }
  EXPECT_EQ(boundaries, 2);
  EXPECT_LE(runs, 8);  // 35..50 and 70..100 each need a few geometric bisections, not a scan
  // a single regime needs nothing; a boundary already narrow enough needs nothing
  EXPECT_TRUE(refine_points({{1, 1}, {10, 1}, {100, 1}}, 0.1).empty());
  EXPECT_TRUE(refine_points({{10, 1}, {10.5, 2}}, 0.1).empty());
  EXPECT_EQ(refine_points({{10, 1}, {40, 2}}, 0.1), std::vector<double>{20.0});  // geometric midpoint
}

// ---- `quicksand sweep` end to end on the tiny bed ----

struct SweepCli : ::testing::Test {
  fs::path dir;

  void SetUp() override {
    dir = fs::temp_directory_path() / ("qs-sweep-" + std::to_string(getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    // 150 particles, 10x softer than the paper's bed, short runs
    std::ofstream(dir / "tiny.toml") << "name = \"tiny\"\n"
                                        "[bed]\ncount = 150\nwidth = 0.04\n"
                                        "[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
                                        "[settle]\nspeed = 1e-3\nmax_time = 1.0\nreequilibrate_time = 0.05\n"
                                        "cache = \""
                                     << (dir / "beds").string()
                                     << "\"\n"
                                        "[run]\nmax_time = 0.08\n"
                                        "[output]\nframe_interval = 1e-2\nkinematics_interval = 5e-4\n"
                                        "checkpoint_interval = 0.005\nflush_interval = 0.02\n"
                                        "[render]\nenabled = false\n";
    ASSERT_EQ(run("bed tiny.toml"), 0) << output();  // the shared bed, sedimented once
  }
  void TearDown() override { fs::remove_all(dir); }

  int run(const std::string& args) {
    const std::string cmd = "cd " + dir.string() + " && " + QS_BINARY + " " + args + " > out.txt 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() { return slurp(dir / "out.txt"); }
  pid_t spawn(const std::string& args) {
    const pid_t pid = fork();
    if (pid == 0) {
      if (chdir(dir.c_str()) != 0) _exit(127);
      execl("/bin/sh", "sh", "-c", ("exec " + std::string(QS_BINARY) + " " + args + " > bg.txt 2>&1").c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    return pid;
  }
  // the summary without the wall-time column (it differs between attempts), and other columns named
  static std::string without_wall(const std::string& csv, const std::string& also = "wall_s") {
    std::stringstream in(csv), out;
    std::string line;
    int wall_col = -1, also_col = -1;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      std::string x;
      while (std::getline(ls, x, ',')) f.push_back(x);
      if (wall_col < 0)
        for (std::size_t i = 0; i < f.size(); ++i) {
          if (f[i] == "wall_s") wall_col = static_cast<int>(i);
          if (f[i] == also) also_col = static_cast<int>(i);
        }
      for (std::size_t i = 0; i < f.size(); ++i)
        if (static_cast<int>(i) != wall_col && static_cast<int>(i) != also_col) out << f[i] << ",";
      out << "\n";
    }
    return out.str();
  }
  // how many times each case's run ran to its end, from the case logs (each log holds every attempt)
  int completed_runs(const fs::path& sweep) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(sweep / ".sweep" / "logs")) {
      const std::string log = slurp(e.path());
      std::size_t pos = 0, k = 0;
      while ((pos = log.find("\ndone after ", pos)) != std::string::npos) ++k, ++pos;
      EXPECT_EQ(k, 1u) << e.path() << " ran to its end " << k << " times";
      n += static_cast<int>(k);
    }
    return n;
  }
};

TEST_F(SweepCli, RefusesABadSweepFileBeforeRunningAnything) {
  std::ofstream(dir / "bad.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [10, 0]\n";
  EXPECT_EQ(run("sweep bad.toml -o sw"), 2);
  EXPECT_NE(output().find("bad.toml:3"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "sw"));
}

// --threads sets the threads per case (each case's run gets run.threads); a sweep file that sets
// run.threads itself, or a negative count, is refused before anything is written
TEST_F(SweepCli, ThreadsPerCaseComeFromTheOptionAndAClashWithTheFileIsRefused) {
  std::ofstream(dir / "one.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [50]\n[set]\nrun.max_time = 0.005\n";
  ASSERT_EQ(run("sweep one.toml -o sw -j 1 --threads 2"), 0) << output();
  EXPECT_NE(output().find("1 at a time, 2 threads each"), std::string::npos) << output();
  ASSERT_EQ(run("info --json sw/psi=50/run.h5"), 0) << output();
  EXPECT_NE(output().find("\"run.threads\": 2"), std::string::npos) << output();

  std::ofstream(dir / "set.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [50]\n[set]\nrun.threads = 1\n";
  EXPECT_EQ(run("sweep set.toml -o sw2 --threads 2"), 2);
  EXPECT_NE(output().find("--threads 2: set.toml sets run.threads itself"), std::string::npos) << output();
  EXPECT_EQ(run("sweep one.toml -o sw3 --threads -1"), 2);
  EXPECT_NE(output().find("--threads must be >= 1"), std::string::npos) << output();
  EXPECT_EQ(run("sweep one.toml -o sw4 --threads 2 --slurm"), 2);
  EXPECT_NE(output().find("--threads 2 with --slurm: a SLURM task's threads are --cpus-per-task"), std::string::npos)
      << output();
  EXPECT_EQ(run("trade tiny.toml --quick -o tr --threads -1"), 2);
  EXPECT_NE(output().find("--threads -1: allowed 1 or more"), std::string::npos) << output();
  EXPECT_EQ(run("trade tiny.toml --quick -o tr -j 0"), 2);
  EXPECT_NE(output().find("-j 0: allowed 1 or more cases at a time"), std::string::npos) << output();
  // trade hands --threads to its sweeps: the reference's case ran with 2 threads
  ASSERT_EQ(run("trade tiny.toml --quick -o tr2 --threads 2 --no-plot --only dt=0.35"), 0) << output();
  ASSERT_EQ(run("info --json tr2/reference/psi=20/run.h5"), 0) << output();
  EXPECT_NE(output().find("\"run.threads\": 2"), std::string::npos) << output();
  for (const char* d : {"sw2", "sw3", "sw4", "tr"}) EXPECT_FALSE(fs::exists(dir / d)) << d << ": nothing written";
}

// A sweep lets go of its folder's lock when it ends, also inside a longer process: trade runs its
// variants' sweeps one after another in one process, and kept each finished one's lock (the
// reference's among them), so a second trade on the same study was refused while the first ran
TEST_F(SweepCli, ASweepReleasesItsFolderLockWhenItEndsInTheSameProcess) {
  std::ofstream(dir / "one.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [50]\n[set]\nrun.max_time = 0.005\n";
  ASSERT_EQ(run("sweep one.toml -o sw -j 1 -q"), 0) << output();
  qs::SweepOptions so;
  so.file = (dir / "one.toml").string();
  so.outdir = (dir / "sw").string();
  so.quiet = true;
  ASSERT_EQ(qs::cmd_sweep(so), 0) << "the case is finished: nothing runs";
  const int fd = ::open((dir / "sw" / ".sweep" / "lock").c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  EXPECT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0) << "the ended sweep still holds its lock";
  ::close(fd);
}

TEST_F(SweepCli, SkipsFinishedResumesInterruptedAndEqualsAnUninterruptedSweep) {
  std::ofstream(dir / "s.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [20, 60, 150]\n";
  ASSERT_EQ(run("sweep s.toml -o whole -j 2"), 0) << output();
  const std::string whole = slurp(dir / "whole" / "sweep.csv");
  EXPECT_NE(whole.find("finished"), std::string::npos) << whole;
  if (QS_WITH_GL) {  // the figures of the finished sweep
    ASSERT_EQ(run("figures whole --width 640 --height 320"), 0) << output();
    for (const char* f : {"fig2-zeta2.png", "zmax.png", "regime-map.png"})
      EXPECT_GT(fs::file_size(dir / "whole" / "figures" / f), 1000u) << f;
    EXPECT_EQ(run("figures whole"), 2);  // existing figures are not overwritten
    EXPECT_NE(output().find("--overwrite"), std::string::npos) << output();
  }
  // a record missing (a case that ended before records, or one lost) is written again from the run file
  const std::string record20 = slurp(dir / "whole" / ".sweep" / "psi=20.result");
  EXPECT_NE(record20.find("figures.eps = "), std::string::npos) << record20;
  fs::remove(dir / "whole" / ".sweep" / "psi=20.result");
  ASSERT_EQ(run("sweep --resume whole"), 0) << output();
  EXPECT_EQ(slurp(dir / "whole" / ".sweep" / "psi=20.result"), record20);
  // the records alone (.sweep/ and sweep.csv, as examples/keep-records.sh keeps them: no case folders,
  // no run files) keep the summary and the figures' table
  fs::create_directories(dir / "kept");
  fs::copy(dir / "whole" / ".sweep", dir / "kept" / ".sweep", fs::copy_options::recursive);
  fs::copy(dir / "whole" / "sweep.csv", dir / "kept" / "sweep.csv");
  if (QS_WITH_GL) {  // the figures take the kept cases from their records: the same table and fits
    ASSERT_EQ(run("figures whole -o whole-again --width 640 --height 320"), 0) << output();
    const std::string from_runs = output();
    ASSERT_EQ(run("figures kept --width 640 --height 320"), 0) << output();  // sweep.csv names run files gone
    const std::string from_records = output();
    EXPECT_NE(from_records.find("3 of them from their sweep records"), std::string::npos) << from_records;
    auto table = [](const std::string& s) {  // the table and Eq. 8's fits (the drag fit needs the curves)
      const auto a = s.find("    zeta");
      return s.substr(a, std::min(s.find("drag-extended", a), s.find("wrote", a)) - a);
    };
    EXPECT_EQ(table(from_records), table(from_runs));
    EXPECT_EQ(from_records.find("drag-extended"), std::string::npos) << from_records;
  }
  // continued from them, the sweep runs nothing and writes the same rows, less the run file
  ASSERT_EQ(run("sweep --resume kept"), 0) << output();
  EXPECT_EQ(output().find("starting"), std::string::npos) << output();
  const std::string kept = slurp(dir / "kept" / "sweep.csv");
  EXPECT_EQ(without_wall(kept, "run_file"), without_wall(whole, "run_file"));
  EXPECT_EQ(kept.find("run.h5"), std::string::npos) << kept;
  // a finished case with neither its run file nor its record is named, not left blank
  fs::remove(dir / "kept" / ".sweep" / "psi=60.result");
  ASSERT_EQ(run("sweep --resume kept"), 0) << output();
  EXPECT_NE(slurp(dir / "kept" / "sweep.csv").find("and no record"), std::string::npos)
      << slurp(dir / "kept" / "sweep.csv");
  // a damaged result record is named, not read as numbers
  std::ofstream(dir / "kept" / ".sweep" / "psi=20.result", std::ios::trunc) << "regime = arrested\n";
  ASSERT_EQ(run("sweep --resume kept"), 0) << output();
  EXPECT_NE(slurp(dir / "kept" / "sweep.csv").find("psi=20.result: no z_max or d_i (a damaged record)"),
            std::string::npos)
      << slurp(dir / "kept" / "sweep.csv");

  // the same sweep, interrupted once its cases have checkpoints, then continued twice over
  const pid_t pid = spawn("sweep s.toml -o parts -j 2");
  bool have_checkpoint = false;
  for (int k = 0; k < 3000 && !have_checkpoint; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    have_checkpoint = fs::exists(dir / "parts" / "psi=20" / "checkpoint.bin");
  }
  ASSERT_TRUE(have_checkpoint);
  kill(pid, SIGINT);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st));
  const int first = WEXITSTATUS(st);
  EXPECT_TRUE(first == 130 || first == 0) << slurp(dir / "bg.txt");  // 0 only if it had already ended
  // a case interrupted with the sweep keeps the wall time it ran (wall_s counts every attempt)
  for (const char* c : {"psi=20", "psi=60", "psi=150"})
    if (fs::exists(dir / "parts" / c) && !fs::exists(dir / "parts" / ".sweep" / (std::string(c) + ".status"))) {
      std::ifstream in(dir / "parts" / ".sweep" / (std::string(c) + ".partial"));
      double before = 0;
      EXPECT_TRUE(in >> before) << c << ": no .partial after the interrupt";
      EXPECT_GT(before, 0.0) << c;
    }
  ASSERT_EQ(run("sweep s.toml -o parts -j 2"), 0) << output();
  ASSERT_EQ(run("sweep --resume parts"), 0) << output();  // nothing left: runs nothing
  EXPECT_EQ(output().find("starting"), std::string::npos) << output();
  EXPECT_EQ(output().find("resuming"), std::string::npos) << output();
  EXPECT_EQ(completed_runs(dir / "parts"), 3);  // no case ran to its end twice
  // a case interrupted in its run (which checkpoints at that step) was resumed, not started again
  for (const auto& e : fs::directory_iterator(dir / "parts" / ".sweep" / "logs")) {
    const std::string log = slurp(e.path());
    const auto cut = log.find("\ninterrupted after ");
    if (cut != std::string::npos) {
      EXPECT_NE(log.find("== sweep: resuming", cut), std::string::npos) << e.path();
    }
  }
  EXPECT_EQ(without_wall(slurp(dir / "parts" / "sweep.csv")), without_wall(whole));
  if (QS_WITH_GL) {  // two sweep folders drawn together: each case counted twice
    ASSERT_EQ(run("figures whole parts -o both --width 640 --height 320"), 0) << output();
    EXPECT_NE(output().find("quicksand figures whole, parts: 6 finished cases"), std::string::npos) << output();
    EXPECT_GT(fs::file_size(dir / "both" / "zmax.png"), 1000u);
    EXPECT_EQ(run("figures whole nowhere -o none"), 2);
    EXPECT_NE(output().find("nowhere: no sweep.csv"), std::string::npos) << output();
  }
  // a second sweep on a folder in use is refused at once
  const pid_t busy = spawn("sweep s.toml -o busy -j 1");
  for (int k = 0; k < 3000 && !fs::exists(dir / "busy" / ".sweep" / "lock"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(run("sweep s.toml -o busy"), 2);
  EXPECT_NE(output().find("another `quicksand sweep` is running"), std::string::npos) << output();
  kill(busy, SIGTERM);
  waitpid(busy, &st, 0);
  EXPECT_TRUE(WIFEXITED(st) && (WEXITSTATUS(st) == 143 || WEXITSTATUS(st) == 0)) << st;
  // and a different sweep file is refused on an existing sweep's folder
  std::ofstream(dir / "other.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [20, 30]\n";
  EXPECT_EQ(run("sweep other.toml -o whole"), 2);
  EXPECT_NE(output().find("holds another sweep"), std::string::npos) << output();
}

// A signal to one case's run only (a user's kill, an out-of-band SIGTERM): that case checkpoints
// and is left to resume, not recorded as failed; the others go on; the sweep says so and exits 1,
// and the next --resume resumes it (not started again).
TEST_F(SweepCli, ACaseInterruptedOnItsOwnIsLeftToResumeNotFailed) {
  std::ofstream(dir / "s.toml") << "base = \"tiny.toml\"\n[vary]\nintruder.psi = [150, 20]\n"
                                   "[set]\nrun.max_time = 0.3\n";
  const pid_t pid = spawn("sweep s.toml -o alone -j 1");
  const fs::path lock = dir / "alone" / "psi=150" / ".quicksand.lock";
  bool have_checkpoint = false;
  for (int k = 0; k < 3000 && !have_checkpoint; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    have_checkpoint = fs::exists(dir / "alone" / "psi=150" / "checkpoint.bin") && fs::exists(lock);
  }
  ASSERT_TRUE(have_checkpoint);
  pid_t case_pid = 0;
  std::ifstream(lock) >> case_pid;  // the run's lock holds its pid
  ASSERT_GT(case_pid, 0) << slurp(lock);
  ASSERT_EQ(kill(case_pid, SIGINT), 0) << "the case's run had already ended";
  int st = 0;
  waitpid(pid, &st, 0);
  const std::string out = slurp(dir / "bg.txt");
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 1) << out;  // not everything ran
  EXPECT_NE(out.find("psi=150: interrupted on its own (exit 130)"), std::string::npos) << out;
  EXPECT_EQ(out.find("FAILED"), std::string::npos) << out;
  EXPECT_NE(out.find("psi=20: finished"), std::string::npos) << out;  // the other went on
  EXPECT_NE(out.find("1 interrupted (`quicksand sweep --resume"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "alone" / ".sweep" / "psi=150.status"));
  ASSERT_EQ(run("sweep --resume alone"), 0) << output();
  EXPECT_NE(output().find("resuming psi=150"), std::string::npos) << output();
  EXPECT_EQ(completed_runs(dir / "alone"), 2);  // each ran to its end once
  const std::string csv = slurp(dir / "alone" / "sweep.csv");
  EXPECT_EQ(csv.find("failed"), std::string::npos) << csv;
}

TEST_F(SweepCli, AFailingCaseIsRecordedAndTheOthersGoOn) {
  // the second case's bed cache cannot be written: that case fails, the others finish
  std::ofstream(dir / "s.toml") << "base = \"tiny.toml\"\n[vary]\nsettle.cache = [\"" << (dir / "beds").string()
                                << "\", \"/proc/qs-no-such-folder\"]\nintruder.psi = [30, 90]\n";
  EXPECT_EQ(run("sweep s.toml -o sw -j 2"), 1) << output();
  const std::string csv = slurp(dir / "sw" / "sweep.csv");
  int finished = 0, failed = 0;
  std::stringstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    finished += line.find(",finished,") != std::string::npos;
    if (line.find(",failed,") != std::string::npos) {
      ++failed;
      EXPECT_NE(line.find("/proc/qs-no-such-folder,"), std::string::npos) << line;  // the failing case
      EXPECT_TRUE(std::regex_search(line, std::regex(",[1-9][0-9]*,failed,")));     // its exit code
      EXPECT_NE(line.find("quicksand:"), std::string::npos) << line;                // and its reason
    }
  }
  EXPECT_EQ(finished, 2) << csv;
  EXPECT_EQ(failed, 2) << csv;
  // a failed case is not run again unless asked
  EXPECT_EQ(run("sweep s.toml -o sw -j 2"), 1) << output();
  EXPECT_EQ(output().find("starting"), std::string::npos) << output();
  // --retry-failed runs the failed cases again (here they fail again), and their wall_s counts
  // both attempts
  auto failed_walls = [&] {
    std::vector<double> w;
    std::stringstream rows(slurp(dir / "sw" / "sweep.csv"));
    std::string row;
    std::smatch m;
    while (std::getline(rows, row))
      if (std::regex_search(row, m, std::regex(",([0-9.e+-]+),[1-9][0-9]*,failed,"))) w.push_back(std::stod(m[1]));
    return w;
  };
  ASSERT_EQ(failed_walls().size(), 2u);
  // the first attempts' wall time set to 1000 s in their status files: the retry must add to it
  for (const auto& e : fs::directory_iterator(dir / "sw" / ".sweep")) {
    if (e.path().extension() != ".status") continue;
    std::string text = slurp(e.path());
    if (text.find("exit = 0") != std::string::npos) continue;
    text = std::regex_replace(text, std::regex("wall = [^\\n]*"), "wall = 1000");
    std::ofstream(e.path()) << text;
  }
  const std::vector<double> w1 = failed_walls();
  ASSERT_EQ(w1.size(), 2u);
  EXPECT_EQ(run("sweep --resume sw --collect"), 1) << output();  // 1: failed cases are named
  const std::vector<double> w1c = failed_walls();
  ASSERT_EQ(w1c.size(), 2u);
  for (double w : w1c) EXPECT_EQ(w, 1000.0) << "the seeded wall time is what the summary reads";
  EXPECT_EQ(run("sweep --resume sw --retry-failed -j 2"), 1) << output();
  EXPECT_NE(output().find("FAILED"), std::string::npos) << output();
  const std::vector<double> w2 = failed_walls();
  ASSERT_EQ(w2.size(), 2u);
  for (double w : w2) EXPECT_GT(w, 1000.0) << "the first attempt's wall time was not kept";
}

TEST(SweepFolder, AStatusIsTrustedOnlyWithAWholeExitCodeAndAFiniteWallTime) {
  const fs::path dir = fs::temp_directory_path() / ("qs_sweep_status_" + std::to_string(getpid()));
  fs::remove_all(dir);
  SweepFolder f;
  f.dir = dir;
  fs::create_directories(f.records());
  const SweepCase c{"psi=10", {{"intruder.psi", "10"}}};
  EXPECT_FALSE(f.status(c).present) << "no record yet";

  f.write_status(c, CaseStatus{true, 3, "overlap guard: 5 % of d_p", 12.5});
  const CaseStatus s = f.status(c);
  EXPECT_TRUE(s.present);
  EXPECT_EQ(s.exit, 3);
  EXPECT_EQ(s.reason, "overlap guard: 5 % of d_p");
  EXPECT_EQ(s.wall, 12.5);

  // damaged records are not trusted: the case is looked at again
  for (const char* text : {"exit = 0abc\nwall = 1\n", "exit = \nwall = 1\n", "exit = 0\nwall = nan\n",
                           "exit = 0\nwall = 12s\n", "reason = finished\nwall = 1\n", "exit=0\n"}) {
    std::ofstream(f.status_path(c)) << text;
    EXPECT_FALSE(f.status(c).present) << text;
  }
  std::ofstream(f.status_path(c)) << "exit = 0\nreason = finished\n";  // no wall: 0 s
  EXPECT_TRUE(f.status(c).present);
  EXPECT_EQ(f.status(c).wall, 0.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qs
