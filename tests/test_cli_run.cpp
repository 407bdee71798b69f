// The command line end to end: a quick run, kill -9 and read what it wrote, Ctrl-C and resume,
// resume equal to an uninterrupted run, refusal to overwrite.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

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
                            "[render]\nwidth = 160\nheight = 120\n";
    ASSERT_EQ(run("bed " + scene), 0) << "bed preparation";
  }
  void TearDown() override { fs::remove_all(dir); }

  int run(const std::string& args) {
    const std::string cmd = std::string(QS_BINARY) + " " + args + " > " + (dir / "stdout.txt").string() + " 2>&1";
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

TEST_F(CliFixture, CtrlCEndsCleanlyAndResumes) {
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
    bool interrupted = false;
    for (const auto& [k, v] : r.result()) interrupted |= k == "interrupted" && v == "true";
    EXPECT_TRUE(interrupted) << "the result says the run was interrupted";
  }
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
  ASSERT_EQ(run("run -q --resume " + out.string()), 0) << output();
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

TEST_F(CliFixture, RenderReplaysTheFramesOfAResultFile) {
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
  const fs::path out = dir / "movie";
  ASSERT_EQ(run("run " + scene + " -o " + out.string() + " --set run.max_time=0.01"), 0) << output();
  EXPECT_TRUE(fs::exists(out / "kinematics.png"));
  const bool ffmpeg = std::system("command -v ffmpeg > /dev/null 2>&1") == 0;
  if (!ffmpeg) {
    EXPECT_NE(output().find("no MP4: ffmpeg is not installed"), std::string::npos) << output();
    GTEST_SKIP() << "ffmpeg is not installed: the MP4 is optional";
  }
  EXPECT_TRUE(fs::exists(out / "run.mp4")) << output();
  EXPECT_GT(fs::file_size(out / "run.mp4"), 1000u);
}

}  // namespace
}  // namespace qs

namespace qs {
namespace {

TEST_F(CliFixture, OriginLayerColouringIsTheSameLiveAndReplayed) {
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

}  // namespace
}  // namespace qs
