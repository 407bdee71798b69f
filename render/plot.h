#pragma once
// Line plots drawn off-screen by the renderer's GL context into an RGB Image (row 0 at the top):
// the kinematics figures (depth vs time, velocity vs time, the paper's Fig. 2 style), one run or
// several on shared axes.
//
// What is drawn, per panel (panels side by side, each an equal share of the width):
//   a white background; light grey grid lines at the ticks; the series as polylines (quads of
//   2 px width with a 1 px coverage ramp, clipped to the plot area, colours plot_color(k) in the
//   order of the series: the Tableau 10 palette); a 1 px frame around the plot area; outward tick
//   marks with labels from nice_ticks (inside the axis range only, compact decimals: "0.05",
//   "100"); the x-axis title centred below, the y-axis title above the plot area's left edge
//   (text is not rotated), the panel title centred on top; with more than one labelled series a
//   legend box (white, framed) listing each label (series without one, e.g. error bars, are not
//   listed) beside a swatch of its colour, in the corner of the
//   plot area that covers the fewest data points (ties: top right, top left, bottom right, bottom
//   left).
// Text is DejaVu Sans (PlotOptions::font) baked by Font at a size that follows the image size.
// The panels become a draw list (plot_draw_list, no GL) that any backend draws: the GL stage
// (render/gl_draw.h, that of the frame renderer) or the vector writers. Deterministic for the
// same input (llvmpipe; see gl_context.h).

#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "render/draw_list.h"
#include "render/png.h"
#include "render/render_options.h"  // Rgb

namespace qs {

class GlContext;  // render/gl_context.h (this header needs no GL: its data types serve -DQS_WITH_GL=OFF too)

struct Series {
  std::string label;
  std::vector<double> x, y;  // same size, at least 1 point, finite
  bool markers = false;      // draw each point as a filled 8 px square (data) instead of a polyline
  bool hollow = false;       // with markers: the squares' 2 px outlines only (and an outlined legend swatch)
  // with markers: a short text right of each point ("" for none); empty, or one per point
  std::vector<std::string> point_labels{};
  int color = -1;  // palette index for plot_color; -1: the series' position in the panel
};

struct Axes {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  // NaN: from the data, with 5 % margins on each side (a degenerate range is widened first)
  double xmin = std::numeric_limits<double>::quiet_NaN(), xmax = std::numeric_limits<double>::quiet_NaN();
  double ymin = std::numeric_limits<double>::quiet_NaN(), ymax = std::numeric_limits<double>::quiet_NaN();
  bool y_down = false;  // depth grows downwards: ymin at the top of the plot area
  // x values are log10 of the quantity shown: ticks at 1, 2, 5 x 10^k of it (1 x 10^k only when
  // the range spans more than 4 decades), labelled with the quantity ("1", "20", "0.5")
  bool x_log10 = false;
};

struct PlotOptions {
  int width = 1600, height = 700;  // pixels; must equal the GL context's size
  std::string font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
};

inline constexpr Rgb kPlotBackground{255, 255, 255};
inline constexpr Rgb kPlotFrame{25, 25, 25};  // frame, ticks, text
inline constexpr Rgb kPlotGrid{228, 228, 228};

/// Series colour k (k mod 10) of the Tableau 10 palette: blue (31, 119, 180), orange (255, 127, 14),
/// green, red, purple, brown, pink, grey, olive, cyan.
Rgb plot_color(std::size_t k);

/// Tick values with a step of 1, 2 or 5 x 10^k, the smallest such step giving at most about
/// `target` intervals over [lo, hi]; from the largest multiple of the step <= lo to the smallest
/// >= hi (so they cover [lo, hi]). lo > hi are swapped; lo == hi is widened to lo -+ 10 % of |lo|
/// (-+ 1 for 0). Values are exact decimals (k * m / 10^e), no "-0". Throws ParameterError for a
/// non-finite bound or target < 1.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// A tick value as compact text for the given step: as many decimals as the step needs ("0.05",
/// "0.2", "100", "-5"), %g beyond 1e6 or below 1e-4.
std::string format_tick(double v, double step);

/// Where plot_panels puts things (pixels, x right, y down; a rectangle is {x0, y0, x1, y1}, the
/// pixels x0 <= x < x1, y0 <= y < y1).
struct PanelLayout {
  std::array<int, 4> area{};                      // the plot area (the 1 px frame is just outside it)
  double xmin = 0, xmax = 1, ymin = 0, ymax = 1;  // the axis ranges used
  bool y_down = false;
  std::array<int, 4> legend{};               // the legend box (all 0 when there is none)
  std::vector<std::array<int, 4>> swatches;  // one per labelled series when there is a legend
  std::vector<std::size_t> legend_series;    // the series of each swatch (series without a label have none)
  /// The continuous pixel position of data point (x, y).
  std::array<double, 2> to_pixel(double x, double y) const;
};

/// Checks the panels (ParameterError naming the panel and the series: no panels, an empty series,
/// x and y of different sizes, a non-finite value, xmin >= xmax or ymin >= ymax when given, or an
/// image too small) and the options (size 1 .. 16384, the font: ParameterError naming the file) and
/// gives the layout plot_panels uses.
std::vector<PanelLayout> plot_layout(const std::vector<Axes>& panels, const PlotOptions& opt);

/// The draw list of the panels side by side (render/draw_list.h; no GL): batch "grid", then
/// "series 1" .. "series N" (each clipped to its panel's plot area), then "axes" (frames, ticks,
/// legends and every text). Same errors as plot_layout.
DrawList plot_draw_list(const std::vector<Axes>& panels, const PlotOptions& opt);

/// Draws plot_draw_list with the GL stage and reads the image back (RGB, opt.width x opt.height). The
/// context must be opt.width x opt.height (ParameterError otherwise); it is made current. Same
/// errors as plot_layout; GlError if GL reports one. GL objects are created and deleted per call.
Image plot_panels(GlContext& ctx, const std::vector<Axes>& panels, const PlotOptions& opt);

}  // namespace qs
