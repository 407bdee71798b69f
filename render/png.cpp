#include "render/png.h"

#include <png.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "sim/core.h"

// libpng reports errors through the error callback, which must not return: qs_png_error copies the
// message into the caller's plain buffer and longjmps back to the setjmp in read_header, read_rows
// or write_all. Those three functions hold no C++ object with a destructor and touch only plain
// state reached through a pointer, so the longjmp skips no destructor and clobbers nothing that is
// read afterwards. Everything with a destructor (strings, vectors, the guards that free libpng's
// structs and close the file) lives in the callers, whose frames the longjmp never crosses. No
// callback throws a C++ exception through libpng's C frames.

namespace {

struct PngIo {
  std::FILE* file = nullptr;
  int saved_errno = 0;  // errno of a failed fread/fwrite
  char message[256] = {};
};

}  // namespace

extern "C" {

static void qs_png_error(png_structp png, png_const_charp msg) {
  auto* io = static_cast<PngIo*>(png_get_error_ptr(png));
  if (io) std::snprintf(io->message, sizeof io->message, "%s", msg ? msg : "unknown error");
  png_longjmp(png, 1);
}

// Warnings (e.g. "iCCP: known incorrect sRGB profile") do not stop reading; they are not printed.
static void qs_png_warning(png_structp, png_const_charp) {}

static void qs_png_read(png_structp png, png_bytep data, size_t length) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  if (std::fread(data, 1, length, io->file) != length) {
    if (std::ferror(io->file)) {
      io->saved_errno = errno;
      png_error(png, "read error");
    }
    png_error(png, "unexpected end of file (truncated)");
  }
}

static void qs_png_write(png_structp png, png_bytep data, size_t length) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  if (std::fwrite(data, 1, length, io->file) != length) {
    io->saved_errno = errno;
    png_error(png, "write error");
  }
}

static void qs_png_flush(png_structp png) {
  auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
  std::fflush(io->file);
}

}  // extern "C"

namespace qs {
namespace {

// Refuse to allocate more than this for one decoded image (a forged header could ask for 4 TB).
constexpr std::size_t kMaxPixelBytes = std::size_t{1} << 31;

struct ReadState {
  PngIo io;
  png_structp png = nullptr;
  png_infop info = nullptr;
  png_infop end = nullptr;
  png_uint_32 width = 0, height = 0;
  int channels = 0, bit_depth = 0, passes = 1;
  std::size_t rowbytes = 0;
};

struct ReadGuard {
  ReadState s;
  ReadGuard() = default;
  ReadGuard(const ReadGuard&) = delete;
  ReadGuard& operator=(const ReadGuard&) = delete;
  ~ReadGuard() {
    if (s.png) png_destroy_read_struct(&s.png, &s.info, &s.end);
    if (s.io.file) std::fclose(s.io.file);
  }
};

// Reads the header and sets the conversions to 8-bit RGB / RGBA. 0 on success, 1 on a libpng error.
int read_header(ReadState* s) {
  if (setjmp(png_jmpbuf(s->png))) return 1;
  png_read_info(s->png, s->info);
  const int color = png_get_color_type(s->png, s->info);
  const int depth = png_get_bit_depth(s->png, s->info);
  if (depth == 16) png_set_scale_16(s->png);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(s->png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(s->png);
  if (png_get_valid(s->png, s->info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(s->png);
  if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(s->png);
  s->passes = png_set_interlace_handling(s->png);
  png_read_update_info(s->png, s->info);
  s->width = png_get_image_width(s->png, s->info);
  s->height = png_get_image_height(s->png, s->info);
  s->channels = png_get_channels(s->png, s->info);
  s->bit_depth = png_get_bit_depth(s->png, s->info);
  s->rowbytes = png_get_rowbytes(s->png, s->info);
  return 0;
}

// Decodes every row into `pixels` (height * rowbytes bytes) or, when pixels is null, into the one
// row `scratch`; then reads the chunks after the image data. 0 on success, 1 on a libpng error.
int read_rows(ReadState* s, png_bytep pixels, png_bytep scratch) {
  if (setjmp(png_jmpbuf(s->png))) return 1;
  for (int pass = 0; pass < s->passes; ++pass) {
    for (png_uint_32 y = 0; y < s->height; ++y) {
      png_read_row(s->png, pixels ? pixels + static_cast<std::size_t>(y) * s->rowbytes : scratch, nullptr);
    }
  }
  png_read_end(s->png, s->end);
  return 0;
}

[[noreturn]] void refuse_corrupt(const std::string& path, const PngIo& io) {
  std::string m = path + ": corrupt PNG (libpng: " + io.message;
  if (io.saved_errno != 0) m += std::string(": ") + std::strerror(io.saved_errno);
  throw ParameterError(m + ")");
}

void append_text(png_structp png, png_infop info, PngText& out) {
  png_textp t = nullptr;
  int n = 0;
  if (png_get_text(png, info, &t, &n) <= 0 || !t) return;
  for (int i = 0; i < n; ++i) out.emplace_back(t[i].key ? t[i].key : "", t[i].text ? t[i].text : "");
}

// Walks the chunk headers after the signature (length, type; the data and CRC skipped) up to IEND
// or the end of the file, and refuses a chunk whose length runs past the file's end. libpng
// allocates a chunk's buffer from its declared length before reading it (Debian's 1.6.39 does so
// for tEXt up to 2 GB whatever png_set_chunk_malloc_max says), so a forged 74-byte file cost 2 GB
// and 15 s; refused here it costs nothing. Leaves the file at the end of the signature.
void check_chunk_lengths(const std::string& path, std::FILE* f) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) return;  // not a regular file (a pipe): libpng's own checks only
  std::uint64_t at = 8;
  unsigned char head[8];
  while (at + 12 <= bytes && std::fread(head, 1, sizeof head, f) == sizeof head) {
    const std::uint64_t length = (std::uint64_t{head[0]} << 24) | (std::uint64_t{head[1]} << 16) |
                                 (std::uint64_t{head[2]} << 8) | std::uint64_t{head[3]};
    if (length > bytes - at - 12) {
      throw ParameterError(path + ": corrupt PNG (truncated: chunk '" +
                           std::string(reinterpret_cast<char*>(head) + 4, 4) + "' at byte " + std::to_string(at) +
                           " claims " + std::to_string(length) + " bytes of data; the file holds " +
                           std::to_string(bytes - at - 12) + " more)");
    }
    if (std::memcmp(head + 4, "IEND", 4) == 0) break;
    at += 12 + length;
    if (std::fseek(f, static_cast<long>(at), SEEK_SET) != 0) break;
  }
  std::clearerr(f);
  if (std::fseek(f, 8, SEEK_SET) != 0) throw ParameterError(path + ": cannot read (seek failed)");
}

void decode(const std::string& path, Image* img, PngText* text) {
  ReadGuard g;
  g.s.io.file = std::fopen(path.c_str(), "rb");
  if (!g.s.io.file) throw ParameterError(path + ": cannot open (" + std::strerror(errno) + ")");
  unsigned char sig[8] = {};
  const std::size_t got = std::fread(sig, 1, sizeof sig, g.s.io.file);
  if (got < sizeof sig && std::ferror(g.s.io.file)) {  // e.g. a directory
    throw ParameterError(path + ": cannot open (" + std::strerror(errno) + ")");
  }
  if (got < sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) throw ParameterError(path + ": not a PNG file");

  check_chunk_lengths(path, g.s.io.file);

  g.s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &g.s.io, qs_png_error, qs_png_warning);
  if (g.s.png) g.s.info = png_create_info_struct(g.s.png);
  if (g.s.png) g.s.end = png_create_info_struct(g.s.png);
  if (!g.s.png || !g.s.info || !g.s.end) throw ParameterError(path + ": cannot read PNG (libpng out of memory)");
  png_set_read_fn(g.s.png, &g.s.io, qs_png_read);
  png_set_sig_bytes(g.s.png, static_cast<int>(sizeof sig));

  if (read_header(&g.s) != 0) refuse_corrupt(path, g.s.io);
  const auto w = static_cast<std::size_t>(g.s.width), h = static_cast<std::size_t>(g.s.height);
  const auto c = static_cast<std::size_t>(g.s.channels);
  if (g.s.bit_depth != 8 || (c != 3 && c != 4) || g.s.rowbytes != w * c) {
    throw ParameterError(path + ": corrupt PNG (cannot convert to 8-bit RGB or RGBA)");
  }
  {  // deflate expands at most about 1032:1: a header claiming more pixels than the file can hold is corrupt
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(path, ec);
    if (!ec && h != 0 && w * c / 1100.0 * h > static_cast<double>(bytes) + 1e4)
      throw ParameterError(path + ": corrupt PNG (the header says " + std::to_string(w) + "x" + std::to_string(h) +
                           " pixels, more than its " + std::to_string(bytes) + " bytes can hold)");
  }
  if (img) {
    if (h != 0 && w * c > kMaxPixelBytes / h) {
      throw ParameterError(path + ": image " + std::to_string(w) + "x" + std::to_string(h) +
                           " is too large to load (more than 2 GiB of pixels)");
    }
    img->width = static_cast<int>(w);
    img->height = static_cast<int>(h);
    img->channels = static_cast<int>(c);
    img->pixels.assign(w * h * c, 0);
    if (read_rows(&g.s, img->pixels.data(), nullptr) != 0) refuse_corrupt(path, g.s.io);
  } else {
    std::vector<png_byte> row(w * c);
    if (read_rows(&g.s, nullptr, row.data()) != 0) refuse_corrupt(path, g.s.io);
  }
  if (text) {
    append_text(g.s.png, g.s.info, *text);
    append_text(g.s.png, g.s.end, *text);
  }
}

struct WriteState {
  PngIo io;
  png_structp png = nullptr;
  png_infop info = nullptr;
};

struct WriteArgs {
  const std::uint8_t* pixels = nullptr;
  png_uint_32 width = 0, height = 0;
  int channels = 3, level = 1;
  png_textp text = nullptr;
  int ntext = 0;
};

struct WriteGuard {
  WriteState s;
  std::string tmp;  // removed unless renamed into place
  WriteGuard() = default;
  WriteGuard(const WriteGuard&) = delete;
  WriteGuard& operator=(const WriteGuard&) = delete;
  ~WriteGuard() {
    if (s.png) png_destroy_write_struct(&s.png, &s.info);
    if (s.io.file) std::fclose(s.io.file);
    if (!tmp.empty()) std::remove(tmp.c_str());
  }
};

// Encodes the whole image. 0 on success, 1 on a libpng error.
int write_all(WriteState* s, const WriteArgs* a) {
  if (setjmp(png_jmpbuf(s->png))) return 1;
  png_set_IHDR(s->png, s->info, a->width, a->height, 8, a->channels == 4 ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(s->png, a->level);
  if (a->level == 0) png_set_filter(s->png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);  // nothing to compress
  if (a->ntext > 0) png_set_text(s->png, s->info, a->text, a->ntext);
  png_write_info(s->png, s->info);
  const std::size_t rowbytes = static_cast<std::size_t>(a->width) * static_cast<std::size_t>(a->channels);
  for (png_uint_32 y = 0; y < a->height; ++y) png_write_row(s->png, a->pixels + static_cast<std::size_t>(y) * rowbytes);
  png_write_end(s->png, nullptr);
  return 0;
}

void check_text(const std::string& path, const PngText& text) {
  for (const auto& [key, value] : text) {
    bool ok = !key.empty() && key.size() <= 79 && key.front() != ' ' && key.back() != ' ' &&
              key.find("  ") == std::string::npos;
    for (const char ch : key) ok = ok && ch >= 32 && ch <= 126;
    if (!ok) {
      throw ParameterError(path + ": PNG text key '" + key +
                           "' is not allowed; allowed: 1 to 79 printable ASCII characters, no leading, trailing or "
                           "double spaces");
    }
    if (value.find('\0') != std::string::npos) {
      throw ParameterError(path + ": PNG text '" + key + "' contains a NUL byte");
    }
  }
}

std::atomic<unsigned> g_tmp_counter{0};

}  // namespace

void check_image(const Image& img, const std::string& what) {
  if (img.width < 0 || img.height < 0 || (img.channels != 3 && img.channels != 4)) {
    throw ParameterError(what + ": image " + std::to_string(img.width) + "x" + std::to_string(img.height) + " with " +
                         std::to_string(img.channels) + " channels is not valid; allowed: 3 (RGB) or 4 (RGBA)");
  }
  const std::size_t want = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) *
                           static_cast<std::size_t>(img.channels);
  if (img.pixels.size() != want) {
    throw ParameterError(what + ": image " + std::to_string(img.width) + "x" + std::to_string(img.height) + "x" +
                         std::to_string(img.channels) + " holds " + std::to_string(img.pixels.size()) +
                         " bytes; expected " + std::to_string(want));
  }
}

Image make_image(int w, int h, int channels, std::array<std::uint8_t, 4> fill) {
  if (w < 1) refuse_range("width", w, ">= 1");
  if (h < 1) refuse_range("height", h, ">= 1");
  if (channels != 3 && channels != 4) refuse_range("channels", channels, "3 (RGB) or 4 (RGBA)");
  Image img;
  img.width = w;
  img.height = h;
  img.channels = channels;
  img.pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * static_cast<std::size_t>(channels));
  for (std::size_t i = 0; i < img.pixels.size(); i += static_cast<std::size_t>(channels)) {
    for (int k = 0; k < channels; ++k) img.pixels[i + static_cast<std::size_t>(k)] = fill[static_cast<std::size_t>(k)];
  }
  return img;
}

void write_png(const std::string& path, const Image& img, int compression_level, const PngText& text) {
  check_image(img, path);
  if (img.width < 1 || img.height < 1) {
    throw ParameterError(path + ": cannot write an empty " + std::to_string(img.width) + "x" +
                         std::to_string(img.height) + " image as PNG");
  }
  if (compression_level < 0 || compression_level > 9) refuse_range("compression_level", compression_level, "0 .. 9");
  check_text(path, text);

  std::vector<png_text> chunks(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const std::string& v = text[i].second;
    bool ascii = true;
    for (const char ch : v) ascii = ascii && static_cast<unsigned char>(ch) < 0x80;
    chunks[i].compression = ascii ? PNG_TEXT_COMPRESSION_NONE : PNG_ITXT_COMPRESSION_NONE;
    chunks[i].key = const_cast<char*>(text[i].first.c_str());  // libpng copies the text
    chunks[i].text = const_cast<char*>(v.c_str());
    chunks[i].text_length = v.size();
  }

  WriteGuard g;
  g.tmp = path + ".tmp-" + std::to_string(static_cast<long>(::getpid())) + "-" + std::to_string(g_tmp_counter++);
  g.s.io.file = std::fopen(g.tmp.c_str(), "wbx");
  if (!g.s.io.file) {
    const int err = errno;
    g.tmp.clear();  // nothing was created (or it is not ours)
    throw ParameterError(path + ": cannot write (" + std::strerror(err) + ")");
  }
  g.s.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &g.s.io, qs_png_error, qs_png_warning);
  if (g.s.png) g.s.info = png_create_info_struct(g.s.png);
  if (!g.s.png || !g.s.info) throw ParameterError(path + ": cannot write PNG (libpng out of memory)");
  png_set_write_fn(g.s.png, &g.s.io, qs_png_write, qs_png_flush);

  WriteArgs a;
  a.pixels = img.pixels.data();
  a.width = static_cast<png_uint_32>(img.width);
  a.height = static_cast<png_uint_32>(img.height);
  a.channels = img.channels;
  a.level = compression_level;
  a.text = chunks.empty() ? nullptr : chunks.data();
  a.ntext = static_cast<int>(chunks.size());
  if (write_all(&g.s, &a) != 0) {
    std::string m = path + ": cannot write PNG (libpng: " + g.s.io.message;
    if (g.s.io.saved_errno != 0) m += std::string(": ") + std::strerror(g.s.io.saved_errno);
    throw ParameterError(m + ")");
  }
  png_destroy_write_struct(&g.s.png, &g.s.info);
  std::FILE* f = g.s.io.file;
  g.s.io.file = nullptr;
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0) throw ParameterError(path + ": cannot write (" + std::strerror(errno) + ")");
  if (bad) throw ParameterError(path + ": cannot write (write error)");
  std::error_code ec;
  std::filesystem::rename(g.tmp, path, ec);
  if (ec) throw ParameterError(path + ": cannot write (rename from " + g.tmp + " failed: " + ec.message() + ")");
  g.tmp.clear();
}

Image read_png(const std::string& path) {
  Image img;
  decode(path, &img, nullptr);
  return img;
}

PngText read_png_text(const std::string& path) {
  PngText text;
  decode(path, nullptr, &text);
  return text;
}

}  // namespace qs
