// Hostile input and faults (issue 10, docs/faults.md): signals in every phase and the bitwise
// continuation after them, claimed output folders and the bed-cache lock, checksummed state files,
// readers that check shapes, validation before any work, exit-code classes, the damped stability
// limit, imgdiff never overwriting its inputs, kill -9 at random moments and a full disk.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "app/bed_prep.h"
#include "app/binio.h"
#include "app/commands.h"
#include "app/estimate.h"
#include "app/export.h"
#include "app/faults.h"
#include "app/h5md.h"
#include "app/h5md_layout.h"
#include "app/scene.h"
#include "render/gl_build.h"
#include "render/png.h"
#if QS_WITH_GL
#include "render/frame_scene.h"
#endif
#include "sim/bed.h"
#include "sim/restitution.h"
#include "sim/timestep.h"
#include "sim/world.h"
#include "tests/helpers.h"

namespace qs {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The tiny scene of the CLI tests: 150 particles, 10x softer than the paper's, no pictures.
std::string tiny_scene(const fs::path& cache, const std::string& extra = "") {
  return "name = \"tiny\"\n[bed]\ncount = 150\nwidth = 0.04\n[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
         "[settle]\nspeed = 1e-3\nmax_time = 1.0\ncache = \"" +
         cache.string() +
         "\"\n[run]\nmax_time = 0.3\n[output]\nframe_interval = 2e-3\nkinematics_interval = 2e-4\n"
         "flush_interval = 0.02\ncheckpoint_interval = 0.01\n[render]\nenabled = false\n" +
         extra;
}

struct Faults : ::testing::Test {
  static inline fs::path root;  // shared by the suite: the tiny bed is settled once
  static inline std::string scene;

  // The tiny bed and the uninterrupted reference run are made once for every process of the
  // suite (ctest runs each test in its own process): in a folder named after the binary's build
  // time, under a lock, reused by the next tests.
  static void SetUpTestSuite() {
    const auto stamp = fs::last_write_time(QS_BINARY).time_since_epoch().count();
    root = fs::temp_directory_path() / ("qs-faults-" + std::to_string(getuid()) + "-" + std::to_string(stamp));
    fs::create_directories(root);
    const FolderLock lock = FolderLock::acquire_waiting((root / "setup.lock").string(), {});
    scene = (root / "tiny.toml").string();
    if (fs::exists(root / "ready")) return;
    std::ofstream(scene) << tiny_scene(root / "beds");
    const std::string cmd = std::string(QS_BINARY) + " bed " + scene + " > " + (root / "bed.txt").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(root / "bed.txt");
    fs::remove_all(root / "whole");
    const std::string run = std::string(QS_BINARY) + " run " + scene + " -q -o " + (root / "whole").string() + " > " +
                            (root / "whole.txt").string() + " 2>&1";
    ASSERT_EQ(std::system(run.c_str()), 0) << slurp(root / "whole.txt");
    std::ofstream(root / "ready") << "ok\n";
  }

  fs::path dir;

  void SetUp() override {
    dir = root / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);  // kept for a look when it failed
  }

  // runs quicksand with `args` (a shell fragment) in `dir`; returns the exit code
  int run(const std::string& args, const std::string& prefix = "") {
    const std::string cmd = "cd " + dir.string() + " && " + prefix + std::string(QS_BINARY) + " " + args + " > " +
                            (dir / "out.txt").string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() { return slurp(dir / "out.txt"); }

  pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
    const pid_t pid = fork();
    if (pid == 0) {
      if (chdir(dir.c_str()) != 0) _exit(126);
      std::vector<std::string> a = args;
      std::vector<char*> argv;
      std::string bin = QS_BINARY;
      argv.push_back(bin.data());
      for (auto& s : a) argv.push_back(s.data());
      argv.push_back(nullptr);
      if (!freopen(log.c_str(), "w", stdout) || !freopen(log.c_str(), "a", stderr)) _exit(126);
      execv(QS_BINARY, argv.data());
      _exit(127);
    }
    return pid;
  }
  static int wait_exit(pid_t pid) {
    int st = 0;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : (WIFSIGNALED(st) ? 1000 + WTERMSIG(st) : -1);
  }
  static bool wait_for(const std::function<bool()>& cond, std::chrono::milliseconds limit = 60s) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < limit) {
      if (cond()) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }
  static std::int64_t flushed_frames(const fs::path& h5) {
    try {
      return fs::exists(h5) ? H5mdReader(h5.string()).counts().frames : -1;
    } catch (const std::exception&) {
      return -1;
    }
  }
  static std::vector<fs::path> beds_in(const fs::path& cache) {
    std::vector<fs::path> v;
    if (fs::exists(cache))
      for (const auto& e : fs::directory_iterator(cache))
        if (e.path().extension() == ".bed") v.push_back(e.path());
    std::sort(v.begin(), v.end());
    return v;
  }
};

// ---- signals in every phase, then continue bitwise ---------------------------------------------

TEST_F(Faults, SigintAndSigtermDuringSedimentationSaveTheSettlingAndBedContinuesItBitwise) {
  // Found 1: Ctrl-C during sedimentation was lost (the bed was finished, exit 0)
  const fs::path cache = dir / "beds";
  const std::string sc = (dir / "s.toml").string();
  std::ofstream(sc) << tiny_scene(cache);
  int k = 0;
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path log = dir / ("bed" + std::to_string(k++) + ".txt");
    const pid_t pid = spawn({"bed", sc}, log);
    ASSERT_TRUE(wait_for([&] { return slurp(log).find("sedimenting") != std::string::npos; }));
    // well inside the settling (about 3 s on an idle machine, 10 s under load): the second run
    // continues the first one's settling, so it has less left and is signalled sooner
    std::this_thread::sleep_for(k == 1 ? 800ms : 300ms);
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, sig);
    const int code = wait_exit(pid);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(code, 128 + sig) << slurp(log);
    EXPECT_LT(took, 1.0) << "the signal is honoured within a second";
    EXPECT_NE(slurp(log).find(".settling"), std::string::npos) << slurp(log);
    EXPECT_TRUE(beds_in(cache).empty()) << "no bed is cached from an interrupted settling";
  }
  ASSERT_EQ(run("bed " + sc), 0) << output();
  EXPECT_NE(output().find("continuing the interrupted settling"), std::string::npos) << output();
  const auto a = beds_in(cache), b = beds_in(root / "beds");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].filename(), b[0].filename());
  EXPECT_TRUE(slurp(a[0]) == slurp(b[0])) << "the continued bed is bitwise the uninterrupted one";
  EXPECT_FALSE(fs::exists(a[0].string() + ".settling"));
}

TEST_F(Faults, SigtermDuringRunSaysInterruptedInTheResultAndResumesBitwise) {
  // Found 1 (SIGTERM kept data only up to the last flush) and Found 8 (/result said "time limit")
  const fs::path out = dir / "r";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string()}, dir / "log.txt");
  ASSERT_TRUE(wait_for([&] { return flushed_frames(out / "run.h5") >= 10; }));
  const auto t0 = std::chrono::steady_clock::now();
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 143) << slurp(dir / "log.txt");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  const H5mdReader whole((root / "whole" / "run.h5").string());
  {
    const H5mdReader r((out / "run.h5").string());
    std::map<std::string, std::string> res;
    for (const auto& [key, v] : r.result()) res[key] = v;
    EXPECT_EQ(res["outcome"], "interrupted");
    EXPECT_NE(res["reason"].find("interrupted by SIGTERM"), std::string::npos) << res["reason"];
    const auto c = r.counts();
    ASSERT_GT(c.frames, 0);
    for (std::int64_t f = 0; f < c.frames; ++f) ASSERT_EQ(r.frame(f).x, whole.frame(f).x) << "frame " << f;
  }
  ASSERT_EQ(run("run -q --resume " + out.string()), 0) << output();
  const H5mdReader r((out / "run.h5").string());
  ASSERT_EQ(r.counts(), whole.counts());
  EXPECT_EQ(r.frame(r.counts().frames - 1).x, whole.frame(whole.counts().frames - 1).x);
  EXPECT_EQ(r.samples().back().depth, whole.samples().back().depth);
  // Found 8: --resume of a finished run says so and does nothing
  const std::string before = slurp(out / "run.h5");
  ASSERT_EQ(run("run -q --resume " + out.string()), 0) << output();
  EXPECT_NE(output().find("is finished"), std::string::npos) << output();
  EXPECT_TRUE(slurp(out / "run.h5") == before) << "a finished run is not run again";
}

TEST_F(Faults, SigintDuringTheSedimentationOfARunExits130AndTheNextRunContinuesIt) {
  // Found 1, as reported: `run ... & sleep 4; kill -INT $!` finished everything and exited 0. The
  // estimate is printed before the work; the claimed output folder of the interrupted run (which
  // holds nothing yet) is removed again, so the same `-o` can be given again.
  const fs::path cache = dir / "beds", out = dir / "a";
  const std::string sc = (dir / "s.toml").string();
  std::ofstream(sc) << tiny_scene(cache, "");
  const fs::path log = dir / "run.txt";
  const pid_t pid = spawn({"run", sc, "-o", out.string(), "--set", "run.max_time=0.01"}, log);
  ASSERT_TRUE(wait_for([&] { return slurp(log).find("sedimenting") != std::string::npos; }));
  std::this_thread::sleep_for(300ms);
  const auto t0 = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  const int code = wait_exit(pid);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string first = slurp(log);
  EXPECT_EQ(code, 130) << first;
  EXPECT_LT(took, 1.0) << "the signal is honoured within a second";
  const auto est = first.find("estimate: "), sed = first.find("sedimenting");
  ASSERT_NE(est, std::string::npos) << first;
  EXPECT_LT(est, sed) << "the estimate comes before the work: " << first;
  EXPECT_NE(first.find("sedimentation <= "), std::string::npos) << first;
  EXPECT_TRUE(beds_in(cache).empty()) << "no bed is cached from an interrupted settling";
  EXPECT_FALSE(fs::exists(out / "run.h5")) << first;
  EXPECT_FALSE(fs::exists(out)) << "the claimed folder of a run interrupted before its file is removed";
  ASSERT_EQ(run("run " + sc + " -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  EXPECT_NE(output().find("continuing the interrupted settling"), std::string::npos) << output();
  const auto a = beds_in(cache), b = beds_in(root / "beds");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_TRUE(slurp(a[0]) == slurp(b[0])) << "the bed the run continued is bitwise the uninterrupted one";
  EXPECT_FALSE(H5mdReader((out / "run.h5").string()).result().empty());
}

TEST_F(Faults, ReequilibrationAndSedimentationInterruptedAtAnyStepContinueBitwise) {
  // in-process: each settling stopped as by a signal at a given step, then continued
  Scene s = parse_scene(tiny_scene(dir / "beds"), "tiny");
  apply_setting(s, "intruder.psi=3");  // another density: a re-equilibration after the sedimentation
  const Log quiet = [](const std::string&) {};
  EXPECT_THROW(prepare_bed(s, quiet, 123457), Interrupted);  // in the sedimentation
  EXPECT_TRUE(fs::exists(dir / "beds" / (bed_key(s) + ".bed.settling")));
  EXPECT_THROW(prepare_bed(s, quiet, 223457), Interrupted);  // continued, stopped again
  EXPECT_THROW(prepare_bed(s, quiet, 501), Interrupted);     // the sedimentation ends; in the re-equilibration
  EXPECT_TRUE(fs::exists(dir / "beds" / (bed_key(s) + ".bed")));
  const PreparedBed cont = prepare_bed(s, quiet);
  Scene s2 = s;
  s2.settle_cache = (dir / "ref").string();
  const PreparedBed ref = prepare_bed(s2, quiet);
  ASSERT_EQ(cont.particles.size(), ref.particles.size());
  for (std::size_t i = 0; i < ref.particles.size(); ++i) {
    ASSERT_EQ(cont.particles[i].x, ref.particles[i].x) << i;
    ASSERT_EQ(cont.particles[i].radius, ref.particles[i].radius) << i;
  }
  EXPECT_EQ(cont.pairs, ref.pairs);
  EXPECT_EQ(cont.report.steps, ref.report.steps);
  EXPECT_GT(ref.report.steps, 501) << "the re-equilibration was really interrupted in its course";
}

TEST_F(Faults, ExportAndRenderStopOnASignalWithWholeFiles) {
  install_signal_handlers();
  raise(SIGINT);  // delivered through the handler: the flag is set, the process goes on
  ASSERT_TRUE(stop_requested());
  try {
    export_lammps_dump((root / "whole" / "run.h5").string(), (dir / "x").string());
    ADD_FAILURE() << "export ignored the signal";
  } catch (const Interrupted& e) {
    EXPECT_NE(std::string(e.what()).find("after 0 of"), std::string::npos) << e.what();
  }
  EXPECT_EQ(interrupted_exit_code(), 130);
  EXPECT_TRUE(fs::exists(dir / "x.dump"));
#if QS_WITH_GL
  RenderCmdOptions ro;
  ro.file = (root / "whole" / "run.h5").string();
  ro.outdir = (dir / "frames").string();
  ro.width = 64;
  ro.height = 48;
  ro.no_overlays = true;
  EXPECT_EQ(cmd_render(ro), 130);
#endif
  reset_stop_flag();
}

// A run file long enough that export and render take seconds: the reference run's 151 frames
// repeated `times` times (steps and times continued), its metadata kept.
void write_long_run(const fs::path& src, const fs::path& dst, int times) {
  const H5mdReader r(src.string());
  const auto c = r.counts();
  auto w = H5mdWriter::create(dst.string(), r.meta());
  std::int64_t k = 0;
  for (int t = 0; t < times; ++t)
    for (std::int64_t f = 0; f < c.frames; ++f, ++k) {
      Frame fr = r.frame(f);
      fr.step = 1000 * k;
      fr.time = 1e-3 * static_cast<double>(k);
      w.write_frame(fr);
    }
  w.close();
}

// the frames of a LAMMPS dump that are whole (header, then as many atom lines as it says), and
// whether anything follows the last whole one
std::pair<int, bool> whole_dump_frames(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  int frames = 0;
  while (std::getline(in, line)) {
    if (line != "ITEM: TIME" && line != "ITEM: TIMESTEP") return {frames, true};
    std::string item = line;
    // header lines up to ITEM: ATOMS / ITEM: ENTRIES, with the count after NUMBER OF ...
    long n = -1;
    bool ok = false;
    while (std::getline(in, line)) {
      if (line.rfind("ITEM: NUMBER OF", 0) == 0) {
        if (!std::getline(in, line)) return {frames, true};
        n = std::stol(line);
      } else if (line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0) {
        ok = true;
        break;
      }
    }
    if (!ok || n < 0) return {frames, true};
    for (long i = 0; i < n; ++i)
      if (!std::getline(in, line) || line.empty() || line.rfind("ITEM:", 0) == 0) return {frames, true};
    ++frames;
  }
  return {frames, false};
}

TEST_F(Faults, SigtermAndSigintDuringExportAndRenderExitWithWholeFilesNothingHalfWritten) {
  // What to build / Checks: SIGINT and SIGTERM in render and export, as real processes: exit 143 /
  // 130 within a second, what is written so far whole and readable (the dumps end with whole
  // frames; every PNG of the frames folder decodes, none is left under a temporary name)
  const fs::path h5 = dir / "long.h5";
  write_long_run(root / "whole" / "run.h5", h5, 20);  // 3,020 frames of 151 particles
  const std::int64_t frames = H5mdReader(h5.string()).counts().frames;
  int k = 0;
  for (const int sig : {SIGTERM, SIGINT}) {
    const fs::path prefix = dir / ("x" + std::to_string(k)), log = dir / ("export" + std::to_string(k++) + ".txt");
    const fs::path dump = prefix.string() + ".dump", cdump = prefix.string() + ".contacts.dump";
    const pid_t pid = spawn({"export", h5.string(), "--format", "lammps-dump", "-o", prefix.string()}, log);
    // the 1 MiB output buffer was drained at least once: well inside the export
    ASSERT_TRUE(wait_for([&] { return fs::exists(dump) && fs::file_size(dump) > 0; }, 60s)) << slurp(log);
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, sig);
    const int code = wait_exit(pid);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string o = slurp(log);
    if (code == 0) GTEST_SKIP() << "the export ended before the signal came: " << o;
    EXPECT_EQ(code, 128 + sig) << o;
    EXPECT_LT(took, 1.0) << "the signal is honoured within a second";
    EXPECT_NE(o.find("export interrupted by " + std::string(sig == SIGTERM ? "SIGTERM" : "SIGINT")), std::string::npos)
        << o;
    const auto [n, trailing] = whole_dump_frames(dump);
    EXPECT_FALSE(trailing) << dump << " ends inside a frame";
    EXPECT_GT(n, 0);
    EXPECT_LT(n, frames) << "interrupted before the end";
    EXPECT_NE(o.find("after " + std::to_string(n) + " of " + std::to_string(frames) + " frames"), std::string::npos)
        << o;
    if (fs::exists(cdump)) {
      const auto [nc, ct] = whole_dump_frames(cdump);
      EXPECT_FALSE(ct) << cdump << " ends inside a frame";
      EXPECT_EQ(nc, n) << "the contact dump holds the same frames";
    }
  }
#if QS_WITH_GL
  k = 0;
  for (const int sig : {SIGTERM, SIGINT}) {
    const fs::path out = dir / ("frames" + std::to_string(k)), log = dir / ("render" + std::to_string(k++) + ".txt");
    const pid_t pid =
        spawn({"render", h5.string(), "-o", out.string(), "--width", "64", "--height", "48", "--no-overlays"}, log);
    auto pngs = [&] {
      int c = 0;
      if (fs::exists(out))
        for (const auto& e : fs::directory_iterator(out)) c += e.path().extension() == ".png";
      return c;
    };
    ASSERT_TRUE(wait_for([&] { return pngs() >= 3; }, 60s)) << slurp(log);
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, sig);
    const int code = wait_exit(pid);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string o = slurp(log);
    EXPECT_EQ(code, 128 + sig) << o;
    EXPECT_LT(took, 1.0) << "the signal is honoured within a second";
    int whole = 0;
    for (const auto& e : fs::directory_iterator(out)) {
      EXPECT_EQ(e.path().extension(), ".png") << e.path() << ": nothing but whole PNGs (no temporary file left)";
      EXPECT_NO_THROW(read_png(e.path().string())) << e.path();
      ++whole;
    }
    EXPECT_LT(whole, frames);
    EXPECT_NE(o.find("rendered " + std::to_string(whole) + " frames"), std::string::npos) << o;
    EXPECT_NE(o.find("interrupted by " + std::string(sig == SIGTERM ? "SIGTERM" : "SIGINT")), std::string::npos) << o;
  }
#endif
}

TEST_F(Faults, APeriodicSettlingSaveSurvivesAKillNineAndTheRerunContinuesItBitwiseWithASaneRate) {
  // Found 1 (paper beds settle for 19 min): a settling in progress is saved every 2 min of wall
  // time (QS_TEST_SETTLE_SECONDS shortens that, and the progress lines' interval, for this test),
  // so a kill -9 loses at most that; the next `bed` continues it to the bitwise same bed. And the
  // continued settling's progress line: it divided the steps since the settling's start by the
  // wall time since the continuation ("8.47e+04 steps/s, ETA <= 16 s" on a bed doing 100 steps/s).
  const fs::path cache = dir / "beds";
  const std::string sc = (dir / "s.toml").string();
  std::ofstream(sc) << tiny_scene(cache);
  const fs::path settling = cache / (bed_key(parse_scene(tiny_scene(cache), "tiny")) + ".bed.settling");
  const double every = 0.3;
  auto lines_of = [](const std::string& text) {
    std::vector<std::string> v;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);)
      if (l.find("  settling: t = ") != std::string::npos) v.push_back(l);
    return v;
  };
  setenv("QS_TEST_SETTLE_SECONDS", "0.3", 1);
  const fs::path log = dir / "bed0.txt";
  const pid_t pid = spawn({"bed", sc}, log);
  unsetenv("QS_TEST_SETTLE_SECONDS");
  // no signal: the periodic save made the file; four progress lines (1.2 s) into the settling
  ASSERT_TRUE(wait_for([&] { return fs::exists(settling) && lines_of(slurp(log)).size() >= 4; }, 120s)) << slurp(log);
  kill(pid, SIGKILL);
  ASSERT_EQ(wait_exit(pid), 1000 + SIGKILL) << slurp(log);
  ASSERT_TRUE(fs::exists(settling)) << slurp(log);
  EXPECT_TRUE(beds_in(cache).empty()) << "killed before it settled: " << slurp(log);
  ASSERT_EQ(run("bed " + sc, "QS_TEST_SETTLE_SECONDS=0.3 "), 0) << output();
  const std::string o = output();
  const std::smatch m0 = [&] {
    std::smatch m;
    std::regex_search(
        o, m, std::regex(R"(continuing the interrupted settling saved in .* \(t = ([0-9.e+-]+) s, ([0-9]+) steps\))"));
    return m;
  }();
  ASSERT_EQ(m0.size(), 3u) << o;
  const double t_from = std::stod(m0[1]);
  const long long steps_from = std::stoll(m0[2]);
  EXPECT_GT(steps_from, 0);
  // line j (1, 2, ...) comes at least j * every after the continuation began: its rate is at most
  // the steps done since then over j * every, and its ETA at least the time left at that pace
  const std::regex fig(R"(t = ([0-9.]+) s \(step ([0-9]+)\), .* ([0-9.e+-]+) steps/s, ETA <= ([0-9]+) s)");
  const auto lines = lines_of(o);
  ASSERT_FALSE(lines.empty()) << "the continued settling printed no progress line: " << o;
  for (std::size_t j = 0; j < lines.size(); ++j) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(lines[j], m, fig)) << lines[j];
    const double t = std::stod(m[1]), rate = std::stod(m[3]), eta = std::stod(m[4]);
    const long long step = std::stoll(m[2]);
    const double wall_min = static_cast<double>(j + 1) * every;
    EXPECT_GT(step, steps_from) << lines[j];
    EXPECT_GT(rate, 0) << lines[j];
    EXPECT_LE(rate, 1.01 * static_cast<double>(step - steps_from) / wall_min)
        << lines[j] << " (continued from step " << steps_from << ")";
    if (t > t_from) {
      EXPECT_GE(eta + 1, 0.9 * (1.0 - t) / (t - t_from) * wall_min) << lines[j];
    }
  }
  const auto a = beds_in(cache), b = beds_in(root / "beds");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_TRUE(slurp(a[0]) == slurp(b[0]))
      << "the bed continued from the periodic save is bitwise the uninterrupted one";
  EXPECT_FALSE(fs::exists(settling));
}

// ---- kill -9 at random moments ------------------------------------------------------------------

TEST_F(Faults, KillNineAtTenRandomMomentsLeavesReadableFilesEqualToTheUninterruptedRun) {
  const H5mdReader whole((root / "whole" / "run.h5").string());
  const auto wc = whole.counts();
  std::mt19937 rng(20261216);
  std::uniform_int_distribution<int> ms(150, 3500);
  for (int k = 0; k < 10; ++k) {
    const fs::path out = dir / ("k" + std::to_string(k));
    const int after = ms(rng);
    const pid_t pid = spawn({"run", scene, "-q", "-o", out.string()}, dir / "log.txt");
    std::this_thread::sleep_for(std::chrono::milliseconds(after));
    kill(pid, SIGKILL);
    wait_exit(pid);
    if (!fs::exists(out / "run.h5")) continue;  // killed before the file was created: nothing to read
    const H5mdReader r((out / "run.h5").string());
    const auto c = r.counts();
    ASSERT_LE(c.frames, wc.frames);
    for (std::int64_t f = 0; f < c.frames; ++f) {
      const Frame a = r.frame(f), b = whole.frame(f);
      ASSERT_EQ(a.x, b.x) << "kill after " << after << " ms, frame " << f;
      ASSERT_EQ(a.vy, b.vy) << "kill after " << after << " ms, frame " << f;
    }
    const auto sa = r.samples(), sb = whole.samples();
    for (std::size_t i = 0; i < sa.size(); ++i) ASSERT_EQ(sa[i].depth, sb[i].depth) << i;
  }
}

// ---- claimed folders and the bed-cache lock -----------------------------------------------------

// Concurrent writers of one file (sweep array tasks, two trade commands on one study) each leave
// it whole: 2 threads x 200 writes of 64 KiB, never a failure, the file all one writer's, and no
// temporary left behind. With one shared temporary name this failed (a rename of a file the other
// writer had already moved).
TEST_F(Faults, ConcurrentWritersOfOneFileLeaveItWholeAndNoTemporary) {
  const std::string path = (dir / "table.md").string();
  std::atomic<int> failures{0};
  auto writer = [&](char c) {
    const std::string text(65536, c);
    for (int i = 0; i < 200; ++i) try {
        write_text_file(path, text);
      } catch (const std::exception&) {
        ++failures;
      }
  };
  std::thread a(writer, 'a'), b(writer, 'b');
  a.join();
  b.join();
  EXPECT_EQ(failures.load(), 0);
  std::ifstream in(path, std::ios::binary);
  const std::string got(std::istreambuf_iterator<char>(in), {});
  ASSERT_EQ(got.size(), 65536u);
  EXPECT_TRUE(got == std::string(65536, 'a') || got == std::string(65536, 'b')) << "mixed content";
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(Faults, TwoRunsOnOneFolderTheSecondIsRefusedAtOnce) {
  // Found 2: both exited 0 and one silently replaced (or mixed into) the other
  const fs::path out = dir / "o";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string(), "--set", "intruder.zeta=3"}, dir / "a.txt");
  ASSERT_TRUE(wait_for([&] { return !lock_holder((out / ".quicksand.lock").string()).empty(); }));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run("run " + scene + " -q -o " + out.string()), 2) << output();
  EXPECT_NE(output().find("exists"), std::string::npos) << output();
  EXPECT_EQ(run("run " + scene + " -q --overwrite -o " + out.string()), 2) << output();
  EXPECT_NE(output().find("in use by another quicksand (pid " + std::to_string(pid)), std::string::npos) << output();
  (void)t0;
  EXPECT_EQ(waitpid(pid, nullptr, WNOHANG), 0) << "both refused while the first run still runs";
  EXPECT_EQ(wait_exit(pid), 0) << slurp(dir / "a.txt");
  const H5mdReader r((out / "run.h5").string());
  EXPECT_EQ(r.meta().parameter("intruder.zeta"), "3") << "the first run's file is whole and its own";
  EXPECT_FALSE(r.result().empty());
}

TEST_F(Faults, StaleLockAfterKillNineIsReportedAndTakenOver) {
  const fs::path out = dir / "o";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string()}, dir / "a.txt");
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "checkpoint.bin") && flushed_frames(out / "run.h5") >= 5; }));
  kill(pid, SIGKILL);
  wait_exit(pid);
  EXPECT_NE(lock_holder((out / ".quicksand.lock").string()).find(std::to_string(pid)), std::string::npos);
  ASSERT_EQ(run("run --resume " + out.string()), 0) << output();
  EXPECT_NE(output().find("stale lock of pid " + std::to_string(pid)), std::string::npos) << output();
}

TEST_F(Faults, TwoProcessesNeverSettleTheSameBedTheSecondWaitsAndLoadsIt) {
  const fs::path cache = dir / "beds";
  const std::string sc = (dir / "s.toml").string();
  std::ofstream(sc) << tiny_scene(cache);
  const pid_t a = spawn({"bed", sc}, dir / "a.txt");
  ASSERT_TRUE(wait_for([&] { return slurp(dir / "a.txt").find("sedimenting") != std::string::npos; }));
  const pid_t b = spawn({"bed", sc}, dir / "b.txt");
  EXPECT_EQ(wait_exit(a), 0) << slurp(dir / "a.txt");
  EXPECT_EQ(wait_exit(b), 0) << slurp(dir / "b.txt");
  EXPECT_NE(slurp(dir / "b.txt").find("waiting for it"), std::string::npos) << slurp(dir / "b.txt");
  EXPECT_EQ(slurp(dir / "b.txt").find("sedimenting"), std::string::npos) << "the second one did not settle it again";
  EXPECT_NE(slurp(dir / "b.txt").find("loaded from"), std::string::npos);
}

TEST_F(Faults, TwoDensitiesOfOneBedAreReEquilibratedAtTheSameTimeNotOneAfterTheOther) {
  // the sedimented bed is locked while it is prepared, each density while it is re-equilibrated:
  // B (psi = 20, a short re-equilibration) finishes while A (psi = 10, a long one) still runs
  const fs::path cache = dir / "beds2";
  const std::string sc = (dir / "s2.toml").string();
  std::ofstream(sc) << tiny_scene(cache);
  const std::vector<std::string> common = {"--set", "settle.speed=1e-7", "--set", "settle.max_time=0.1"};
  auto args = [&](const char* psi, const char* t) {
    std::vector<std::string> a = {
        "bed", sc, "--set", std::string("intruder.psi=") + psi, "--set", std::string("settle.reequilibrate_time=") + t};
    a.insert(a.end(), common.begin(), common.end());
    return a;
  };
  const pid_t a = spawn(args("10", "30"), dir / "a2.txt");
  ASSERT_TRUE(wait_for([&] { return slurp(dir / "a2.txt").find("re-equilibrating") != std::string::npos; }, 120s))
      << slurp(dir / "a2.txt");
  const pid_t b = spawn(args("20", "0.01"), dir / "b2.txt");
  const int rb = wait_exit(b);
  int st = 0;
  const bool a_running = waitpid(a, &st, WNOHANG) == 0;
  kill(a, SIGINT);
  EXPECT_EQ(wait_exit(a), 130) << slurp(dir / "a2.txt");
  EXPECT_EQ(rb, 0) << slurp(dir / "b2.txt");
  EXPECT_TRUE(a_running) << "B waited for A's re-equilibration at another density:\n" << slurp(dir / "b2.txt");
  EXPECT_EQ(slurp(dir / "b2.txt").find("waiting for it"), std::string::npos) << slurp(dir / "b2.txt");
  EXPECT_NE(slurp(dir / "b2.txt").find("loaded from"), std::string::npos) << "the sedimented bed is A's";
}

// ---- checksummed state files ---------------------------------------------------------------------

TEST_F(Faults, DamagedCheckpointIsRefusedWithTheReason) {
  // Found 5: 8 flipped bytes in checkpoint.bin resumed with exit 0 and another Z_max
  const fs::path out = dir / "o";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string()}, dir / "a.txt");
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "checkpoint.bin") && flushed_frames(out / "run.h5") >= 10; }));
  kill(pid, SIGKILL);
  wait_exit(pid);
  std::string ck = slurp(out / "checkpoint.bin");
  ASSERT_GT(ck.size(), 4000u);
  for (int i = 0; i < 8; ++i) ck[ck.size() / 2 + i] ^= 0x5a;
  std::ofstream(out / "checkpoint.bin", std::ios::binary) << ck;
  EXPECT_EQ(run("run --resume " + out.string()), 2) << output();
  EXPECT_NE(output().find("checkpoint.bin: damaged (crc32"), std::string::npos) << output();
  // a truncated one, and one of another kind
  std::ofstream(out / "checkpoint.bin", std::ios::binary) << ck.substr(0, 100);
  EXPECT_EQ(run("run --resume " + out.string()), 2) << output();
  EXPECT_NE(output().find("truncated"), std::string::npos) << output();
}

TEST_F(Faults, DamagedCachedBedIsNamedAndPreparedAgainToTheSameBed) {
  // Found 5: one flipped bit in a cached bed gave other results with exit 0, errors blamed the step
  const fs::path cache = dir / "beds";
  fs::copy(root / "beds", cache);
  const std::string sc = (dir / "s.toml").string();
  std::ofstream(sc) << tiny_scene(cache);
  const auto beds = beds_in(cache);
  ASSERT_EQ(beds.size(), 1u);
  const std::string good = slurp(beds[0]);
  std::string bad = good;
  bad[bad.size() - 1000] ^= 0x04;  // one bit of a particle
  std::ofstream(beds[0], std::ios::binary) << bad;
  ASSERT_EQ(run("bed " + sc), 0) << output();
  EXPECT_NE(output().find("the cached bed is not usable: " + beds[0].string() + ": damaged (crc32"), std::string::npos)
      << output();
  EXPECT_NE(output().find("sedimenting"), std::string::npos);
  EXPECT_TRUE(slurp(beds[0]) == good) << "prepared again, bitwise the same bed";
}

TEST(StateFile, EveryDamageIsNamed) {
  const fs::path p = fs::temp_directory_path() / ("qs-state-" + std::to_string(getpid()) + ".bin");
  {
    BinWriter w(p.string(), "kind-v1");
    w.pod<std::uint32_t>(7);
    w.vec(std::vector<double>{1, 2, 3});
    w.str("hello");
    w.commit();
  }
  const std::string good = slurp(p);
  {
    BinReader r(p.string(), "kind-v1");
    EXPECT_EQ(r.pod<std::uint32_t>(), 7u);
    EXPECT_EQ(r.vec<double>(), (std::vector<double>{1, 2, 3}));
    EXPECT_EQ(r.str(), "hello");
    r.finish();
  }
  auto reason = [&](const std::string& bytes, const std::string& kind = "kind-v1") {
    try {
      BinReader r(bytes, kind, "f");
      (void)r.pod<std::uint32_t>();
      (void)r.vec<double>();
      (void)r.str();
      r.finish();
      return std::string("accepted");
    } catch (const StateFileError& e) {
      return e.reason;
    }
  };
  EXPECT_EQ(reason(good), "accepted");
  EXPECT_NE(reason(good, "other-v1").find("holds 'kind-v1', expected 'other-v1'"), std::string::npos);
  for (std::size_t i = 0; i < good.size(); ++i) {  // every single flipped bit anywhere is caught
    std::string b = good;
    b[i] ^= 0x10;
    EXPECT_NE(reason(b), "accepted") << "byte " << i;
  }
  EXPECT_NE(reason(good.substr(0, good.size() - 1)).find("truncated"), std::string::npos);
  EXPECT_NE(reason(good + "x").find("damaged"), std::string::npos);
  std::string v = good;
  v[8] = 9;  // format version 9
  EXPECT_NE(reason(v).find("format version"), std::string::npos);
  // a version-1 file (no container: a length-prefixed magic) is named as such
  std::string old(8, '\0');
  old[0] = 7;
  old += "kind-v1";
  EXPECT_NE(reason(old).find("format version 1"), std::string::npos) << reason(old);
  fs::remove(p);
}

// ---- readers check shapes ------------------------------------------------------------------------

// replaces /particles/all/position/value of a copy of the reference file by a dataset of shape
// [frames][n][cols]
void reshape_positions(const fs::path& h5, hsize_t n, hsize_t cols) {
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const char* path = "/particles/all/position/value";
  const hid_t old = H5Dopen2(f, path, H5P_DEFAULT);
  const hid_t sp = H5Dget_space(old);
  hsize_t dims[3];
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  H5Sclose(sp);
  H5Dclose(old);
  ASSERT_GE(H5Ldelete(f, path, H5P_DEFAULT), 0);
  hsize_t nd[3] = {dims[0], n, cols};
  const hid_t ns = H5Screate_simple(3, nd, nullptr);
  const hid_t d = H5Dcreate2(f, path, H5T_IEEE_F64LE, ns, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  std::vector<double> zeros(nd[0] * nd[1] * nd[2], 0.0);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
  H5Dclose(d);
  H5Sclose(ns);
  H5Fclose(f);
}

TEST_F(Faults, H5mdWithMismatchedPositionShapeExitsTwoNamingTheDatasetAndBothSizes) {
  // Found 3: fewer positions than ids segfaulted export and render; 3 columns were misread
  for (const auto& [n, cols] : {std::pair<hsize_t, hsize_t>{100, 2}, {150, 2}, {151, 3}}) {
    const fs::path h5 = dir / ("f" + std::to_string(n) + "x" + std::to_string(cols) + ".h5");
    fs::copy_file(root / "whole" / "run.h5", h5);
    reshape_positions(h5, n, cols);
    EXPECT_EQ(run("export " + h5.string()), 2) << output();
    const std::string want = "/particles/all/position/value has shape [rows=";
    EXPECT_NE(output().find(want), std::string::npos) << output();
    EXPECT_NE(output().find("[" + std::to_string(n) + "][" + std::to_string(cols) + "], expected"), std::string::npos)
        << output();
    EXPECT_NE(output().find("[151][2]"), std::string::npos) << output();
    EXPECT_FALSE(fs::exists(dir / ("f" + std::to_string(n) + "x" + std::to_string(cols) + ".dump")))
        << "nothing written";
    EXPECT_EQ(run("info " + h5.string()), 2);
    EXPECT_EQ(run("render " + h5.string() + " -o " + (dir / "fr").string()), 2) << output();
  }
}

// fuzz_h5md (CI, ASan): a committed-counts dataset longer than its 3 values overflowed the reader's
// array; its shape is checked before it is read
TEST_F(Faults, H5mdWithALongerCommittedCountIsRefusedNamingItsShape) {
  const fs::path h5 = dir / "committed4.h5";
  fs::copy_file(root / "whole" / "run.h5", h5);
  {
    const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const std::string path = qs::layout::path::committed;
    ASSERT_GE(H5Ldelete(f, path.c_str(), H5P_DEFAULT), 0);
    const hsize_t n = 4;
    const hid_t sp = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(f, path.c_str(), H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    const std::int64_t v[4] = {1, 1, 1, 1};
    H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    H5Sclose(sp);
    H5Fclose(f);
  }
  EXPECT_EQ(run("info " + h5.string()), 2) << output();
  EXPECT_NE(output().find(qs::layout::path::committed + " has shape [4], expected [3] integers"), std::string::npos)
      << output();
  EXPECT_EQ(run("export " + h5.string()), 2) << output();
}

TEST_F(Faults, LammpsDataAndPngReadersRefuseInconsistentFiles) {
  std::ofstream(dir / "a.data") << "t\n\n3 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n1 1 0.01 1 0.5 0.5 0\n";
  EXPECT_EQ(run("bench --bed a.data --steps 1 --repeat 1"), 2) << output();
  EXPECT_NE(output().find("a.data:7: the header says 3 atoms, the Atoms section holds 1"), std::string::npos)
      << output();
  std::ofstream(dir / "b.data") << "t\n\nlots atoms\n";
  EXPECT_EQ(run("bench --bed b.data --steps 1 --repeat 1"), 2) << output();
  std::ofstream(dir / "c.data") << "t\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n1 1 inf 1 0.5 0.5 0\n";
  EXPECT_EQ(run("bench --bed c.data --steps 1 --repeat 1"), 2) << output();
  // a PNG whose header (valid, with its CRC) claims 20000 x 20000 pixels in a 60-byte file
  std::string ihdr("IHDR\0\0\x4e\x20\0\0\x4e\x20\x08\x02\0\0\0", 17);
  const std::uint32_t crc = crc32_of(ihdr.data(), ihdr.size());
  std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + std::string("\0\0\0\x0d", 4) + ihdr;
  for (int sh = 24; sh >= 0; sh -= 8) png.push_back(static_cast<char>((crc >> sh) & 0xff));
  const std::string idat("IDAT\x78\x9c\x03\0\0\0\0\x01", 12);  // a (short) zlib stream
  const std::uint32_t crc2 = crc32_of(idat.data(), idat.size());
  png += std::string("\0\0\0\x08", 4) + idat;
  for (int sh = 24; sh >= 0; sh -= 8) png.push_back(static_cast<char>((crc2 >> sh) & 0xff));
  png += std::string("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  std::ofstream(dir / "big.png", std::ios::binary) << png;
  EXPECT_EQ(run("imgdiff big.png big.png"), 2) << output();
  EXPECT_NE(output().find("more than its"), std::string::npos) << output();
}

// ---- validation before any work, exit codes -----------------------------------------------------

TEST_F(Faults, BadScenesAreRefusedUpFrontWithFileLineAndKey) {
  const std::string cache = "\n[settle]\ncache = \"" + (dir / "beds").string() + "\"\n";
  auto refused = [&](const std::string& body, const std::string& needle, int code = 2) {
    std::ofstream(dir / "bad.toml") << body;
    const auto t0 = std::chrono::steady_clock::now();
    // (a scene that is not refused would run the paper-size default: the timeout stops it)
    EXPECT_EQ(run("run bad.toml --set render.enabled=false", "timeout 20 "), code) << body << "\n" << output();
    EXPECT_NE(output().find(needle), std::string::npos) << body << "\n" << output();
    EXPECT_EQ(output().find("sedimenting"), std::string::npos) << "refused before any work: " << body;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
    EXPECT_FALSE(fs::exists(dir / "out")) << "nothing written: " << body;
  };
  refused("", "the scene file is empty");                                   // Found 7
  refused("# only a comment\n", "sets no key");                             // Found 7
  refused("[bogus]\n", "bad.toml:1: unknown table [bogus]");                // Found 6
  refused("name = \"x\"\n[bed]\n", "table [bed] is empty");                 // Found 6
  refused("[bed]\nwidth = inf\n", "bad.toml:2: key 'bed.width' = inf");     // Found 6
  refused("[bed]\nwidth = nan\n", "bad.toml:2: key 'bed.width' = nan");     // Found 6
  refused("[render]\nzoom = 0.0\n" + cache, "zoom");                        // Found 6
  refused("[bed]\ncount = 2\nwidth = 0.03\n" + cache, "make a bed about");  // Found 6
  refused(
      "[bed]\ncount = 800\nwidth = 0.08\n[intruder]\npsi = 10.0\n[settle]\ndensity = 490.0\ncheck_interval = 5e-6\n"
      "cache = \"" +
          (dir / "beds").string() + "\"\n",
      "key 'settle.check_interval' = 5e-06 s is 5.51 steps");          // Found 4, the quick scene
  refused("[bed.material]\nE = 1e300\n" + cache, "more than a week");  // Found 4
  refused("[bed]\ndiameter = 1e-12\n" + cache, "bed.diameter");        // Found 7
  refused("[bed]\ncount = 800\nwidth = 0.08\n[intruder]\npsi = 1e9\n" + cache, "more than a week");  // Found 7
  refused("[bed]\ncount = 10000000\n" + cache, "more than a week");                                  // Found 7
  refused("[contact]\nlaw = \"linear\"\n[bed.material]\nrestitution = 0.01\n" + cache,
          "times the damping factor");  // Found 8
  refused(cache + "cache_x = 1\n", "unknown key 'settle.cache_x'");
  // settle.cache is not a folder: an I/O refusal, before any work (Found 6)
  refused("[settle]\ncache = \"/etc/passwd\"\n", "settle.cache /etc/passwd", 4);
  std::ofstream(dir / "big.toml") << std::string(2 << 20, '#');
  EXPECT_EQ(run("run big.toml"), 2);
  EXPECT_NE(output().find("a scene file is at most"), std::string::npos) << output();
  EXPECT_EQ(run("run " + dir.string()), 2);  // Found 7: a folder ran the paper scene
  EXPECT_NE(output().find("is a folder"), std::string::npos) << output();
  for (const std::string v : {"bed.width=inf", "intruder.psi=nan", "bed.material.E=1e999", "run.max_time=-inf"}) {
    EXPECT_EQ(run("run " + scene + " --no-output --set " + v), 2) << v;  // non-finite on the command line too
    EXPECT_NE(output().find("expected a finite number"), std::string::npos) << v << ": " << output();
  }
  EXPECT_EQ(run("run /dev/zero"), 2);  // Found 7: grew 300 MB/s
  EXPECT_NE(output().find("not a regular file"), std::string::npos) << output();
}

TEST_F(Faults, ExitCodeClassesAndOneLineMessages) {
  // Found 8: CLI parse errors exited 105/106/109/114
  for (const std::string a : {"run --bogus", "run --set", "bench --tile x", "frobnicate", "render"}) {
    EXPECT_EQ(run(a), 2) << a << ": " << output();
    EXPECT_EQ(output().rfind("quicksand: error: ", 0), 0u) << a << ": " << output();
  }
  EXPECT_EQ(run("--help"), 0);
  // Found 8: a path that cannot be a folder, or a too-long name: exit 4, one line naming it
  EXPECT_EQ(run("run " + scene + " -q -o /etc/passwd/x"), 4) << output();
  EXPECT_NE(output().find("/etc/passwd"), std::string::npos) << output();
  EXPECT_EQ(run("run " + scene + " -q -o " + std::string(5000, 'n')), 4) << output();
  EXPECT_NE(output().find("too long"), std::string::npos) << output();
  // Found 7: the model with an extreme parameter is a numerical failure, not exit 1
  EXPECT_EQ(run("model --set zeta=1e308"), 3) << output();
}

TEST_F(Faults, ReadOnlyBedCacheIsRefusedBeforeAnyWorkWithExitFour) {
  // Found 6: a read-only settle.cache was found after 25 s of sedimentation. Root ignores file
  // permissions, so the cache is made read-only three ways, each tried when the machine allows
  // it: quicksand run as the unprivileged user nobody (setpriv) on a root-owned 0755 folder; an
  // immutable folder (chattr +i, which binds root too); a read-only bind mount in a private mount
  // namespace (unshare -m). Each time: exit 4 at once, one line naming the folder, no settling.
  fs::permissions(dir, fs::perms::all, fs::perm_options::add);  // nobody reads the scene and writes out.txt
  const fs::path cache = dir / "ro";
  fs::create_directories(cache);
  fs::permissions(cache, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                             fs::perms::others_exec);
  std::ofstream(dir / "s.toml") << tiny_scene(cache);
  fs::permissions(dir / "s.toml", fs::perms::others_read, fs::perm_options::add);
  std::ofstream(dir / "out.txt");
  fs::permissions(dir / "out.txt", fs::perms::all, fs::perm_options::add);
  auto check = [&](const std::string& how, int code) {
    SCOPED_TRACE(how);
    const std::string out = output();
    EXPECT_EQ(code, 4) << out;
    EXPECT_NE(out.find("quicksand: I/O error: settle.cache " + cache.string()), std::string::npos) << out;
    EXPECT_EQ(out.find("sediment"), std::string::npos) << "no work before the refusal: " << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  };
  int tried = 0;
  if (std::system("setpriv --reuid=65534 --regid=65534 --clear-groups true 2>/dev/null") == 0 && getuid() == 0) {
    const int code = run("bed s.toml", "setpriv --reuid=65534 --regid=65534 --clear-groups ");
    check("setpriv as nobody", code);
    ++tried;
  }
  if (std::system(("chattr +i " + cache.string() + " 2>/dev/null").c_str()) == 0) {
    const int code = run("bed s.toml");
    std::system(("chattr -i " + cache.string()).c_str());
    check("chattr +i", code);
    ++tried;
  }
  const std::string ro = "unshare -m sh -c 'mount --bind -o ro " + cache.string() + " " + cache.string() + " && ";
  if (std::system(("unshare -m sh -c 'mount --bind -o ro " + cache.string() + " " + cache.string() + "' 2>/dev/null")
                      .c_str()) == 0) {
    const std::string cmd = "cd " + dir.string() + " && " + ro + std::string(QS_BINARY) + " bed s.toml' > " +
                            (dir / "out.txt").string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    check("read-only bind mount", WIFEXITED(st) ? WEXITSTATUS(st) : -1);
    ++tried;
  }
  if (tried == 0) GTEST_SKIP() << "none of setpriv (as root), chattr +i, unshare -m works here";
  EXPECT_TRUE(fs::is_empty(cache)) << "nothing written into the cache";
}

TEST_F(Faults, ReadOnlyOutputFolderIsRefusedBeforeAnyWorkWithExitFour) {
  // Found 8: a read-only file system gave exit 1 and a raw "filesystem error"; What to build:
  // write permission on the output folder is checked first. The parent of `-o` is made read-only
  // as in the cache test (root ignores permissions): an immutable folder, a read-only bind mount.
  const fs::path ro = dir / "ro";
  fs::create_directories(ro);
  auto check = [&](const std::string& how, int code) {
    SCOPED_TRACE(how);
    const std::string out = output();
    EXPECT_EQ(code, 4) << out;
    EXPECT_EQ(out.rfind("quicksand: I/O error: ", 0), 0u) << out;
    EXPECT_NE(out.find((ro / "x").string()), std::string::npos) << "names the folder: " << out;
    EXPECT_EQ(out.find("filesystem error"), std::string::npos) << out;
    EXPECT_EQ(out.find("sediment"), std::string::npos) << "no work before the refusal: " << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  };
  const std::string cmd = std::string(QS_BINARY) + " run " + scene + " -q -o " + (ro / "x").string();
  int tried = 0;
  if (std::system(("chattr +i " + ro.string() + " 2>/dev/null").c_str()) == 0) {
    const int code = run("run " + scene + " -q -o " + (ro / "x").string());
    std::system(("chattr -i " + ro.string()).c_str());
    check("chattr +i", code);
    ++tried;
  }
  const std::string bind = "mount --bind -o ro " + ro.string() + " " + ro.string();
  if (std::system(("unshare -m sh -c '" + bind + "' 2>/dev/null").c_str()) == 0) {
    const int st = std::system(("cd " + dir.string() + " && unshare -m sh -c '" + bind + " && " + cmd + "' > " +
                                (dir / "out.txt").string() + " 2>&1")
                                   .c_str());
    check("read-only bind mount", WIFEXITED(st) ? WEXITSTATUS(st) : -1);
    ++tried;
  }
  if (tried == 0) GTEST_SKIP() << "neither chattr +i nor unshare -m works here";
  EXPECT_TRUE(fs::is_empty(ro)) << "nothing written";
}

TEST_F(Faults, NumericalFailureInTheRunSaysFailedInTheResultWithExitThree) {
  // What to build: /result says interrupted, failed or finished. An intruder of E = 1 kPa on the
  // cached bed (the intruder's material is not part of the bed): it sinks into its neighbours
  // beyond the overlap limit in the run (a step above the stability limit would fail in the
  // sedimentation instead: time.dt is part of the bed). Exit 3 naming the cause, and the run's
  // file says outcome = failed with the same message.
  const fs::path out = dir / "o";
  EXPECT_EQ(run("run " + scene + " -q -o " + out.string() + " --set intruder.material.E=1e3"), 3) << output();
  const std::string o = output();
  EXPECT_NE(o.find("quicksand: numerical failure: "), std::string::npos) << o;
  EXPECT_EQ(o.find("sedimenting"), std::string::npos) << "the failure is in the run, on the cached bed: " << o;
  // the message names what was seen: an overlap with the step within its stability limit, so a
  // contact too soft for its load (the soft intruder named), not "time step too large"
  EXPECT_NE(o.find("of the smaller radius"), std::string::npos) << o;
  EXPECT_NE(o.find("the time step is within its stability limit"), std::string::npos) << o;
  EXPECT_NE(o.find("a contact too soft for the load or impact it carries (material 'intruder', E = 1000 Pa"),
            std::string::npos)
      << o;
  EXPECT_EQ(o.find("time step too large"), std::string::npos) << o;
  ASSERT_TRUE(fs::exists(out / "run.h5")) << o;
  std::map<std::string, std::string> res;
  for (const auto& [key, v] : H5mdReader((out / "run.h5").string()).result()) res[key] = v;
  EXPECT_EQ(res["outcome"], "failed");
  EXPECT_EQ(res["reason"].rfind("numerical failure: ", 0), 0u) << res["reason"];
  EXPECT_NE(o.find(res["reason"].substr(19, 40)), std::string::npos) << "the same message: " << res["reason"];
  ASSERT_FALSE(res["steps"].empty());
  EXPECT_GT(std::stoll(res["steps"]), 0);
  // and a finished run says finished (the reference run of the suite)
  std::map<std::string, std::string> done;
  for (const auto& [key, v] : H5mdReader((root / "whole" / "run.h5").string()).result()) done[key] = v;
  EXPECT_EQ(done["outcome"], "finished");
}

TEST(SceneKeys, AHugeUnknownKeyIsRefusedWithAShortMessageAndNearKeysAreStillSuggested) {
  // found by fuzz_scene: the "did you mean" compared every unknown key with every known one by
  // edit distance, quadratic in the key's length (a 1 MB key: 30 s to refuse), and echoed it whole
  const std::string huge(1000000, 'x');
  try {
    (void)parse_scene("[bed]\n" + huge + " = 1\n", "big.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ParameterError& e) {
    const std::string m = e.what();
    EXPECT_LT(m.size(), 300u) << m.substr(0, 300);
    EXPECT_NE(m.find("big.toml:2: unknown key 'bed.xxxx"), std::string::npos) << m.substr(0, 300);
    EXPECT_NE(m.find("(1000004 characters)"), std::string::npos) << m.substr(0, 300);
  }
  try {
    (void)parse_scene("[bed]\ncuont = 100\n", "near.toml");
    ADD_FAILURE() << "accepted";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'bed.count'?"), std::string::npos) << e.what();
  }
}

TEST(Estimate, WhatCannotFitTheMemoryOrTakesOverAWeekIsRefusedWithTheFigures) {
  // What to build: refuse, with the figures, what cannot fit the machine's memory; ask for
  // --force beyond a week of estimated wall time
  WorkEstimate e;
  e.particles = 1000;
  e.memory_bytes = 1e6;
  e.wall_seconds = 60;
  EXPECT_NO_THROW(check_work(e, false));
  e.wall_seconds = 8 * 24 * 3600.0;
  try {
    check_work(e, false);
    ADD_FAILURE() << "eight days were accepted without --force";
  } catch (const ParameterError& err) {
    EXPECT_NE(std::string(err.what()).find("more than a week"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("--force"), std::string::npos) << err.what();
  }
  EXPECT_NO_THROW(check_work(e, true)) << "--force runs beyond a week";
  e.wall_seconds = 60;
  e.memory_bytes = 1e18;  // an exabyte
  try {
    check_work(e, true);
    ADD_FAILURE() << "an exabyte was accepted";
  } catch (const ParameterError& err) {
    EXPECT_NE(std::string(err.what()).find("GiB of memory; the machine has"), std::string::npos) << err.what();
  }
  // the estimate of a scene: its text names the steps, the particles, the memory and the wall time
  Scene s = parse_scene(tiny_scene("/nonexistent-qs-cache"), "tiny");
  const WorkEstimate w = estimate_work(s, true, "tiny.toml");
  EXPECT_GT(w.settle_steps, 0);
  EXPECT_GT(w.run_steps, 0);
  EXPECT_EQ(w.particles, 151);
  const std::string t = w.text();
  for (const char* part : {"sedimentation <= ", "run <= ", "151 particles", "MiB", "wall <="})
    EXPECT_NE(t.find(part), std::string::npos) << part << ": " << t;
}

TEST_F(Faults, EstimateCountsTheRenderQueueAtTheWidthTheRendererWillChoose) {
  // bug: with render.width = 0 (auto, the default) the render queue was estimated at 0 bytes
  Scene s = parse_scene(tiny_scene(root / "beds"), "tiny");
  apply_setting(s, "render.enabled=true");
  ASSERT_TRUE(s.render_enabled);
  ASSERT_EQ(s.render_width, 0);
  const int w = estimated_render_width(s);
  EXPECT_GT(w, 0);
  Scene off = s;
  off.render_enabled = false;
  const double queue = estimate_work(s, true, "tiny").memory_bytes - estimate_work(off, true, "tiny").memory_bytes;
  EXPECT_EQ(queue, 8.0 * 4.0 * w * s.render_height) << "8 RGBA frames of " << w << " x " << s.render_height;
  Scene given = s;
  given.render_width = 1000;
  EXPECT_EQ(estimated_render_width(given), 1000);
#if QS_WITH_GL
  // the width the renderer chooses on the settled bed (its top, as the run starts the renderer),
  // within 10 % of the estimate made before the bed existed
  const PreparedBed bed = prepare_bed(s, [](const std::string&) {});
  ASSERT_TRUE(bed.from_cache);
  double top = 0;
  for (const auto& p : bed.particles) top = std::max(top, p.x[1] + p.radius);
  const int real = fitted_size(render_options(s), s.bed_width, top).width;
  EXPECT_NEAR(w, real, 0.1 * real) << "top " << top << " m";
  // a wide bed (the paper's 24,000 particles, 0.72 m): a picture about as wide as high, not 0
  Scene paper = parse_scene("name = \"p\"\n[render]\nenabled = true\n", "paper");
  const int wp = estimated_render_width(paper);
  EXPECT_GT(wp, paper.render_height / 2);
  EXPECT_LT(wp, 3 * paper.render_height);
#endif
}

TEST_F(Faults, DiskFullIsOneLineNamingThePathWithExitFour) {
  // Found 8: 1,771 lines of HDF5 diagnostics, "infinite loop closing library", exit 2. A file-size
  // limit (ulimit -f, SIGXFSZ ignored) is the full disk: writes fail with EFBIG.
  const int code = run("run " + scene + " -q -o " + (dir / "o").string(), "trap '' XFSZ; ulimit -f 400; ");
  EXPECT_EQ(code, 4) << output();
  const std::string out = output();
  EXPECT_NE(out.find("quicksand: I/O error: "), std::string::npos) << out;
  EXPECT_NE(out.find((dir / "o").string()), std::string::npos) << "names the path: " << out;
  EXPECT_EQ(out.find("HDF5-DIAG"), std::string::npos) << out;
  EXPECT_EQ(out.find("infinite loop"), std::string::npos) << out;
  EXPECT_LE(std::count(out.begin(), out.end(), '\n'), 3) << out;
}

// ---- imgdiff never overwrites its inputs -------------------------------------------------------

TEST_F(Faults, ImgdiffOutRefusesAnInputAndAnExistingFile) {
  // Found 9
  const std::string png = (dir / "a.png").string();
  {
    Image img;
    img.width = 4;
    img.height = 3;
    img.channels = 3;
    img.pixels.assign(36, 100);
    write_png(png, img);
  }
  const std::string before = slurp(png);
  EXPECT_EQ(run("imgdiff a.png a.png --out a.png"), 2) << output();
  EXPECT_NE(output().find("is one of the input images"), std::string::npos) << output();
  EXPECT_EQ(run("imgdiff a.png a.png --out ./a.png --overwrite"), 2) << output();
  EXPECT_TRUE(slurp(png) == before);
  std::ofstream(dir / "d.png") << "keep";
  EXPECT_EQ(run("imgdiff a.png a.png --out d.png"), 2) << output();
  EXPECT_EQ(slurp(dir / "d.png"), "keep");
  EXPECT_EQ(run("imgdiff a.png a.png --out d.png --overwrite"), 0) << output();
  EXPECT_NE(slurp(dir / "d.png"), "keep");
}

// ---- the damped stability limit, and settled beds that really settled ---------------------------

TEST(DampedStability, HeavilyDampedContactIsRefusedAboveTheDampedLimitAndCorrectBelowIt) {
  // Found 8: with e = 0.01 the linear law failed at 1/16 of the (undamped) limit. The damped bound
  // 2 (sqrt(1 + z^2) - z) / omega is checked against the explicit scheme itself: a head-on
  // collision (normal dashpot only, z_n = alpha / 2) below it rebounds with e, a step between
  // it and the undamped bound blows up, and the World refuses such a step.
  const double e = 0.01, r = 0.0025, v = 0.5;
  const double z = alpha_for_restitution(NormalLaw::linear, e) / 2;
  EXPECT_DOUBLE_EQ(damped_step_factor(z), std::sqrt(1 + z * z) - z);
  EXPECT_DOUBLE_EQ(damped_step_factor(0), 1.0);
  EXPECT_GT(z, 4.5);  // e = 0.01 is overdamped (the clamp at F_n = 0 makes e small)
  const Material m = test::bed_material(1000, e, 0.0);
  auto collide = [&](double dt, bool unstable_ok) {
    WorldSpec<2> s = test::binary_collision(m, m, r, r, v, NormalLaw::linear);
    s.config.dt.mode = TimeStepMode::fixed;
    s.config.dt.value = dt;
    s.config.dt.allow_unstable = unstable_ok;
    World<2, double> w(s);
    bool touched = false;
    for (int k = 0; k < 200000; ++k) {
      w.step();
      const bool c = w.contact_count() > 0;
      if (touched && !c) break;
      touched = touched || c;
    }
    const auto& p = w.particles();
    return std::abs(p.v[0][w.slot_of(1)] - p.v[0][w.slot_of(0)]) / v;
  };
  WorldSpec<2> probe = test::binary_collision(m, m, r, r, v, NormalLaw::linear);
  probe.config.dt.allow_unstable = true;  // to read the limits
  const World<2, double> w0(probe);
  const std::string why = w0.limits().limit_reason;
  EXPECT_NE(why.find("damping factor"), std::string::npos) << why;
  // the World's limit is the undamped 2 sqrt(m*/k_n) times the smaller of the normal and the
  // tangential factors (z_t = z_n sqrt(3.5 / (2/7)) = 3.5 z_n for the linear law's k_t = 2/7 k_n)
  const double undamped = w0.limits().dt_limit / damped_step_factor(3.5 * z);
  const double normal_limit = undamped * damped_step_factor(z);
  EXPECT_NEAR(collide(0.9 * w0.limits().dt_limit, false), e, 0.01) << "stable below the limit";
  EXPECT_THROW(collide(0.5 * undamped, false), ParameterError) << "refused between the damped and undamped bounds";
  // what the undamped rule allowed: 1/2 and 1/16 of it (the Found item) are not the calibrated
  // collision (the explicit dashpot overshoots: F_n = k delta - eta v flips sign within a step)
  bool blew = false;
  for (const double f : {0.5, 1.0 / 16}) try {
      const double e_bad = collide(f * undamped, true);
      blew = blew || std::abs(e_bad - e) > 0.1;
      std::printf("dt = %.4g of the undamped bound (%.3g of the normal damped one): rebound %.4g (e = %.3g)\n", f,
                  f * undamped / normal_limit, e_bad, e);
    } catch (const NumericalFailure&) {
      blew = true;
    }
  EXPECT_TRUE(blew) << "inside the undamped bound the heavy dashpot is not integrated correctly";
}

TEST(DampedStability, HertzLimitIsTheRayleighTimeTimesTheDampingFactorAndCollidesCorrectlyBelowIt) {
  // What to build: the damped limit for both laws. For Hertz the undamped limit is t_R; with
  // e = 0.01 the World's limit is t_R times the smaller damping factor (normal z_n = alpha / 2, or
  // the tangential one), a head-on collision at 0.9 of it rebounds within 10 % of the calibrated
  // e, and 1.5 times it is refused.
  const double r = 0.0025, v = 0.5;
  for (const double e : {0.5, 0.01}) {
    SCOPED_TRACE("e = " + std::to_string(e));
    const double zn = alpha_for_restitution(NormalLaw::hertz, e) / 2;
    const Material m = test::bed_material(1000, e, 0.0);
    WorldSpec<2> probe = test::binary_collision(m, m, r, r, v, NormalLaw::hertz);
    probe.config.dt.allow_unstable = true;
    const World<2, double> w0(probe);
    const double factor = w0.limits().dt_limit / w0.limits().rayleigh_min;
    EXPECT_LE(factor, damped_step_factor(zn) * (1 + 1e-12)) << w0.limits().limit_reason;
    EXPECT_LT(factor, 1.0);
    EXPECT_NE(w0.limits().limit_reason.find("damping factor"), std::string::npos) << w0.limits().limit_reason;
    WorldSpec<2> s = test::binary_collision(m, m, r, r, v, NormalLaw::hertz);
    s.config.dt.mode = TimeStepMode::fixed;
    s.config.dt.value = 0.9 * w0.limits().dt_limit;
    World<2, double> w(s);
    bool touched = false;
    for (int k = 0; k < 200000; ++k) {
      w.step();
      const bool c = w.contact_count() > 0;
      if (touched && !c) break;
      touched = touched || c;
    }
    ASSERT_TRUE(touched);
    const auto& p = w.particles();
    // stable: no energy made, the rebound within 10 % of e (the step is coarse: 0.9 of the limit)
    EXPECT_NEAR(std::abs(p.v[0][w.slot_of(1)] - p.v[0][w.slot_of(0)]) / v, e, 0.1 * e) << "stable below the limit";
    s.config.dt.value = 1.5 * w0.limits().dt_limit;
    EXPECT_THROW((World<2, double>(s)), ParameterError) << "refused above the damped limit";
  }
}

TEST(SettledBed, NotSettledBeforeItFellAndMoved) {
  // Found 4: "settled in 6 steps" with check_interval = 5e-6: the lattice had not started falling
  BedGenSpec g;
  g.count = 60;
  g.width = 0.03;
  WorldSpec<2> s;
  s.materials = {test::bed_material(490), test::bed_material(490)};
  s.particles = generate_bed(g);
  s.walls = box_walls(g.width, 0.0, 1);
  s.config.background_damping = 50;
  World<2, double> w(s);
  SettleControl c;
  c.min_time = 0.02;
  c.require_motion = true;
  const SettleReport r = settle(w, 1e-4, 5, 2000, {}, c);
  EXPECT_FALSE(r.settled) << "at rest on the lattice after " << r.steps << " steps is not settled";
  World<2, double> w2(s);
  const SettleReport r2 = settle(w2, 1e-4, 5, 5, {}, {});
  EXPECT_TRUE(r2.settled) << "without the rule, the old criterion called it settled (the Found item)";
}

}  // namespace
}  // namespace qs
