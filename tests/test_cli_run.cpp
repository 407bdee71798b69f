// The command line end to end: a quick run, kill -9 and read what it wrote, Ctrl-C and resume,
// resume equal to an uninterrupted run, refusal to overwrite; pictures live and replayed; a build
// without GL (-DQS_WITH_GL=OFF): pictures refused before anything runs, everything else working.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "app/experiment.h"
#include "app/h5md.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

struct CliFixture : ::testing::Test {
  fs::path dir;
  std::string scene;

  void SetUp() override {
    dir = fs::temp_directory_path() / ("qs-cli-" + std::to_string(getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    scene = (dir / "tiny.toml").string();
    // 150 particles, bed 10x softer than the paper's (a larger step), long enough to be killed
    std::ofstream(scene) << "name = \"tiny\"\n"
                            "[bed]\ncount = 150\nwidth = 0.04\n"
                            "[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
                            "[settle]\nspeed = 1e-3\nmax_time = 1.0\ncache = \""
                         << (dir / "beds").string()
                         << "\"\n"
                            "[run]\nmax_time = 0.3\n"
                            "[output]\nframe_interval = 2e-3\nkinematics_interval = 2e-4\nflush_interval = 0.02\n"
                            "checkpoint_interval = 0.01\n"
                            "[render]\nwidth = 160\nheight = 120\n"
                         << (QS_WITH_GL ? "" : "enabled = false\n");  // without GL: data only
    ASSERT_EQ(run("bed " + scene), 0) << "bed preparation";
  }
  void TearDown() override { fs::remove_all(dir); }

  int run(const std::string& args) { return shell(std::string(QS_BINARY) + " " + args); }
  // any command line; its stdout and stderr go where output() reads them
  int shell(const std::string& command) {
    const std::string cmd = command + " > " + (dir / "stdout.txt").string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() {
    std::ifstream in(dir / "stdout.txt");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // starts `quicksand run ...` in the background
  pid_t spawn(const std::vector<std::string>& args) {
    const pid_t pid = fork();
    if (pid == 0) {
      std::vector<char*> argv;
      std::string bin = QS_BINARY;
      argv.push_back(bin.data());
      std::vector<std::string> a = args;
      for (auto& s : a) argv.push_back(s.data());
      argv.push_back(nullptr);
      freopen("/dev/null", "w", stdout);
      execv(QS_BINARY, argv.data());
      _exit(127);
    }
    return pid;
  }
  // waits until the run's file holds at least `frames` flushed frames
  bool wait_frames(const fs::path& h5, std::int64_t frames) {
    for (int k = 0; k < 3000; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (!fs::exists(h5)) continue;
      try {
        if (H5mdReader(h5.string()).counts().frames >= frames) return true;
      } catch (const std::exception&) {
        // not yet readable (being created)
      }
    }
    return false;
  }
};

TEST_F(CliFixture, KilledRunLeavesAReadableFileAndResumesToTheUninterruptedResult) {
  // the reference: uninterrupted
  ASSERT_EQ(run("run " + scene + " -q -o " + (dir / "whole").string()), 0) << output();
  const H5mdReader whole((dir / "whole" / "run.h5").string());
  const auto wc = whole.counts();
  ASSERT_GT(wc.frames, 20);

  // kill -9 in the middle
  const fs::path out = dir / "killed";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string()});
  ASSERT_TRUE(wait_frames(out / "run.h5", 8));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st));
  {
    const H5mdReader r((out / "run.h5").string());
    const auto c = r.counts();
    EXPECT_GE(c.frames, 8);
    EXPECT_LT(c.frames, wc.frames) << "killed before the end";
    EXPECT_TRUE(r.result().empty());
    // every flushed frame is whole and equal to the uninterrupted run's
    for (std::int64_t k = 0; k < c.frames; ++k) {
      const Frame a = r.frame(k), b = whole.frame(k);
      ASSERT_EQ(a.x, b.x) << "frame " << k;
      ASSERT_EQ(a.vy, b.vy) << "frame " << k;
    }
  }
  ASSERT_EQ(run("info " + (out / "run.h5").string()), 0);
  EXPECT_NE(output().find("did not finish"), std::string::npos) << output();

  // resume from the last checkpoint: the same file, ending as the uninterrupted run
  ASSERT_EQ(run("run -q --resume " + out.string()), 0) << output();
  const H5mdReader r((out / "run.h5").string());
  EXPECT_EQ(r.counts(), wc);
  const Frame a = r.frame(wc.frames - 1), b = whole.frame(wc.frames - 1);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.vx, b.vx);
  const auto sa = r.samples(), sb = whole.samples();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) ASSERT_EQ(sa[i].depth, sb[i].depth) << i;
  EXPECT_FALSE(r.result().empty());
}

// the value of key `k` in /result ("" when absent)
std::string result_value(const H5mdReader& r, const std::string& k) {
  for (const auto& [key, v] : r.result())
    if (key == k) return v;
  return {};
}

// the "state hash 0123..." the run command prints at its end ("" when absent)
std::string printed_hash(const std::string& out) {
  const auto at = out.rfind("state hash ");
  return at == std::string::npos ? std::string() : out.substr(at + 11, 16);
}

TEST_F(CliFixture, CtrlCEndsCleanlyAndResumesBitwiseAsTheUninterruptedRun) {
  ASSERT_EQ(run("run " + scene + " -q -o " + (dir / "whole").string()), 0) << output();
  const H5mdReader whole((dir / "whole" / "run.h5").string());
  const auto wc = whole.counts();
  const fs::path out = dir / "interrupted";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string()});
  ASSERT_TRUE(wait_frames(out / "run.h5", 5));
  kill(pid, SIGINT);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 130);
  {
    const H5mdReader r((out / "run.h5").string());
    EXPECT_GE(r.counts().frames, 5);
    EXPECT_LT(r.counts().frames, wc.frames) << "interrupted before the end";
    EXPECT_EQ(result_value(r, "interrupted"), "true") << "the result says the run was interrupted";
  }
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
  ASSERT_EQ(run("run -q --resume " + out.string()), 0) << output();
  // the resumed file equals the uninterrupted one: counts, every sample, the last frame, the
  // final state (hash over positions, velocities, spins and every contact history)
  const H5mdReader r((out / "run.h5").string());
  EXPECT_EQ(r.counts(), wc);
  const auto sa = r.samples(), sb = whole.samples();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    ASSERT_EQ(sa[i].depth, sb[i].depth) << i;
    ASSERT_EQ(sa[i].velocity, sb[i].velocity) << i;
    ASSERT_EQ(sa[i].force, sb[i].force) << i;
  }
  for (std::int64_t k : {std::int64_t{0}, wc.frames / 2, wc.frames - 1}) {
    const Frame a = r.frame(k), b = whole.frame(k);
    EXPECT_EQ(a.x, b.x) << k;
    EXPECT_EQ(a.vy, b.vy) << k;
    EXPECT_EQ(a.w, b.w) << k;
    ASSERT_EQ(a.contacts.size(), b.contacts.size()) << k;
  }
  const std::string h = result_value(whole, "state_hash");
  EXPECT_EQ(h.size(), 16u);
  EXPECT_EQ(result_value(r, "state_hash"), h) << "resumed after Ctrl-C, the final state differs";
  EXPECT_EQ(result_value(r, "interrupted"), "false");
}

// --resume --again: a finished run re-run from its last checkpoint to its end (how a run made by an
// earlier version gets this version's stop rules and classifier), bitwise the same here, where the
// rules did not change; without --again a finished run is left alone; --again alone is refused.
TEST_F(CliFixture, AgainReRunsAFinishedRunsEndFromItsLastCheckpointBitwise) {
  const fs::path out = dir / "again";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() + " --set render.enabled=false"), 0) << output();
  ASSERT_TRUE(fs::exists(out / "checkpoint.bin"));
  H5mdCounts c0;
  std::vector<KinematicsSample> s0;
  std::string h0, regime0;
  {  // closed before the next run opens the file (HDF5 locks an open file)
    const H5mdReader first((out / "run.h5").string());
    c0 = first.counts();
    s0 = first.samples();
    h0 = result_value(first, "state_hash"), regime0 = result_value(first, "regime");
  }
  ASSERT_EQ(h0.size(), 16u);
  const auto t0 = fs::last_write_time(out / "run.h5");

  ASSERT_EQ(run("run -q --resume " + out.string()), 0) << output();
  EXPECT_NE(output().find("nothing to resume (--again re-runs its end)"), std::string::npos) << output();
  EXPECT_EQ(fs::last_write_time(out / "run.h5"), t0) << "a finished run was touched without --again";

  // a result that says otherwise is replaced by the re-run's own
  H5mdWriter::write_result((out / "run.h5").string(), {{"regime", "tampered"}});
  ASSERT_EQ(run("run -q --resume " + out.string() + " --again"), 0) << output();
  const H5mdReader again((out / "run.h5").string());
  EXPECT_EQ(result_value(again, "outcome"), "finished");
  EXPECT_EQ(again.counts(), c0);
  const auto s1 = again.samples();
  ASSERT_EQ(s1.size(), s0.size());
  for (std::size_t i = 0; i < s0.size(); ++i) ASSERT_EQ(s1[i].depth, s0[i].depth) << i;
  EXPECT_EQ(result_value(again, "state_hash"), h0) << "the re-run end differs";
  EXPECT_EQ(result_value(again, "regime"), regime0);

  EXPECT_EQ(run("run " + scene + " -q --again -o " + (dir / "again2").string()), 2) << output();
  EXPECT_NE(output().find("--again goes with --resume DIR"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "again2"));
}

// Writing output never changes the physics, with the real writers: every output on (HDF5 frames
// and contacts, checkpoints, PNG frames drawn on the render thread, plot, MP4 if ffmpeg) against
// --no-output: the same final state hash.
TEST_F(CliFixture, OutputOnAndOffEndInTheSameStateWithTheRealWriterAndRenderThread) {
  ASSERT_EQ(run("run " + scene + " -o " + (dir / "all").string() + " --set run.max_time=0.03"), 0) << output();
  const std::string loud = output();
  ASSERT_EQ(run("run " + scene + " --no-output --set run.max_time=0.03"), 0) << output();
  const std::string quiet = output();
  ASSERT_EQ(printed_hash(loud).size(), 16u) << loud;
  EXPECT_EQ(printed_hash(loud), printed_hash(quiet)) << "output on and off end in different states";
  EXPECT_EQ(result_value(H5mdReader((dir / "all" / "run.h5").string()), "state_hash"), printed_hash(loud));
  if (QS_WITH_GL) {
    EXPECT_NE(loud.find("on the render thread"), std::string::npos) << loud;
    std::int64_t pngs = 0;
    for (const auto& e : fs::directory_iterator(dir / "all" / "frames")) pngs += e.path().extension() == ".png";
    EXPECT_EQ(pngs, H5mdReader((dir / "all" / "run.h5").string()).counts().frames) << "a PNG per frame";
  }
}

// A step over the stability limit: refused at set-up (exit 2, naming the limit); accepted on
// purpose with time.allow_unstable, the run stops with exit 3 naming step, particle and cause.
TEST_F(CliFixture, AStepOverTheLimitIsRefusedOrStopsWithExit3NamingTheCause) {
  const std::string over = " --no-output --set time.rule=fixed --set time.dt=5e-5";
  EXPECT_EQ(run("run " + scene + over), 2) << output();
  EXPECT_NE(output().find("above the stability limit"), std::string::npos) << output();
  EXPECT_EQ(run("run " + scene + over + " --set time.allow_unstable=true"), 3) << output();
  const std::string o = output();
  EXPECT_NE(o.find("numerical failure"), std::string::npos) << o;
  EXPECT_NE(o.find("step "), std::string::npos) << o;
  EXPECT_NE(o.find("particle "), std::string::npos) << o;
  EXPECT_NE(o.find("likely cause: time step too large"), std::string::npos) << o;
}

// A kill -9 while a checkpoint is being written leaves the previous checkpoint usable: with a
// checkpoint every 1e-4 s of simulated time (about every 35 steps, so the run spends a good part
// of its time writing them), killed at five moments, each resume ends as the uninterrupted run.
TEST_F(CliFixture, AKillDuringACheckpointWriteLeavesThePreviousOneUsable) {
  const std::string often = " --set output.checkpoint_interval=1e-4 --set render.enabled=false --set run.max_time=0.04";
  ASSERT_EQ(run("run " + scene + " -q -o " + (dir / "whole").string() + often), 0) << output();
  const std::string h = result_value(H5mdReader((dir / "whole" / "run.h5").string()), "state_hash");
  ASSERT_EQ(h.size(), 16u);
  for (int k = 0; k < 5; ++k) {
    const fs::path out = dir / ("killed" + std::to_string(k));
    std::vector<std::string> args = {"run", scene, "-q", "-o", out.string()};
    for (const char* a :
         {"--set", "output.checkpoint_interval=1e-4", "--set", "render.enabled=false", "--set", "run.max_time=0.04"})
      args.emplace_back(a);
    const pid_t pid = spawn(args);
    for (int i = 0; i < 2000 && !fs::exists(out / "checkpoint.bin"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(7 * k + 3));
    kill(pid, SIGKILL);
    int st = 0;
    waitpid(pid, &st, 0);
    if (!WIFSIGNALED(st)) continue;  // it finished first: nothing to resume
    ASSERT_EQ(run("run -q --resume " + out.string()), 0) << "kill " << k << ": " << output();
    EXPECT_EQ(result_value(H5mdReader((out / "run.h5").string()), "state_hash"), h) << "kill " << k;
  }
}

// The run.h5 of a real run, whole and killed, read by h5py as a SWMR reader (tests/check_run_h5.py):
// units, /parameters, /result, and the contact table against the frame's own forces.
TEST_F(CliFixture, RealRunFilesWholeAndKilledCheckWithH5py) {
  std::string py;
  for (const char* cand : {"python3", "/usr/bin/python3"})
    if (py.empty() && std::system((std::string(cand) + " -c 'import h5py, numpy' > /dev/null 2>&1").c_str()) == 0)
      py = cand;
  if (py.empty()) GTEST_SKIP() << "python3-h5py is not installed";
  const std::string check = py + " " + std::string(QS_SOURCE_DIR) + "/tests/check_run_h5.py ";
  // samples at the frames' steps, so that every frame's contacts can be summed against a sample
  const std::string same = " --set render.enabled=false --set output.kinematics_interval=2e-3";
  ASSERT_EQ(run("run " + scene + " -q -o " + (dir / "whole").string() + same), 0) << output();
  EXPECT_EQ(shell(check + (dir / "whole" / "run.h5").string() + " whole"), 0) << output();
  std::printf("%s", output().c_str());
  std::fflush(stdout);
  const fs::path out = dir / "killed";
  const pid_t pid = spawn({"run", scene, "-q", "-o", out.string(), "--set", "render.enabled=false", "--set",
                           "output.kinematics_interval=2e-3"});
  ASSERT_TRUE(wait_frames(out / "run.h5", 6));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "killed before the end";
  EXPECT_EQ(shell(check + (out / "run.h5").string() + " killed"), 0) << output();
  std::printf("%s", output().c_str());
}

TEST_F(CliFixture, ExistingOutputFolderIsRefused) {
  const fs::path out = dir / "once";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  const auto size = fs::file_size(out / "run.h5");
  EXPECT_EQ(run("run " + scene + " -q -o " + out.string() + " --set run.max_time=0.01"), 2);
  EXPECT_NE(output().find("exists; refusing to overwrite"), std::string::npos) << output();
  EXPECT_EQ(fs::file_size(out / "run.h5"), size) << "nothing was touched";
  EXPECT_EQ(run("run " + scene + " -q -o " + out.string() + " --overwrite --set run.max_time=0.01"), 0) << output();
}

TEST_F(CliFixture, ExportWritesLammpsDumps) {
  const fs::path out = dir / "exp";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  ASSERT_EQ(run("export " + (out / "run.h5").string() + " --format lammps-dump"), 0) << output();
  EXPECT_TRUE(fs::exists(out / "run.dump"));
  EXPECT_TRUE(fs::exists(out / "run.contacts.dump"));
  EXPECT_EQ(run("export " + (out / "run.h5").string() + " --format xyz"), 2);
}

}  // namespace
}  // namespace qs

namespace qs {
namespace {

TEST_F(CliFixture, LiveFramesEqualFramesReRenderedFromTheFile) {
  if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
  const fs::path out = dir / "live";
  ASSERT_EQ(run("run " + scene + " -o " + out.string() + " --set run.max_time=0.02"), 0) << output();
  EXPECT_NE(output().find("on the render thread"), std::string::npos) << output();
  const auto frames = H5mdReader((out / "run.h5").string()).counts().frames;
  ASSERT_GT(frames, 5);
  ASSERT_EQ(run("render " + (out / "run.h5").string() + " --width 160 --height 120 -o " + (dir / "replay").string()), 0)
      << output();
  for (std::int64_t k = 0; k < frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(k));
    ASSERT_EQ(
        run("imgdiff " + (out / "frames" / name).string() + " " + (dir / "replay" / name).string() + " --threshold 0"),
        0)
        << "frame " << k << ": " << output();
  }
}

// A fixed colour range (render.color_range = [lo, hi]) is drawn by the live renderer itself (no redraw
// at the end), and equals the replay with --color-range; the default (auto, speed) redraws the frames
// with one range for the run, 0 .. the intruder's peak speed, which the replay computes the same way.
TEST_F(CliFixture, ColourRangeIsFixedForTheWholeRunLiveAndReplayed) {
  if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
  const fs::path fixed = dir / "fixed", autor = dir / "auto";
  ASSERT_EQ(
      run("run " + scene + " -o " + fixed.string() + " --set run.max_time=0.01 --set 'render.color_range=[0, 0.05]'"),
      0)
      << output();
  EXPECT_EQ(output().find("redrew"), std::string::npos) << output();
  ASSERT_EQ(run("run " + scene + " -o " + autor.string() + " --set run.max_time=0.01"), 0) << output();
  EXPECT_NE(output().find("redrew"), std::string::npos) << output();
  EXPECT_NE(output().find("speed 0 .. "), std::string::npos) << output();
  const auto frames = H5mdReader((fixed / "run.h5").string()).counts().frames;
  ASSERT_GT(frames, 2);
  ASSERT_EQ(run("render " + (fixed / "run.h5").string() + " --width 160 --height 120 --color-range 0,0.05 -o " +
                (dir / "replay-fixed").string()),
            0)
      << output();
  ASSERT_EQ(
      run("render " + (autor / "run.h5").string() + " --width 160 --height 120 -o " + (dir / "replay-auto").string()),
      0)
      << output();
  bool any_differs = false;
  for (std::int64_t k = 0; k < frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(k));
    EXPECT_EQ(run("imgdiff " + (fixed / "frames" / name).string() + " " + (dir / "replay-fixed" / name).string() +
                  " --threshold 0"),
              0)
        << "fixed range, frame " << k << ": " << output();
    EXPECT_EQ(run("imgdiff " + (autor / "frames" / name).string() + " " + (dir / "replay-auto" / name).string() +
                  " --threshold 0"),
              0)
        << "auto range, frame " << k << ": " << output();
    any_differs = any_differs || run("imgdiff " + (fixed / "frames" / name).string() + " " +
                                     (autor / "frames" / name).string() + " --threshold 0") == 1;
  }
  EXPECT_TRUE(any_differs) << "the range changes the colours";
  // bad ranges are refused, naming the key
  EXPECT_EQ(run("run " + scene + " -q --no-output --set 'render.color_range=[0.5, 0.1]'"), 2);
  EXPECT_NE(output().find("render.color_range"), std::string::npos) << output();
}

TEST_F(CliFixture, RenderReplaysTheFramesOfAResultFile) {
  if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
  const fs::path out = dir / "rnd";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  const auto frames = H5mdReader((out / "run.h5").string()).counts().frames;
  ASSERT_EQ(run("render " + (out / "run.h5").string() + " --width 320 --height 240 -o " + (dir / "osm").string()), 0)
      << output();
  std::int64_t pngs = 0;
  for (const auto& e : fs::directory_iterator(dir / "osm")) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, frames);
  // the same frames with the other backend are identical pixel for pixel
  ASSERT_EQ(
      run("render " + (out / "run.h5").string() + " --width 320 --height 240 --gl egl -o " + (dir / "egl").string()), 0)
      << output();
  EXPECT_EQ(run("imgdiff " + (dir / "osm" / "frame_000001.png").string() + " " +
                (dir / "egl" / "frame_000001.png").string() + " --threshold 0"),
            0)
      << output();
  // a non-empty output folder is refused
  EXPECT_EQ(run("render " + (out / "run.h5").string() + " --width 320 --height 240 -o " + (dir / "osm").string()), 2);
}

}  // namespace
}  // namespace qs

namespace qs {
namespace {

TEST_F(CliFixture, RunEndsWithTheKinematicsPlotAndAnMp4WhenFfmpegExists) {
  if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
  const fs::path out = dir / "movie";
  ASSERT_EQ(run("run " + scene + " -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  EXPECT_TRUE(fs::exists(out / "kinematics.png"));
  const bool ffmpeg = std::system("command -v ffmpeg > /dev/null 2>&1") == 0;
  const bool ffprobe = std::system("command -v ffprobe > /dev/null 2>&1") == 0;
  if (!ffmpeg) {
    EXPECT_NE(output().find("no MP4: ffmpeg is not installed"), std::string::npos) << output();
    // CI installs ffmpeg (setup.sh --clients): there the MP4 must be checked, not skipped
    const char* ci = std::getenv("CI");
    if (ci != nullptr && *ci != '\0') FAIL() << "CI is set but ffmpeg is not installed (setup.sh --clients)";
    GTEST_SKIP() << "ffmpeg is not installed: the MP4 is optional";
  }
  ASSERT_TRUE(fs::exists(out / "run.mp4")) << output();
  ASSERT_TRUE(ffprobe) << "ffmpeg without ffprobe";
  std::int64_t pngs = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) pngs += e.path().extension() == ".png";
  ASSERT_GT(pngs, 3);
  // the real client reads the video back: codec, size and every frame decoded
  ASSERT_EQ(shell("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                  "stream=codec_name,width,height,pix_fmt,nb_read_frames -of default=noprint_wrappers=1 " +
                  (out / "run.mp4").string()),
            0)
      << output();
  const std::string probe = output();
  std::printf("[measured] ffprobe of run.mp4 (%lld PNG frames):\n%s", static_cast<long long>(pngs), probe.c_str());
  EXPECT_NE(probe.find("codec_name=h264"), std::string::npos) << probe;
  EXPECT_NE(probe.find("width=160"), std::string::npos) << probe;
  EXPECT_NE(probe.find("height=120"), std::string::npos) << probe;
  EXPECT_NE(probe.find("pix_fmt=yuv420p"), std::string::npos) << probe;
  EXPECT_NE(probe.find("nb_read_frames=" + std::to_string(pngs) + "\n"), std::string::npos)
      << "one video frame per PNG frame: " << probe;
}

}  // namespace
}  // namespace qs

namespace qs {
namespace {

TEST_F(CliFixture, OriginLayerColouringIsTheSameLiveAndReplayed) {
  if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
  const fs::path out = dir / "layer";
  ASSERT_EQ(run("run " + scene + " -o " + out.string() + " --set run.max_time=0.01 --set render.color_by=layer"), 0)
      << output();
  ASSERT_EQ(run("render " + (out / "run.h5").string() + " --width 160 --height 120 --color-by layer -o " +
                (dir / "replay").string()),
            0)
      << output();
  EXPECT_EQ(run("imgdiff " + (out / "frames" / "frame_000002.png").string() + " " +
                (dir / "replay" / "frame_000002.png").string() + " --threshold 0"),
            0)
      << output();
}

// A fixed chain force scale (render.chain_force / --chain-force) and the chain legend, at a size
// where the legend has room: live and replayed frames are the same pixel for pixel.
TEST_F(CliFixture, FixedChainScaleAndLegendAreTheSameLiveAndReplayed) {
  if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
  const fs::path out = dir / "fixed";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() +
                " --set run.max_time=0.006 --set render.width=640 --set render.height=360"
                " --set render.chain_force=2e-3 --set render.chain_threshold=0.5"),
            0)
      << output();
  ASSERT_EQ(run("render " + (out / "run.h5").string() +
                " --width 640 --height 360 --chain-force 2e-3 --chain-threshold 0.5 -o " + (dir / "replay").string()),
            0)
      << output();
  const auto frames = H5mdReader((out / "run.h5").string()).counts().frames;
  ASSERT_GE(frames, 3);
  for (std::int64_t k = 0; k < frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(k));
    ASSERT_EQ(
        run("imgdiff " + (out / "frames" / name).string() + " " + (dir / "replay" / name).string() + " --threshold 0"),
        0)
        << "frame " << k << ": " << output();
  }
  // the replay at the per-frame scale differs (the chains and the legend change)
  ASSERT_EQ(run("render " + (out / "run.h5").string() + " --width 640 --height 360 --chain-threshold 0.5 --last 0 -o " +
                (dir / "per-frame").string()),
            0)
      << output();
  EXPECT_EQ(run("imgdiff " + (out / "frames" / "frame_000000.png").string() + " " +
                (dir / "per-frame" / "frame_000000.png").string() + " --threshold 0"),
            1)
      << output();
  // refused values, before anything is drawn or written
  EXPECT_EQ(run("render " + (out / "run.h5").string() + " --chain-force -1 -o " + (dir / "bad").string()), 2);
  EXPECT_NE(output().find("chain_force = -1"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "bad"));
  EXPECT_EQ(run("run " + scene + " -q --no-output --set render.chain_force=-2"), 2);
  EXPECT_NE(output().find("key 'render.chain_force' = -2 is out of range"), std::string::npos) << output();
}

TEST_F(CliFixture, VersionSaysWhetherGlIsBuiltIn) {
  ASSERT_EQ(run("--version"), 0) << output();
  EXPECT_NE(output().find("quicksand "), std::string::npos) << output();
  EXPECT_NE(output().find(QS_WITH_GL ? "GL: OSMesa and EGL" : "GL: none, built with -DQS_WITH_GL=OFF"),
            std::string::npos)
      << output();
}

// -DQS_WITH_GL=OFF: `run` with pictures, `render` and `plot` refuse with exit code 2 before
// anything is run or written; run without pictures, info, export, bed, bench, imgdiff and keys work.
TEST_F(CliFixture, WithoutGlPicturesAreRefusedBeforeAnythingRunsAndDataWorks) {
  if (QS_WITH_GL) GTEST_SKIP() << "built with GL (-DQS_WITH_GL=ON): pictures are available";
  const std::string no_gl = "quicksand was built without GL (-DQS_WITH_GL=OFF): pictures are not available";
  // run with rendering on: refused before the bed is prepared (a new cache stays unmade) or the
  // output folder made
  const fs::path pics = dir / "pics";
  EXPECT_EQ(run("run " + scene + " -q -o " + pics.string() +
                " --set render.enabled=true --set settle.cache=" + (dir / "fresh-beds").string()),
            2);
  EXPECT_NE(output().find(no_gl), std::string::npos) << output();
  EXPECT_NE(output().find("set render.enabled = false"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(pics));
  EXPECT_FALSE(fs::exists(dir / "fresh-beds"));
  // ... but without output it runs (nothing would be drawn)
  EXPECT_EQ(run("run " + scene + " -q --no-output --set render.enabled=true --set run.max_time=0.002"), 0) << output();

  // data only: run, info, export
  const fs::path out = dir / "data";
  ASSERT_EQ(run("run " + scene + " -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  EXPECT_TRUE(fs::exists(out / "run.h5"));
  EXPECT_FALSE(fs::exists(out / "frames"));
  EXPECT_FALSE(fs::exists(out / "kinematics.png"));
  EXPECT_EQ(output().find("render thread"), std::string::npos) << output();
  ASSERT_EQ(run("info " + (out / "run.h5").string()), 0) << output();
  EXPECT_NE(output().find("result regime"), std::string::npos) << output();
  ASSERT_EQ(run("export " + (out / "run.h5").string() + " --format lammps-dump"), 0) << output();
  EXPECT_TRUE(fs::exists(out / "run.dump"));
  EXPECT_TRUE(fs::exists(out / "run.contacts.dump"));

  // render and plot: refused, nothing written
  EXPECT_EQ(run("render " + (out / "run.h5").string() + " -o " + (dir / "replay").string()), 2);
  EXPECT_NE(output().find(no_gl), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "replay"));
  EXPECT_EQ(run("plot " + (out / "run.h5").string() + " -o " + (dir / "plots" / "k.png").string()), 2);
  EXPECT_NE(output().find(no_gl), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "plots"));
  // --resume of a run with pictures: refused the same way, naming its scene.toml
  {
    std::ifstream in(out / "scene.toml");
    std::string toml(std::istreambuf_iterator<char>(in), {});
    const auto at = toml.find("render.enabled = false");
    ASSERT_NE(at, std::string::npos) << toml;
    toml.replace(at, 22, "render.enabled = true");
    std::ofstream(out / "scene.toml") << toml;
    EXPECT_EQ(run("run -q --resume " + out.string()), 2);
    EXPECT_NE(output().find("set render.enabled = false in " + (out / "scene.toml").string()), std::string::npos)
        << output();
  }

  // bed, bench, imgdiff, keys
  EXPECT_EQ(run("bed " + scene), 0) << output();
  EXPECT_EQ(run("bench --bed " + std::string(QS_SOURCE_DIR) + "/examples/beds/bed8k_settled.data --steps 5 --repeat 1"),
            0)
      << output();
  EXPECT_NE(output().find("particle_steps_per_s"), std::string::npos) << output();
  const std::string golden = std::string(QS_SOURCE_DIR) + "/tests/golden/frame_small.png";
  EXPECT_EQ(run("imgdiff " + golden + " " + golden), 0) << output();
  ASSERT_EQ(run("keys"), 0) << output();
  EXPECT_NE(output().find("render.chain_force"), std::string::npos) << output();

  // and the binary has no GL library to load
  EXPECT_NE(std::system(("ldd " + std::string(QS_BINARY) + " | grep -qi 'osmesa\\|libegl\\|libgl\\.'").c_str()), 0)
      << "the binary links a GL library";
}

}  // namespace
}  // namespace qs

namespace qs {
namespace {

// A heavy intruder reaches the floor: the run stops there (less than one grain left under it),
// cleanly, before the grain trapped below is crushed into the floor.
TEST_F(CliFixture, AHeavyIntruderStopsAtTheFloor) {
  const fs::path out = dir / "heavy";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() +
                " --set intruder.psi=2000 --set run.max_time=1.0 --set render.enabled=false"),
            0)
      << output();
  ASSERT_EQ(run("info " + (out / "run.h5").string()), 0) << output();
  const std::string info = output();
  EXPECT_NE(info.find("result reached_bottom = true"), std::string::npos) << info;
  EXPECT_NE(info.find("result arrested = false"), std::string::npos) << info;
  const auto samples = H5mdReader((out / "run.h5").string()).samples();
  ASSERT_FALSE(samples.empty());
  const RunMeta m = H5mdReader((out / "run.h5").string()).meta();
  // the last sample is within one largest grain (5.5 mm) of the floor (depth H = z_surface)
  EXPECT_GT(samples.back().depth, m.z_surface - 0.0055 - 0.002) << "stopped early";
  EXPECT_LT(samples.back().depth, m.z_surface) << "the intruder went through the floor";
}

// The floor impact: a heavy intruder on a softened bed squeezes the last grains against the floor
// past the overlap guard (as every "crushed" case of the 8k map did, 9-15 mm above the floor). The
// run was sound until then, so it ends at the floor with its regime (exit 0) and the reason names
// the impact; a crush higher up (softer still) stays a numerical failure (exit 3).
TEST_F(CliFixture, AFloorImpactThatSqueezesTheLastGrainsEndsTheRunAtTheFloorWithItsRegime) {
  const fs::path out = dir / "impact";
  ASSERT_EQ(run("run " + scene + " -q -o " + out.string() +
                " --set intruder.psi=2000 --set run.max_time=1.0 --set numerics.stiffness_scale=0.1"
                " --set render.enabled=false"),
            0)
      << output();
  ASSERT_EQ(run("info " + (out / "run.h5").string()), 0) << output();
  const std::string info = output();
  EXPECT_NE(info.find("result outcome = finished"), std::string::npos) << info;
  EXPECT_NE(info.find("result reached_bottom = true"), std::string::npos) << info;
  // a regime of a run that reached the floor (this one slows by about 11 % in the floor zone of
  // the 97 mm bed: decelerating)
  EXPECT_TRUE(info.find("result regime = accelerating") != std::string::npos ||
              info.find("result regime = terminal-velocity") != std::string::npos ||
              info.find("result regime = decelerating") != std::string::npos)
      << info;
  EXPECT_NE(info.find("; the run stopped at the floor impact: step "), std::string::npos) << info;
  EXPECT_NE(info.find("of the smaller radius (limit max_overlap_fraction = 0.05)"), std::string::npos) << info;
  const H5mdReader r((out / "run.h5").string());
  const auto samples = r.samples();
  ASSERT_FALSE(samples.empty());
  const double zone = 0.005 + 3 * 0.0055;  // the floor zone: R + 3 of the largest grains, 21.5 mm
  EXPECT_GT(samples.back().depth, r.meta().z_surface - zone) << "stopped above the floor zone";

  const fs::path crushed = dir / "crushed";  // softer: a grain crushed half-way down, not at the floor
  EXPECT_EQ(run("run " + scene + " -q -o " + crushed.string() +
                " --set intruder.psi=2000 --set run.max_time=1.0 --set numerics.stiffness_scale=0.01"
                " --set render.enabled=false"),
            3)
      << output();
  EXPECT_NE(output().find("numerical failure: step "), std::string::npos) << output();
  const H5mdReader c((crushed / "run.h5").string());
  EXPECT_LT(c.samples().back().depth, c.meta().z_surface - zone);
}

}  // namespace
}  // namespace qs
