// PNG reading/writing (render/png.h) and image comparison (render/imgdiff.h): round trips, every
// kind of unreadable file, libpng colour types converted to 8-bit RGB/RGBA, and the comparison
// counts checked against closed forms.
#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "render/imgdiff.h"
#include "render/png.h"
#include "sim/core.h"

namespace fs = std::filesystem;

namespace {

/// A fresh folder under the system temporary directory, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("qs_imgdiff_" + std::to_string(::getpid()) + "_" + info->test_suite_name() +
                                         "_" + info->name() + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    return names;
  }

 private:
  fs::path path_;
};

/// The message of the ParameterError `f` throws ("" and a test failure if it throws none).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const qs::ParameterError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ParameterError thrown";
  return "";
}

qs::Image gradient(int w, int h, int channels) {
  qs::Image img = qs::make_image(w, h, channels, {0, 0, 0, 255});
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.at(x, y);
      p[0] = static_cast<std::uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / (h - 1));
      p[2] = static_cast<std::uint8_t>((x + 3 * y) % 256);
      if (channels == 4) p[3] = static_cast<std::uint8_t>((7 * x + 5 * y) % 256);
    }
  }
  return img;
}

std::vector<char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::vector<char>& bytes, std::size_t n) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(n));
}

// A PNG of any colour type written with libpng directly. Plain data only: raw_png_write longjmps.
struct RawPng {
  png_uint_32 width = 0, height = 0;
  int color_type = PNG_COLOR_TYPE_GRAY, bit_depth = 8, interlace = PNG_INTERLACE_NONE;
  const png_byte* rows = nullptr;  // height rows of rowbytes packed bytes (16-bit samples big-endian)
  std::size_t rowbytes = 0;
  const png_color* palette = nullptr;
  int npalette = 0;
  const png_byte* trans_alpha = nullptr;  // palette tRNS
  int ntrans = 0;
  const png_color_16* trans_color = nullptr;  // grey / RGB tRNS
};

bool raw_png_write(std::FILE* f, const RawPng* r) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) return false;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, r->width, r->height, r->bit_depth, r->color_type, r->interlace, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  if (r->palette) png_set_PLTE(png, info, r->palette, r->npalette);
  if (r->trans_alpha || r->trans_color) png_set_tRNS(png, info, r->trans_alpha, r->ntrans, r->trans_color);
  png_write_info(png, info);
  const int passes = png_set_interlace_handling(png);
  for (int pass = 0; pass < passes; ++pass) {
    for (png_uint_32 y = 0; y < r->height; ++y) png_write_row(png, r->rows + y * r->rowbytes);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

void write_raw(const std::string& path, const RawPng& r) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr) << path;
  const bool ok = raw_png_write(f, &r);
  ASSERT_EQ(std::fclose(f), 0);
  ASSERT_TRUE(ok) << "libpng could not write " << path;
}

void expect_pixel(const qs::Image& img, int x, int y, std::vector<int> want) {
  ASSERT_EQ(static_cast<int>(want.size()), img.channels);
  const std::uint8_t* p = img.at(x, y);
  for (int k = 0; k < img.channels; ++k)
    EXPECT_EQ(p[k], want[static_cast<std::size_t>(k)]) << "pixel " << x << "," << y << " channel " << k;
}

}  // namespace

// 1. Round trips.

TEST(PngRoundTrip, RgbPixelsAndTextComeBackAndNoTempFileIsLeft) {
  TempDir dir;
  const qs::Image img = gradient(61, 37, 3);
  const qs::PngText text = {{"Software", "quicksand 0.1.0"}, {"step", "1200"}, {"time", "0.0125"}};
  const std::string path = dir.file("rgb.png");
  qs::write_png(path, img, 1, text);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"rgb.png"});  // the temporary name is gone

  const qs::Image back = qs::read_png(path);
  EXPECT_EQ(back.width, 61);
  EXPECT_EQ(back.height, 37);
  EXPECT_EQ(back.channels, 3);
  EXPECT_EQ(back.pixels.size(), 61u * 37u * 3u);
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_EQ(qs::read_png_text(path), text);
}

TEST(PngRoundTrip, RgbaAtEveryCompressionLevelAndUtf8Text) {
  TempDir dir;
  const qs::Image img = gradient(50, 40, 4);
  const qs::PngText text = {{"Software", "quicksand"}, {"Comment", "\xce\xb6 = 2, \xcf\x88 = 100"}};  // UTF-8: iTXt
  for (const int level : {0, 1, 6, 9}) {
    const std::string path = dir.file("rgba" + std::to_string(level) + ".png");
    qs::write_png(path, img, level, text);
    const qs::Image back = qs::read_png(path);
    EXPECT_EQ(back.width, 50);
    EXPECT_EQ(back.height, 40);
    EXPECT_EQ(back.channels, 4);
    EXPECT_EQ(back.pixels, img.pixels) << "level " << level;
    EXPECT_EQ(qs::read_png_text(path), text) << "level " << level;
  }
  EXPECT_EQ(dir.entries().size(), 4u);
  EXPECT_GT(fs::file_size(dir.file("rgba0.png")), fs::file_size(dir.file("rgba9.png")));
  // Overwriting an existing file replaces it.
  qs::write_png(dir.file("rgba0.png"), qs::make_image(2, 2, 3, {1, 2, 3, 0}));
  EXPECT_EQ(qs::read_png(dir.file("rgba0.png")).pixels,
            (std::vector<std::uint8_t>{1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3}));
  EXPECT_EQ(dir.entries().size(), 4u);
}

TEST(PngRoundTrip, RowZeroIsTheTop) {
  TempDir dir;
  qs::Image img = qs::make_image(4, 3, 3, {0, 255, 0, 0});  // green middle row
  for (int x = 0; x < 4; ++x) {
    img.at(x, 0)[0] = 255, img.at(x, 0)[1] = 0;  // top: red
    img.at(x, 2)[1] = 0, img.at(x, 2)[2] = 255;  // bottom: blue
  }
  const std::string path = dir.file("top.png");
  qs::write_png(path, img);
  const qs::Image back = qs::read_png(path);
  expect_pixel(back, 0, 0, {255, 0, 0});
  expect_pixel(back, 3, 1, {0, 255, 0});
  expect_pixel(back, 3, 2, {0, 0, 255});

  // And libpng itself sees the red row first in the file.
  std::FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  png_image raw{};
  raw.version = PNG_IMAGE_VERSION;
  ASSERT_NE(png_image_begin_read_from_stdio(&raw, f), 0);
  raw.format = PNG_FORMAT_RGB;
  std::vector<png_byte> buf(PNG_IMAGE_SIZE(raw));
  ASSERT_NE(png_image_finish_read(&raw, nullptr, buf.data(), 0, nullptr), 0);
  std::fclose(f);
  EXPECT_EQ(buf[0], 255);
  EXPECT_EQ(buf[1], 0);
  EXPECT_EQ(buf[2], 0);
}

TEST(PngWrite, BadArgumentsAndUnwritablePathsAreRefused) {
  TempDir dir;
  const qs::Image img = gradient(8, 8, 3);
  const std::string nowhere = dir.file("no/such/folder/x.png");
  EXPECT_NE(error_of([&] { qs::write_png(nowhere, img); }).find(nowhere + ": cannot write"), std::string::npos);
  EXPECT_NE(error_of([&] { qs::write_png(dir.file("a.png"), img, 10); }).find("compression_level = 10"),
            std::string::npos);
  EXPECT_NE(error_of([&] { qs::write_png(dir.file("a.png"), img, -1); }).find("compression_level = -1"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              qs::write_png(dir.file("a.png"), img, 1, {{"", "x"}});
            }).find("text key"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              qs::write_png(dir.file("a.png"), img, 1, {{std::string(80, 'k'), "x"}});
            }).find("text key"),
            std::string::npos);
  qs::Image broken = img;
  broken.pixels.pop_back();
  EXPECT_NE(error_of([&] { qs::write_png(dir.file("a.png"), broken); }).find("holds 191 bytes; expected 192"),
            std::string::npos);
  broken = img;
  broken.channels = 2;
  EXPECT_NE(error_of([&] { qs::write_png(dir.file("a.png"), broken); }).find("2 channels"), std::string::npos);
  EXPECT_TRUE(dir.entries().empty());  // nothing written, no temporary left
  EXPECT_NE(error_of([] { qs::make_image(0, 5, 3, {}); }).find("width = 0"), std::string::npos);
  EXPECT_NE(error_of([] { qs::make_image(5, 5, 1, {}); }).find("channels = 1"), std::string::npos);
}

// 2. Unreadable files, and the other colour types.

TEST(PngRead, TextFileIsNotAPng) {
  TempDir dir;
  const std::string path = dir.file("notes.png");
  std::ofstream(path) << "these are not the pixels you are looking for\n";
  const std::string m = error_of([&] { qs::read_png(path); });
  EXPECT_EQ(m, path + ": not a PNG file");
  const std::string empty = dir.file("empty.png");
  std::ofstream{empty};
  EXPECT_EQ(error_of([&] { qs::read_png(empty); }), empty + ": not a PNG file");
  EXPECT_EQ(error_of([&] { qs::read_png_text(path); }), path + ": not a PNG file");
}

TEST(PngRead, MissingFileAndFolderCannotBeOpened) {
  TempDir dir;
  const std::string path = dir.file("missing.png");
  const std::string m = error_of([&] { qs::read_png(path); });
  EXPECT_EQ(m.rfind(path + ": cannot open", 0), 0u) << m;
  EXPECT_NE(m.find("No such file"), std::string::npos) << m;
  const std::string folder = dir.file("");
  const std::string f = error_of([&] { qs::read_png(folder); });
  EXPECT_EQ(f.rfind(folder + ": cannot open", 0), 0u) << f;
}

TEST(PngRead, TruncatedOrDamagedPngIsCorruptNotACrash) {
  TempDir dir;
  qs::Image noise = qs::make_image(64, 64, 3, {});
  std::mt19937 rng(7);
  for (auto& v : noise.pixels) v = static_cast<std::uint8_t>(rng());
  const std::string whole = dir.file("whole.png");
  qs::write_png(whole, noise);
  const std::vector<char> bytes = slurp(whole);
  ASSERT_GT(bytes.size(), 12000u);  // incompressible: most of the file is image data

  const std::string half = dir.file("half.png");
  spit(half, bytes, bytes.size() / 2);
  // cut inside a chunk: refused before libpng reads it, by the chunk that runs past the end
  std::string m = error_of([&] { qs::read_png(half); });
  EXPECT_EQ(m.rfind(half + ": corrupt PNG (truncated: chunk 'IDAT' at byte ", 0), 0u) << m;
  m = error_of([&] { qs::read_png_text(half); });
  EXPECT_EQ(m.rfind(half + ": corrupt PNG (truncated: chunk 'IDAT'", 0), 0u) << m;

  const std::string header_only = dir.file("header.png");  // signature and half the IHDR
  spit(header_only, bytes, 20);
  m = error_of([&] { qs::read_png(header_only); });
  EXPECT_EQ(m, header_only +
                   ": corrupt PNG (truncated: chunk 'IHDR' at byte 8 claims 13 bytes of data; the file "
                   "holds 0 more)");

  // cut between two chunks: no chunk runs past the end, and libpng finds the image data missing
  std::size_t boundary = 8;
  while (boundary + 12 <= bytes.size()) {
    const auto b = [&](std::size_t i) { return static_cast<std::size_t>(static_cast<unsigned char>(bytes[i])); };
    const std::size_t next =
        boundary + 12 + (b(boundary) << 24 | b(boundary + 1) << 16 | b(boundary + 2) << 8 | b(boundary + 3));
    if (next >= bytes.size() / 2) break;
    boundary = next;
  }
  ASSERT_GT(boundary, 8u);
  const std::string at_chunk = dir.file("at-chunk.png");
  spit(at_chunk, bytes, boundary);
  m = error_of([&] { qs::read_png(at_chunk); });
  EXPECT_EQ(m.rfind(at_chunk + ": corrupt PNG (libpng: ", 0), 0u) << m;
  EXPECT_NE(m.find("unexpected end of file"), std::string::npos) << m;

  std::vector<char> damaged = bytes;  // one flipped bit inside the image data: CRC error
  damaged[bytes.size() / 2] = static_cast<char>(damaged[bytes.size() / 2] ^ 0x10);
  const std::string flipped = dir.file("flipped.png");
  spit(flipped, damaged, damaged.size());
  m = error_of([&] { qs::read_png(flipped); });
  EXPECT_EQ(m.rfind(flipped + ": corrupt PNG (libpng: ", 0), 0u) << m;

  EXPECT_EQ(qs::read_png(whole).pixels, noise.pixels);  // the intact file still reads
}

// A 74-byte file whose tEXt chunk claims 2.1 GB (found by fuzz_png): libpng allocates a chunk's
// buffer from its declared length before reading it, so this took 2 GB and 15 s under ASan. It is
// refused by the chunk walk before libpng sees it, naming the chunk, its length and what is left.
TEST(PngRead, AChunkLongerThanTheFileIsRefusedBeforeLibpngAllocatesIt) {
  TempDir dir;
  const std::string small = dir.file("small.png");
  qs::write_png(small, qs::make_image(6, 3, 3, {1, 2, 3}));
  std::vector<char> bytes = slurp(small);
  const std::size_t after_ihdr = 8 + 12 + 13;
  const char forged[] = "\x7e\x00\x00\x11tEXtComment\0fuzz";
  bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(after_ihdr), forged, forged + sizeof forged - 1);
  const std::string bad = dir.file("forged-text.png");
  spit(bad, bytes, bytes.size());
  const std::size_t left = bytes.size() - after_ihdr - 12;
  const std::string want = bad + ": corrupt PNG (truncated: chunk 'tEXt' at byte 33 claims 2113929233 bytes of data; " +
                           "the file holds " + std::to_string(left) + " more)";
  EXPECT_EQ(error_of([&] { qs::read_png(bad); }), want);
  EXPECT_EQ(error_of([&] { qs::read_png_text(bad); }), want);
  EXPECT_EQ(qs::read_png(small).width, 6);  // the untouched file still reads
}

TEST(PngRead, PaletteFilesBecomeRgbOrRgba) {
  TempDir dir;
  const png_color palette[4] = {{0, 0, 0}, {255, 0, 0}, {10, 200, 30}, {40, 50, 250}};
  // 2-bit indices, 5 x 2 pixels: row 0 = 0 1 2 3 0, row 1 = 3 2 1 0 3 (4 pixels per byte, high bits first).
  const png_byte rows[2 * 2] = {0x1B, 0x00, 0xE4, 0xC0};
  RawPng r;
  r.width = 5, r.height = 2, r.color_type = PNG_COLOR_TYPE_PALETTE, r.bit_depth = 2;
  r.rows = rows, r.rowbytes = 2, r.palette = palette, r.npalette = 4;
  write_raw(dir.file("pal.png"), r);
  qs::Image img = qs::read_png(dir.file("pal.png"));
  EXPECT_EQ(img.width, 5);
  EXPECT_EQ(img.height, 2);
  ASSERT_EQ(img.channels, 3);
  expect_pixel(img, 0, 0, {0, 0, 0});
  expect_pixel(img, 1, 0, {255, 0, 0});
  expect_pixel(img, 2, 0, {10, 200, 30});
  expect_pixel(img, 3, 0, {40, 50, 250});
  expect_pixel(img, 4, 0, {0, 0, 0});
  expect_pixel(img, 0, 1, {40, 50, 250});
  expect_pixel(img, 2, 1, {255, 0, 0});

  const png_byte alpha[2] = {255, 0};  // entry 1 transparent, entries 2, 3 opaque by default
  r.trans_alpha = alpha, r.ntrans = 2;
  write_raw(dir.file("pal_trns.png"), r);
  img = qs::read_png(dir.file("pal_trns.png"));
  ASSERT_EQ(img.channels, 4);
  expect_pixel(img, 0, 0, {0, 0, 0, 255});
  expect_pixel(img, 1, 0, {255, 0, 0, 0});
  expect_pixel(img, 3, 0, {40, 50, 250, 255});
}

TEST(PngRead, GreyFilesOfEveryDepthBecomeRgb) {
  TempDir dir;
  RawPng r;
  // 1-bit grey, 9 x 1: 1 0 1 1 0 0 0 0 | 1
  const png_byte bits[2] = {0xB0, 0x80};
  r.width = 9, r.height = 1, r.color_type = PNG_COLOR_TYPE_GRAY, r.bit_depth = 1, r.rows = bits, r.rowbytes = 2;
  write_raw(dir.file("g1.png"), r);
  qs::Image img = qs::read_png(dir.file("g1.png"));
  ASSERT_EQ(img.channels, 3);
  ASSERT_EQ(img.width, 9);
  expect_pixel(img, 0, 0, {255, 255, 255});
  expect_pixel(img, 1, 0, {0, 0, 0});
  expect_pixel(img, 3, 0, {255, 255, 255});
  expect_pixel(img, 7, 0, {0, 0, 0});
  expect_pixel(img, 8, 0, {255, 255, 255});

  // 16-bit grey, big-endian: 0, 0x10FF, 0x8080, 0xFFFF -> rounded 0, 17 (truncation would give 16), 128, 255.
  const png_byte g16[8] = {0x00, 0x00, 0x10, 0xFF, 0x80, 0x80, 0xFF, 0xFF};
  r = RawPng{};
  r.width = 4, r.height = 1, r.color_type = PNG_COLOR_TYPE_GRAY, r.bit_depth = 16, r.rows = g16, r.rowbytes = 8;
  write_raw(dir.file("g16.png"), r);
  img = qs::read_png(dir.file("g16.png"));
  ASSERT_EQ(img.channels, 3);
  expect_pixel(img, 0, 0, {0, 0, 0});
  expect_pixel(img, 1, 0, {17, 17, 17});
  expect_pixel(img, 2, 0, {128, 128, 128});
  expect_pixel(img, 3, 0, {255, 255, 255});

  // 8-bit grey + alpha -> RGBA.
  const png_byte ga[4] = {10, 200, 250, 0};
  r = RawPng{};
  r.width = 2, r.height = 1, r.color_type = PNG_COLOR_TYPE_GRAY_ALPHA, r.bit_depth = 8, r.rows = ga, r.rowbytes = 4;
  write_raw(dir.file("ga.png"), r);
  img = qs::read_png(dir.file("ga.png"));
  ASSERT_EQ(img.channels, 4);
  expect_pixel(img, 0, 0, {10, 10, 10, 200});
  expect_pixel(img, 1, 0, {250, 250, 250, 0});

  // 8-bit grey with a tRNS grey value 7 -> RGBA, that value transparent.
  const png_byte g8[3] = {7, 8, 255};
  png_color_16 key{};
  key.gray = 7;
  r = RawPng{};
  r.width = 3, r.height = 1, r.color_type = PNG_COLOR_TYPE_GRAY, r.bit_depth = 8, r.rows = g8, r.rowbytes = 3;
  r.trans_color = &key;
  write_raw(dir.file("gt.png"), r);
  img = qs::read_png(dir.file("gt.png"));
  ASSERT_EQ(img.channels, 4);
  expect_pixel(img, 0, 0, {7, 7, 7, 0});
  expect_pixel(img, 1, 0, {8, 8, 8, 255});
  expect_pixel(img, 2, 0, {255, 255, 255, 255});
}

TEST(PngRead, SixteenBitInterlacedRgbIsScaledTo8Bits) {
  TempDir dir;
  const int n = 9;  // Adam7 interlacing with partial blocks
  std::vector<png_byte> rows(static_cast<std::size_t>(n * n * 6));
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const int v[3] = {20 * x * 257, 20 * y * 257, 10 * (x + y) * 257};  // k * 257 scales to exactly k
      for (int k = 0; k < 3; ++k) {
        rows[static_cast<std::size_t>((y * n + x) * 6 + 2 * k)] = static_cast<png_byte>(v[k] >> 8);
        rows[static_cast<std::size_t>((y * n + x) * 6 + 2 * k + 1)] = static_cast<png_byte>(v[k] & 0xFF);
      }
    }
  }
  RawPng r;
  r.width = n, r.height = n, r.color_type = PNG_COLOR_TYPE_RGB, r.bit_depth = 16, r.interlace = PNG_INTERLACE_ADAM7;
  r.rows = rows.data(), r.rowbytes = static_cast<std::size_t>(n * 6);
  write_raw(dir.file("rgb16i.png"), r);
  const qs::Image img = qs::read_png(dir.file("rgb16i.png"));
  ASSERT_EQ(img.channels, 3);
  ASSERT_EQ(img.width, n);
  ASSERT_EQ(img.height, n);
  int wrong = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const std::uint8_t* p = img.at(x, y);
      wrong += p[0] != 20 * x || p[1] != 20 * y || p[2] != 10 * (x + y);
    }
  }
  EXPECT_EQ(wrong, 0);
  expect_pixel(img, 8, 3, {160, 60, 110});
}

// 3-5. Comparison counts against closed forms.

TEST(ImgDiffCompare, IdenticalImages) {
  const qs::Image a = gradient(64, 48, 3);
  const qs::DiffResult r = qs::compare_images(a, a, {});
  EXPECT_EQ(r.max_channel_diff, 0);
  EXPECT_EQ(r.differing_pixels, 0u);
  EXPECT_EQ(r.total_pixels, 3072u);
  EXPECT_EQ(r.fraction, 0.0);
  EXPECT_TRUE(std::isinf(r.psnr));
  EXPECT_GT(r.psnr, 0.0);
  EXPECT_TRUE(r.within);
  const qs::DiffResult strict = qs::compare_images(a, a, {0, 0.0});
  EXPECT_EQ(strict.differing_pixels, 0u);
  EXPECT_TRUE(strict.within);
}

TEST(ImgDiffCompare, OnePixelOffBy40) {
  const qs::Image a = qs::make_image(100, 80, 3, {100, 100, 100, 0});
  qs::Image b = a;
  b.at(37, 21)[1] = 140;
  qs::DiffResult r = qs::compare_images(a, b, {2, 0.0});
  EXPECT_EQ(r.max_channel_diff, 40);
  EXPECT_EQ(r.differing_pixels, 1u);
  EXPECT_EQ(r.total_pixels, 8000u);
  EXPECT_DOUBLE_EQ(r.fraction, 1.0 / 8000.0);
  const double closed = 10.0 * std::log10(255.0 * 255.0 / (40.0 * 40.0 / (100.0 * 80.0 * 3.0)));
  EXPECT_NEAR(r.psnr, closed, 1e-9);
  EXPECT_NEAR(r.psnr, 59.8917, 1e-4);
  EXPECT_FALSE(r.within);
  EXPECT_FALSE(qs::compare_images(a, b, {2, 1e-4}).within);    // 1/8000 = 1.25e-4 > 1e-4
  EXPECT_TRUE(qs::compare_images(a, b, {2, 1.25e-4}).within);  // equal is within
  EXPECT_TRUE(qs::compare_images(a, b, {2, 2e-4}).within);
  // The threshold: 40 is not beyond 40, it is beyond 39.
  r = qs::compare_images(a, b, {40, 0.0});
  EXPECT_EQ(r.differing_pixels, 0u);
  EXPECT_EQ(r.max_channel_diff, 40);
  EXPECT_TRUE(r.within);
  EXPECT_NEAR(r.psnr, closed, 1e-9);
  EXPECT_EQ(qs::compare_images(a, b, {39, 0.0}).differing_pixels, 1u);
  // The comparison is symmetric.
  EXPECT_EQ(qs::compare_images(b, a, {2, 0.0}).max_channel_diff, 40);
}

TEST(ImgDiffCompare, DifferenceWithinThresholdDoesNotCount) {
  const qs::Image a = gradient(20, 10, 3);
  qs::Image b = a;
  b.at(5, 5)[2] = static_cast<std::uint8_t>(a.at(5, 5)[2] + 2);
  qs::DiffResult r = qs::compare_images(a, b, {2, 0.0});
  EXPECT_EQ(r.max_channel_diff, 2);
  EXPECT_EQ(r.differing_pixels, 0u);
  EXPECT_TRUE(r.within);
  EXPECT_NEAR(r.psnr, 10.0 * std::log10(255.0 * 255.0 / (4.0 / 600.0)), 1e-9);
  b.at(5, 5)[2] = static_cast<std::uint8_t>(a.at(5, 5)[2] + 3);
  r = qs::compare_images(a, b, {2, 0.0});
  EXPECT_EQ(r.differing_pixels, 1u);
  EXPECT_FALSE(r.within);
  b.at(5, 5)[2] = static_cast<std::uint8_t>(a.at(5, 5)[2] + 1);
  EXPECT_EQ(qs::compare_images(a, b, {0, 0.0}).differing_pixels, 1u);  // threshold 0: any change counts
  EXPECT_EQ(qs::compare_images(a, b, {1, 0.0}).differing_pixels, 0u);
}

TEST(ImgDiffCompare, RgbAgainstRgbaTakesMissingAlphaAs255) {
  const qs::Image rgb = gradient(100, 80, 3);
  qs::Image rgba = qs::make_image(100, 80, 4, {0, 0, 0, 255});
  for (int y = 0; y < 80; ++y) {
    for (int x = 0; x < 100; ++x) {
      for (int k = 0; k < 3; ++k) rgba.at(x, y)[k] = rgb.at(x, y)[k];
    }
  }
  qs::DiffResult r = qs::compare_images(rgb, rgba, {});
  EXPECT_EQ(r.max_channel_diff, 0);
  EXPECT_TRUE(std::isinf(r.psnr));
  rgba.at(10, 10)[3] = 250;
  r = qs::compare_images(rgb, rgba, {});
  EXPECT_EQ(r.max_channel_diff, 5);
  EXPECT_EQ(r.differing_pixels, 1u);
  EXPECT_NEAR(r.psnr, 10.0 * std::log10(255.0 * 255.0 / (25.0 / (100.0 * 80.0 * 4.0))), 1e-9);  // over 4 channels
  EXPECT_EQ(qs::compare_images(rgba, rgb, {}).differing_pixels, 1u);
}

TEST(ImgDiffCompare, StripesShiftedByOnePixel) {
  // Vertical stripes 4 px wide alternating c0 / c1; b = a shifted right by one pixel (column 0
  // repeated). Column x of b differs exactly when stripe(x - 1) != stripe(x), i.e. x = 4, 8, .., 60.
  const int w = 64, h = 16, stripe = 4;
  const std::uint8_t c0[3] = {200, 30, 90}, c1[3] = {20, 180, 60};
  auto colour = [&](int x) { return (x / stripe) % 2 == 0 ? c0 : c1; };
  qs::Image a = qs::make_image(w, h, 3, {}), b = a;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int k = 0; k < 3; ++k) {
        a.at(x, y)[k] = colour(x)[k];
        b.at(x, y)[k] = colour(x == 0 ? 0 : x - 1)[k];
      }
    }
  }
  const std::size_t changed_columns = (w - 1) / stripe;  // 15
  const qs::DiffResult r = qs::compare_images(a, b, {});
  EXPECT_EQ(changed_columns, 15u);
  EXPECT_EQ(r.differing_pixels, changed_columns * h);  // 240
  EXPECT_DOUBLE_EQ(r.fraction, 240.0 / 1024.0);
  EXPECT_EQ(r.max_channel_diff, 180);
  const double sq = 180.0 * 180.0 + 150.0 * 150.0 + 30.0 * 30.0;  // per changed pixel
  EXPECT_NEAR(r.psnr, 10.0 * std::log10(255.0 * 255.0 / (240.0 * sq / (1024.0 * 3.0))), 1e-9);
  EXPECT_FALSE(r.within);
  EXPECT_TRUE(qs::compare_images(a, b, {2, 0.25}).within);
  EXPECT_FALSE(qs::compare_images(a, b, {2, 0.2}).within);
}

// 6. Sizes.

TEST(ImgDiffCompare, DifferentSizesAreRefused) {
  TempDir dir;
  const qs::Image a = qs::make_image(640, 480, 3, {9, 9, 9, 0});
  const qs::Image b = qs::make_image(641, 480, 3, {9, 9, 9, 0});
  EXPECT_EQ(error_of([&] { qs::compare_images(a, b, {}); }), "images differ in size: 640x480 vs 641x480");
  EXPECT_EQ(error_of([&] { qs::diff_image(a, b, {}); }), "images differ in size: 640x480 vs 641x480");
  qs::write_png(dir.file("a.png"), a);
  qs::write_png(dir.file("b.png"), b);
  std::ostringstream report;
  EXPECT_EQ(qs::imgdiff_main(dir.file("a.png"), dir.file("b.png"), dir.file("d.png"), {}, report), 2);
  EXPECT_EQ(report.str(), "imgdiff: error: " + dir.file("a.png") + " vs " + dir.file("b.png") +
                              ": images differ in size: 640x480 vs 641x480\n");
  EXPECT_FALSE(fs::exists(dir.file("d.png")));
}

// 7. The diff picture.

TEST(ImgDiffImage, DifferingPixelIsRedIdenticalIsGreyNearIsYellow) {
  const qs::Image a = gradient(100, 80, 3);
  qs::Image b = a;
  b.at(37, 21)[1] = static_cast<std::uint8_t>(a.at(37, 21)[1] + 40);
  b.at(60, 50)[0] = static_cast<std::uint8_t>(a.at(60, 50)[0] + 1);  // within the threshold
  const qs::Image d = qs::diff_image(a, b, {});
  EXPECT_EQ(d.width, 100);
  EXPECT_EQ(d.height, 80);
  ASSERT_EQ(d.channels, 3);
  const std::uint8_t* red = d.at(37, 21);
  EXPECT_GE(red[0], 200);
  EXPECT_LE(red[1], 60);
  EXPECT_LE(red[2], 60);
  EXPECT_EQ(red[0], 160 + 95 * 40 / 64);  // 219
  const std::uint8_t* near = d.at(60, 50);
  EXPECT_EQ(near[0], 128);
  EXPECT_EQ(near[1], 128);
  EXPECT_EQ(near[2], 0);
  int not_grey = 0;
  for (int y = 0; y < 80; ++y) {
    for (int x = 0; x < 100; ++x) {
      if ((x == 37 && y == 21) || (x == 60 && y == 50)) continue;
      const std::uint8_t* p = d.at(x, y);
      const std::uint8_t* q = a.at(x, y);
      const int lum = (299 * q[0] + 587 * q[1] + 114 * q[2]) / 1000 / 4;
      not_grey += p[0] != p[1] || p[1] != p[2] || p[0] != lum;
    }
  }
  EXPECT_EQ(not_grey, 0);
  const std::uint8_t* grey = d.at(99, 79);  // a = (255, 255, 80): luminance 235, dimmed 58
  EXPECT_EQ(grey[0], 58);
  EXPECT_EQ(grey[1], 58);
  EXPECT_EQ(grey[2], 58);
}

// 8. The command.

TEST(ImgDiffMain, ExitCodesReportAndDiffFile) {
  TempDir dir;
  const qs::Image a = gradient(64, 48, 3);
  qs::Image c = a;
  c.at(10, 20)[0] = static_cast<std::uint8_t>(a.at(10, 20)[0] + 40);
  const std::string pa = dir.file("a.png"), pb = dir.file("b.png"), pc = dir.file("c.png");
  qs::write_png(pa, a);
  qs::write_png(pb, a, 9);
  qs::write_png(pc, c);

  std::ostringstream same;
  EXPECT_EQ(qs::imgdiff_main(pa, pb, "", {}, same), 0);
  EXPECT_EQ(same.str(),
            "max channel difference 0, 0 of 3072 pixels (0 %) beyond 2, PSNR inf dB: within tolerance 0 %\n");

  std::ostringstream differ;
  EXPECT_EQ(qs::imgdiff_main(pa, pc, "", {}, differ), 1);  // 1/3072 = 0.033 %, PSNR 55.735 dB
  EXPECT_EQ(differ.str(),
            "max channel difference 40, 1 of 3072 pixels (0.033 %) beyond 2, PSNR 55.7 dB: NOT within tolerance 0 "
            "%\n");

  std::ostringstream tolerated;
  const std::string out = dir.file("diff.png");
  EXPECT_EQ(qs::imgdiff_main(pa, pc, out, {2, 0.001}, tolerated), 0);
  EXPECT_EQ(tolerated.str(),
            "max channel difference 40, 1 of 3072 pixels (0.033 %) beyond 2, PSNR 55.7 dB: within tolerance 0.1 %\n"
            "diff image written to " +
                out + "\n");
  const qs::Image d = qs::read_png(out);
  EXPECT_EQ(d.width, 64);
  EXPECT_EQ(d.height, 48);
  EXPECT_EQ(d.channels, 3);
  EXPECT_EQ(d.at(10, 20)[0], 219);
  EXPECT_EQ(d.at(10, 20)[1], 0);
  EXPECT_EQ(d.pixels, qs::diff_image(a, c, {}).pixels);
  EXPECT_EQ(qs::read_png_text(out).at(0), (std::pair<std::string, std::string>{"Software", "quicksand imgdiff"}));

  // The diff image is written whatever the result: also when NOT within, and when identical.
  const std::string out2 = dir.file("diff2.png");
  std::ostringstream r2;
  EXPECT_EQ(qs::imgdiff_main(pa, pc, out2, {}, r2), 1);
  EXPECT_NE(r2.str().find("diff image written to " + out2), std::string::npos);
  EXPECT_EQ(qs::read_png(out2).pixels, d.pixels);
  const std::string out3 = dir.file("diff3.png");
  std::ostringstream r3;
  EXPECT_EQ(qs::imgdiff_main(pa, pb, out3, {}, r3), 0);
  EXPECT_EQ(qs::read_png(out3).width, 64);

  // Unreadable inputs: 2, with the file and the problem; no diff image.
  const std::string missing = dir.file("missing.png"), text = dir.file("text.png"), none = dir.file("none.png");
  std::ofstream(text) << "hello\n";
  std::ostringstream r4;
  EXPECT_EQ(qs::imgdiff_main(pa, missing, none, {}, r4), 2);
  EXPECT_EQ(r4.str().rfind("imgdiff: error: " + missing + ": cannot open", 0), 0u) << r4.str();
  std::ostringstream r5;
  EXPECT_EQ(qs::imgdiff_main(text, pa, none, {}, r5), 2);
  EXPECT_EQ(r5.str(), "imgdiff: error: " + text + ": not a PNG file\n");
  EXPECT_FALSE(fs::exists(none));

  // An unwritable diff path: the comparison line, then the error, and 2.
  std::ostringstream r6;
  const std::string bad_out = dir.file("no/such/dir/diff.png");
  EXPECT_EQ(qs::imgdiff_main(pa, pb, bad_out, {}, r6), 2);
  EXPECT_NE(r6.str().find("within tolerance 0 %\nimgdiff: error: " + bad_out + ": cannot write"), std::string::npos)
      << r6.str();
}

// 9. Options.

TEST(ImgDiffOptions, BadOptionsAreRefusedWithTheirName) {
  const qs::Image a = gradient(8, 8, 3);
  EXPECT_EQ(error_of([&] {
              qs::compare_images(a, a, {300, 0.0});
            }),
            "--threshold = 300 is out of range; allowed: 0 .. 255");
  EXPECT_EQ(error_of([&] {
              qs::compare_images(a, a, {-1, 0.0});
            }),
            "--threshold = -1 is out of range; allowed: 0 .. 255");
  EXPECT_EQ(error_of([&] {
              qs::compare_images(a, a, {2, -0.1});
            }),
            "--tolerance = -0.1 is out of range; allowed: 0 .. 1");
  EXPECT_EQ(error_of([&] { qs::compare_images(a, a, {2, 2.0}); }), "--tolerance = 2 is out of range; allowed: 0 .. 1");
  EXPECT_NE(error_of([&] {
              qs::compare_images(a, a, {2, std::numeric_limits<double>::quiet_NaN()});
            }).find("--tolerance = nan"),
            std::string::npos);
  EXPECT_NE(error_of([&] { qs::diff_image(a, a, {256, 0.0}); }).find("--threshold"), std::string::npos);
  // imgdiff_main refuses the options before it reads anything (these files do not exist).
  std::ostringstream report;
  EXPECT_NE(error_of([&] {
              qs::imgdiff_main("/nonexistent/a.png", "/nonexistent/b.png", "", {300, 0.0}, report);
            }).find("--threshold = 300"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              qs::imgdiff_main("/nonexistent/a.png", "/nonexistent/b.png", "", {2, 2.0}, report);
            }).find("--tolerance = 2"),
            std::string::npos);
  EXPECT_EQ(report.str(), "");
  // The ends of the ranges are allowed.
  EXPECT_TRUE(qs::compare_images(a, a, {255, 1.0}).within);
  EXPECT_TRUE(qs::compare_images(a, a, {0, 0.0}).within);
}

namespace qs {
namespace {

// `quicksand imgdiff` on the command line: the same metrics and its exit codes
TEST(ImgDiffCli, ExitCodesZeroOneTwo) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("qs-imgdiff-cli-" + std::to_string(::getpid()));
  fs::create_directories(d);
  Image a = make_image(32, 24, 3, {10, 20, 30, 255}), b = a;
  b.at(5, 7)[1] = 200;
  write_png((d / "a.png").string(), a);
  write_png((d / "b.png").string(), b);
  std::ofstream(d / "t.png") << "not a png";
  auto run = [&](const std::string& args) {
    const std::string cmd = std::string(QS_BINARY) + " imgdiff " + args + " > /dev/null 2>&1";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  EXPECT_EQ(run((d / "a.png").string() + " " + (d / "a.png").string()), 0);
  EXPECT_EQ(run((d / "a.png").string() + " " + (d / "b.png").string() + " --out " + (d / "diff.png").string()), 1);
  EXPECT_TRUE(fs::exists(d / "diff.png"));
  EXPECT_EQ(run((d / "a.png").string() + " " + (d / "b.png").string() + " --tolerance 0.01"), 0);
  EXPECT_EQ(run((d / "a.png").string() + " " + (d / "t.png").string()), 2);
  EXPECT_EQ(run((d / "a.png").string() + " " + (d / "b.png").string() + " --threshold 300"), 2);
  fs::remove_all(d);
}

}  // namespace
}  // namespace qs
