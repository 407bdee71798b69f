#pragma once
// A bitmap font for the renderer's overlays: printable ASCII (32..126) of a TrueType file baked
// by stb_truetype (stbtt_BakeFontBitmap, CPU rasterisation, so the atlas is the same on every run
// and machine for the same font file) into one 8-bit coverage atlas, uploaded by the renderer as a
// GL_R8 texture.
//
// Coordinates are pixels with y DOWN (image convention): a string is laid out from (x, baseline)
// to the right; glyphs extend upwards to about baseline - ascent(). Characters outside 32..126
// are drawn as '?'. No kerning: the width of a string is the sum of its glyphs' advances.

#include <cstdint>
#include <string>
#include <vector>

namespace qs {

/// One glyph's textured quad: screen rectangle (x0, y0) - (x1, y1), pixels, y down, and its atlas
/// texture coordinates (s0, t0) - (s1, t1) in [0, 1] (t = 0 is the atlas' first row).
struct GlyphQuad {
  float x0, y0, x1, y1;
  float s0, t0, s1, t1;
};

class Font {
 public:
  /// Reads the TrueType file and bakes the atlas at pixel_height (2 .. 256) pixels per em-height
  /// (stbtt_ScaleForPixelHeight). Throws ParameterError "font PATH: cannot open (...)",
  /// "font PATH: not a TrueType/OpenType font" or a bad pixel_height.
  static Font load(const std::string& ttf_path, float pixel_height);

  float pixel_height() const { return pixel_height_; }
  /// Distance from the baseline to the top (> 0) and bottom (< 0) of the font's glyphs, pixels.
  float ascent() const { return ascent_; }
  float descent() const { return descent_; }
  /// The em size in pixels (the font size a vector format is given to match pixel_height()).
  float em_px() const { return em_px_; }

  /// Sum of the glyph advances of `text`, pixels.
  float text_width(const std::string& text) const;

  /// The quads of `text` starting at pen position (x, baseline), y down. Spaces give no quad.
  /// Glyph rectangles are snapped to whole pixels (stb's rule) so that texels map 1:1 to pixels
  /// when x and baseline are whole numbers.
  std::vector<GlyphQuad> layout(const std::string& text, float x, float baseline) const;

  int atlas_width() const { return atlas_w_; }
  int atlas_height() const { return atlas_h_; }
  /// atlas_width() * atlas_height() coverage bytes, row 0 first.
  const std::vector<std::uint8_t>& atlas() const { return atlas_; }
  const std::string& path() const { return path_; }

 private:
  Font() = default;
  struct Baked {  // stbtt_bakedchar's layout
    unsigned short x0, y0, x1, y1;
    float xoff, yoff, xadvance;
  };
  static constexpr int kFirst = 32;
  static constexpr int kCount = 95;
  int glyph_index(char c) const;

  std::string path_;
  float pixel_height_ = 0;
  float ascent_ = 0, descent_ = 0, em_px_ = 0;
  int atlas_w_ = 0, atlas_h_ = 0;
  std::vector<std::uint8_t> atlas_;
  std::vector<Baked> chars_;
};

}  // namespace qs
