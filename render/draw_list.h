#pragma once
// A draw list: what one picture is made of, as plain data with no GL in it (the MuJoCo split of
// mjv_updateScene from mjr_render). The scene stages build one: FrameScene (render/frame_scene.h)
// from a Frame and the RenderOptions, plot_draw_list (render/plot.h) from the plot panels. A
// backend draws any list: GlDrawer (render/gl_draw.h) into a GL context, write_svg / write_pdf
// (render/vector_out.h) into a vector file.
//
// Coordinates are pixels, x right, y down, continuous (pixel (i, j) covers [i, i+1) x [j, j+1)).
// Colours are straight (not premultiplied) RGBA. The list is a background colour and batches
// drawn in order; within a batch first the discs, then the segments, then the colour bars, then
// the texts, each in its order. A batch with a clip draws only inside that rectangle.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/render_options.h"  // Rgb

namespace qs {

class Font;  // render/font.h

using Rgba = std::array<std::uint8_t, 4>;
inline Rgba rgba(const Rgb& c, std::uint8_t a = 255) { return {c[0], c[1], c[2], a}; }

/// A filled disc with an optional rim: centre (cx, cy), radius r, a rim of width rim (0: none),
/// edges with a 1 px coverage ramp.
struct Disc {
  double cx = 0, cy = 0, r = 0, rim = 0;
  Rgba fill{}, rim_color{};
};

/// A thick segment from (x0, y0) to (x1, y1) of half width hw; feather 1: a 1 px coverage ramp
/// across its sides, 0: hard edges (axis-aligned rectangles are hard-edged segments: make_rect).
struct Segment {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0, hw = 0, feather = 1;
  Rgba color{};
};

/// The axis-aligned rectangle [x0, x1) x [y0, y1) as a hard-edged segment along its middle.
inline Segment make_rect(double x0, double y0, double x1, double y1, const Rgb& c) {
  return {x0, (y0 + y1) / 2, x1, (y0 + y1) / 2, (y1 - y0) / 2, 0.0, rgba(c)};
}

/// A colour bar: the pixel rows y0 .. y1-1 of the columns x0 .. x1-1, row y0 + k in rows[k]
/// (rows.size() == y1 - y0; the top row is the high end of the scale).
struct ColorBar {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::vector<Rgb> rows;
  double lo = 0, hi = 1;  // the values at the bottom and top (for readers of the list)
};

/// One line of text in the list's font, its pen starting at (x, baseline) (whole pixels).
struct Text {
  std::string text;
  double x = 0, baseline = 0;
  Rgba color{};
};

struct DrawBatch {
  std::string name;                        // what the batch holds ("scene", "walls", "overlays", ...)
  std::optional<std::array<int, 4>> clip;  // {x0, y0, x1, y1}, pixels
  std::vector<Disc> discs;
  std::vector<Segment> segments;
  std::vector<ColorBar> bars;
  std::vector<Text> texts;
};

struct DrawList {
  int width = 0, height = 0;  // pixels
  Rgb background{255, 255, 255};
  std::shared_ptr<const Font> font;  // the texts' font (null when there are none)
  std::vector<DrawBatch> batches;

  /// The batch named `name`, or null.
  const DrawBatch* batch(const std::string& name) const {
    for (const DrawBatch& b : batches)
      if (b.name == name) return &b;
    return nullptr;
  }
};

}  // namespace qs
