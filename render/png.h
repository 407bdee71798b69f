#pragma once
// PNG files in and out (libpng), no OpenGL needed.
//
// Design note: an Image is 8-bit RGB or RGBA, row-major with row 0 at the TOP (the PNG order; an
// OpenGL/OSMesa read-back has row 0 at the bottom and must be flipped first). libpng reports
// errors by longjmp; every libpng call is made from small functions that hold no C++ object with a
// destructor, and the error text is turned into a ParameterError naming the file. Writing goes to
// a temporary name in the same folder that is renamed into place, so a file with the final name is
// always complete.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace qs {

struct Image {
  int width = 0, height = 0, channels = 3;  // channels: 3 (RGB) or 4 (RGBA)
  std::vector<std::uint8_t> pixels;         // row-major, row 0 = top, size width * height * channels

  std::uint8_t* at(int x, int y) {
    return pixels.data() +
           (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) *
               static_cast<std::size_t>(channels);
  }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() +
           (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) *
               static_cast<std::size_t>(channels);
  }
};

/// Throws ParameterError (starting with `what`) unless width, height >= 0, channels is 3 or 4 and
/// pixels holds width * height * channels bytes.
void check_image(const Image& img, const std::string& what);

/// A w x h image of `channels` (3 or 4) channels, every pixel `fill` (fill[3] ignored for RGB).
/// Throws ParameterError for w or h < 1 or channels other than 3 or 4.
Image make_image(int w, int h, int channels, std::array<std::uint8_t, 4> fill);

using PngText = std::vector<std::pair<std::string, std::string>>;

/// Writes `img` as an 8-bit RGB or RGBA PNG. compression_level: zlib level 0 (none) .. 9 (smallest),
/// 1 = fast (the default). `text` becomes tEXt chunks (iTXt, UTF-8, for a value with non-ASCII
/// bytes), before the image data; a key is 1..79 printable ASCII characters without leading,
/// trailing or double spaces, a value has no NUL byte. The file is written to PATH.tmp-PID-N and
/// renamed to PATH when complete; on failure the temporary file is removed. Throws ParameterError
/// naming the path (or the bad argument).
void write_png(const std::string& path, const Image& img, int compression_level = 1, const PngText& text = {});

/// Reads any PNG libpng reads (grey, grey + alpha, palette, RGB, RGBA; 1 to 16 bits; interlaced or
/// not), as 8-bit RGB, or RGBA when the file has an alpha channel or a tRNS chunk. 16-bit samples
/// are scaled with rounding (v * 255 / 65535); no gamma correction is applied. Throws ParameterError
/// "PATH: cannot open (...)", "PATH: not a PNG file" or "PATH: corrupt PNG (libpng: ...)".
Image read_png(const std::string& path);

/// The text chunks (tEXt, zTXt, iTXt) of a PNG, in file order, before and after the image data.
/// Same errors as read_png.
PngText read_png_text(const std::string& path);

}  // namespace qs
