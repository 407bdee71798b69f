#include "render/font.h"

#include <stb/stb_truetype.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "sim/core.h"

namespace qs {

Font Font::load(const std::string& ttf_path, float pixel_height) {
  if (!(pixel_height >= 2.0f && pixel_height <= 256.0f)) {
    throw ParameterError("font pixel height = " + format_number(pixel_height) + " is out of range; allowed: 2 .. 256");
  }
  std::ifstream in(ttf_path, std::ios::binary);
  if (!in) throw ParameterError("font " + ttf_path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<unsigned char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // stb_truetype trusts its input; check the magic and a minimum size before handing it over.
  const auto magic = [&](const char* m) { return data.size() >= 4 && std::memcmp(data.data(), m, 4) == 0; };
  const bool looks_ttf = data.size() >= 64 && (magic("\x00\x01\x00\x00") || magic("true") || magic("OTTO"));
  stbtt_fontinfo info;
  if (!looks_ttf || stbtt_GetFontOffsetForIndex(data.data(), 0) != 0 || !stbtt_InitFont(&info, data.data(), 0)) {
    throw ParameterError("font " + ttf_path + ": not a TrueType/OpenType font");
  }
  Font f;
  f.path_ = ttf_path;
  f.pixel_height_ = pixel_height;
  int asc = 0, desc = 0, gap = 0;
  stbtt_GetFontVMetrics(&info, &asc, &desc, &gap);
  const float scale = stbtt_ScaleForPixelHeight(&info, pixel_height);
  f.ascent_ = static_cast<float>(asc) * scale;
  f.descent_ = static_cast<float>(desc) * scale;
  f.em_px_ = scale / stbtt_ScaleForMappingEmToPixels(&info, 1.0f);

  std::vector<stbtt_bakedchar> baked(kCount);
  for (int side = 64;; side *= 2) {
    if (side > 4096) throw ParameterError("font " + ttf_path + ": glyphs do not fit a 4096 x 4096 atlas");
    f.atlas_.assign(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), 0);
    const int r =
        stbtt_BakeFontBitmap(data.data(), 0, pixel_height, f.atlas_.data(), side, side, kFirst, kCount, baked.data());
    if (r > 0) {
      f.atlas_w_ = f.atlas_h_ = side;
      break;
    }
  }
  f.chars_.resize(kCount);
  for (int k = 0; k < kCount; ++k) {
    const stbtt_bakedchar& b = baked[static_cast<std::size_t>(k)];
    f.chars_[static_cast<std::size_t>(k)] = Baked{b.x0, b.y0, b.x1, b.y1, b.xoff, b.yoff, b.xadvance};
  }
  return f;
}

int Font::glyph_index(char c) const {
  const int code = static_cast<unsigned char>(c);
  return (code >= kFirst && code < kFirst + kCount) ? code - kFirst : '?' - kFirst;
}

float Font::text_width(const std::string& text) const {
  float w = 0;
  for (char c : text) w += chars_[static_cast<std::size_t>(glyph_index(c))].xadvance;
  return w;
}

std::vector<GlyphQuad> Font::layout(const std::string& text, float x, float baseline) const {
  std::vector<GlyphQuad> out;
  out.reserve(text.size());
  const float iw = 1.0f / static_cast<float>(atlas_w_);
  const float ih = 1.0f / static_cast<float>(atlas_h_);
  float pen = x;
  for (char c : text) {
    const Baked& b = chars_[static_cast<std::size_t>(glyph_index(c))];
    if (b.x1 > b.x0 && b.y1 > b.y0) {
      // stbtt_GetBakedQuad with opengl_fillrule = 1.
      const float qx = std::floor(pen + b.xoff + 0.5f);
      const float qy = std::floor(baseline + b.yoff + 0.5f);
      out.push_back(GlyphQuad{qx, qy, qx + static_cast<float>(b.x1 - b.x0), qy + static_cast<float>(b.y1 - b.y0),
                              static_cast<float>(b.x0) * iw, static_cast<float>(b.y0) * ih,
                              static_cast<float>(b.x1) * iw, static_cast<float>(b.y1) * ih});
    }
    pen += b.xadvance;
  }
  return out;
}

}  // namespace qs
