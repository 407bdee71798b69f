// Frames and movies from the command line: `quicksand render` names every PNG by its frame index
// (--first/--last/--every), makes an MP4 with the real ffmpeg (--mp4, --fps) that ffprobe reads
// back frame for frame with its index (moov) before the data (faststart), refuses --mp4 clearly
// without ffmpeg, and the render.chain_scale key draws the same live as replayed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/h5md.h"
#include "render/png.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

struct MovieFixture : ::testing::Test {
  fs::path dir, out;
  std::string scene;

  void SetUp() override {
    if (!QS_WITH_GL) GTEST_SKIP() << "built without GL (-DQS_WITH_GL=OFF): no pictures";
    dir = fs::temp_directory_path() / ("qs-movie-" + std::to_string(getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    scene = (dir / "tiny.toml").string();
    std::ofstream(scene) << "name = \"tiny\"\n"
                            "[bed]\ncount = 150\nwidth = 0.04\n"
                            "[bed.material]\nE = 3.37e8\n[wall.material]\nE = 3.37e8\n"
                            "[settle]\nspeed = 1e-3\nmax_time = 1.0\ncache = \""
                         << (dir / "beds").string()
                         << "\"\n"
                            "[run]\nmax_time = 0.02\n"
                            "[output]\nframe_interval = 2e-3\nkinematics_interval = 2e-4\n"
                            "[render]\nwidth = 160\nheight = 120\n";
    out = dir / "run";
    ASSERT_EQ(run("run " + scene + " -q -o " + out.string() + " --set render.mp4=false"), 0) << output();
  }
  void TearDown() override {
    if (!dir.empty()) fs::remove_all(dir);
  }

  int run(const std::string& args) { return shell(std::string(QS_BINARY) + " " + args); }
  int shell(const std::string& command) {
    const std::string cmd = command + " > " + (dir / "stdout.txt").string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  std::string output() {
    std::ifstream in(dir / "stdout.txt");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  std::vector<std::string> pngs(const fs::path& d) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".png") v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }
  static bool have(const char* tool) {
    return std::system((std::string("command -v ") + tool + " > /dev/null 2>&1").c_str()) == 0;
  }
  // ffmpeg is optional for users but installed in CI (setup.sh --clients): skip only outside CI
  void need_ffmpeg() {
    if (have("ffmpeg") && have("ffprobe")) return;
    const char* ci = std::getenv("CI");
    if (ci != nullptr && *ci != '\0') FAIL() << "CI is set but ffmpeg/ffprobe are not installed (setup.sh --clients)";
    GTEST_SKIP() << "ffmpeg is not installed: the MP4 is optional";
  }
};

// The top-level boxes of an MP4 file, in order ("ftyp", "moov", "mdat", ...).
std::vector<std::string> mp4_boxes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<std::string> boxes;
  while (in) {
    unsigned char h[8];
    if (!in.read(reinterpret_cast<char*>(h), 8)) break;
    std::uint64_t size = (std::uint64_t{h[0]} << 24) | (std::uint64_t{h[1]} << 16) | (std::uint64_t{h[2]} << 8) | h[3];
    std::uint64_t header = 8;
    if (size == 1) {  // 64-bit size follows
      unsigned char l[8];
      if (!in.read(reinterpret_cast<char*>(l), 8)) break;
      size = 0;
      for (unsigned char c : l) size = (size << 8) | c;
      header = 16;
    }
    boxes.emplace_back(reinterpret_cast<char*>(h + 4), 4);
    if (size < header) break;  // 0: to the end of the file
    in.seekg(static_cast<std::streamoff>(size - header), std::ios::cur);
  }
  return boxes;
}

std::int64_t index_of(const std::vector<std::string>& v, const std::string& s) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (v[k] == s) return static_cast<std::int64_t>(k);
  return -1;
}

TEST_F(MovieFixture, FrameFilesKeepTheirFrameIndex) {
  const std::string file = (out / "run.h5").string();
  ASSERT_GE(H5mdReader(file).counts().frames, 8);
  ASSERT_EQ(run("render " + file + " --width 160 --height 120 --first 4 --last 4 -o " + (dir / "one").string()), 0)
      << output();
  EXPECT_EQ(pngs(dir / "one"), std::vector<std::string>{"frame_000004.png"});
  ASSERT_EQ(run("render " + file + " --first 2 --last 6 --every 2 -o " + (dir / "some").string()), 0) << output();
  EXPECT_EQ(pngs(dir / "some"), (std::vector<std::string>{"frame_000002.png", "frame_000004.png", "frame_000006.png"}));
  // frame 4 drawn alone is frame 4 of the whole run's frames (the same picture, not frame 0)
  ASSERT_EQ(run("imgdiff " + (dir / "one" / "frame_000004.png").string() + " " +
                (out / "frames" / "frame_000004.png").string() + " --threshold 0"),
            0)
      << output();
  EXPECT_EQ(run("imgdiff " + (dir / "one" / "frame_000004.png").string() + " " +
                (out / "frames" / "frame_000000.png").string() + " --threshold 0"),
            1)
      << "frame 4 must differ from frame 0";
}

TEST_F(MovieFixture, RenderMp4HasEveryFrameAtItsRateWithTheIndexFirst) {
  need_ffmpeg();
  const std::string file = (out / "run.h5").string();
  const auto probe = [&](const fs::path& mp4) {
    EXPECT_EQ(shell("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                    "stream=codec_name,pix_fmt,r_frame_rate,nb_read_frames -of default=noprint_wrappers=1 " +
                    mp4.string()),
              0)
        << output();
    return output();
  };
  // consecutive frames 3 .. 9 (from the right start number), 10 frames/s
  ASSERT_EQ(run("render " + file + " --first 3 --last 9 --mp4 --fps 10 -o " + (dir / "a").string()), 0) << output();
  EXPECT_NE(output().find("wrote "), std::string::npos) << output();
  const fs::path a = dir / "a" / "movie.mp4";
  ASSERT_TRUE(fs::exists(a)) << output();
  std::string p = probe(a);
  std::printf("[measured] ffprobe of render --first 3 --last 9 --mp4 --fps 10:\n%s", p.c_str());
  EXPECT_NE(p.find("codec_name=h264"), std::string::npos) << p;
  EXPECT_NE(p.find("pix_fmt=yuv420p"), std::string::npos) << p;
  EXPECT_NE(p.find("r_frame_rate=10/1"), std::string::npos) << p;
  EXPECT_NE(p.find("nb_read_frames=7\n"), std::string::npos) << "frames 3 .. 9: " << p;
  const auto boxes = mp4_boxes(a);
  ASSERT_GE(index_of(boxes, "moov"), 0);
  ASSERT_GE(index_of(boxes, "mdat"), 0);
  EXPECT_LT(index_of(boxes, "moov"), index_of(boxes, "mdat")) << "faststart: the index before the data";
  // with gaps (--every 3: frames 1, 4, 7, 10) into a file named on the command line
  const fs::path b = dir / "b.mp4";
  ASSERT_EQ(
      run("render " + file + " --first 1 --last 10 --every 3 --mp4 " + b.string() + " -o " + (dir / "b").string()), 0)
      << output();
  p = probe(b);
  EXPECT_NE(p.find("nb_read_frames=4\n"), std::string::npos) << "frames 1, 4, 7, 10: " << p;
  EXPECT_NE(p.find("r_frame_rate=30/1"), std::string::npos) << "the default rate: " << p;
  // an existing MP4 is not overwritten without --overwrite
  EXPECT_EQ(run("render " + file + " --first 1 --last 2 --mp4 " + b.string() + " -o " + (dir / "c").string()), 2);
  EXPECT_NE(output().find("exists"), std::string::npos) << output();
}

TEST_F(MovieFixture, Mp4WithoutFfmpegIsAClearErrorBeforeAnythingIsWritten) {
  // a PATH without ffmpeg (the binary is given by its full path)
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  EXPECT_EQ(shell("PATH=" + bin.string() + " " + std::string(QS_BINARY) + " render " + (out / "run.h5").string() +
                  " --mp4 -o " + (dir / "nomp4").string()),
            2);
  EXPECT_NE(output().find("--mp4 needs ffmpeg"), std::string::npos) << output();
  EXPECT_FALSE(fs::exists(dir / "nomp4")) << "nothing drawn when the movie cannot be made";
}

TEST_F(MovieFixture, ChainScaleKeyIsCheckedAndDrawsTheSameLiveAndReplayed) {
  EXPECT_EQ(run("run " + scene + " -q --no-output --set render.chain_scale=fixed"), 2);
  EXPECT_NE(output().find("chain_scale"), std::string::npos) << output();
  EXPECT_EQ(run("run " + scene + " -q --no-output --set render.chain_scale=sideways"), 2);
  EXPECT_NE(output().find("lithostatic"), std::string::npos) << "names the allowed values: " << output();
  const fs::path lith = dir / "lith";
  ASSERT_EQ(run("run " + scene + " -q -o " + lith.string() +
                " --set render.mp4=false --set render.chain_scale=lithostatic --set run.max_time=0.006"),
            0)
      << output();
  ASSERT_EQ(run("render " + (lith / "run.h5").string() + " --width 160 --height 120 --chain-scale lithostatic -o " +
                (dir / "replay").string()),
            0)
      << output();
  ASSERT_EQ(run("render " + (lith / "run.h5").string() + " --width 160 --height 120 --chain-scale mean -o " +
                (dir / "mean").string()),
            0)
      << output();
  const auto frames = H5mdReader((lith / "run.h5").string()).counts().frames;
  ASSERT_GT(frames, 1);
  bool any_differs = false;
  for (std::int64_t k = 0; k < frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(k));
    EXPECT_EQ(
        run("imgdiff " + (lith / "frames" / name).string() + " " + (dir / "replay" / name).string() + " --threshold 0"),
        0)
        << "frame " << k << ": " << output();
    any_differs = any_differs || run("imgdiff " + (lith / "frames" / name).string() + " " +
                                     (dir / "mean" / name).string() + " --threshold 0") == 1;
  }
  EXPECT_TRUE(any_differs) << "the lithostatic scale draws other chains than the mean one";
}

}  // namespace
}  // namespace qs
