#include "render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <optional>

#include "render/font.h"
#include "render/gl_context.h"
#include "render/gl_draw.h"
#include "sim/core.h"

namespace qs {

namespace {

constexpr double kLineHalfWidth = 1.0;  // 2 px lines

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string panel_name(const Axes& a, std::size_t p) {
  return "plot panel " + std::to_string(p + 1) + (a.title.empty() ? "" : " (" + quoted(a.title) + ")");
}
std::string series_name(const Series& s, std::size_t k) {
  return "series " + std::to_string(k + 1) + (s.label.empty() ? "" : " (" + quoted(s.label) + ")");
}

void check_panels(const std::vector<Axes>& panels) {
  if (panels.empty()) throw ParameterError("plot: no panels to draw");
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Axes& a = panels[p];
    for (std::size_t k = 0; k < a.series.size(); ++k) {
      const Series& s = a.series[k];
      const std::string who = panel_name(a, p) + ", " + series_name(s, k);
      if (s.x.empty() && s.y.empty()) throw ParameterError(who + ": is empty (no points)");
      if (s.x.size() != s.y.size()) {
        throw ParameterError(who + ": x has " + std::to_string(s.x.size()) + " values but y has " +
                             std::to_string(s.y.size()));
      }
      if (!s.point_labels.empty() && (s.point_labels.size() != s.x.size() || !s.markers)) {
        throw ParameterError(who + ": " + std::to_string(s.point_labels.size()) + " point labels for " +
                             std::to_string(s.x.size()) + " points" + (s.markers ? "" : " of a line") +
                             "; allowed: none, or one per point of a marker series");
      }
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          throw ParameterError(who + ": point " + std::to_string(i) + " (x = " + format_number(s.x[i]) +
                               ", y = " + format_number(s.y[i]) + ") is not finite");
        }
      }
    }
    const auto check_range = [&](double lo, double hi, const char* axis) {
      if (std::isinf(lo) || std::isinf(hi) || (!std::isnan(lo) && !std::isnan(hi) && !(lo < hi))) {
        throw ParameterError(panel_name(a, p) + ": the " + axis + " range [" + format_number(lo) + ", " +
                             format_number(hi) + "] is not allowed; allowed: finite, min < max (NaN: from the data)");
      }
    };
    check_range(a.xmin, a.xmax, "x");
    check_range(a.ymin, a.ymax, "y");
  }
}

// An axis range: the given bounds, the missing ones from the data with a 5 % margin.
std::array<double, 2> axis_range(double given_lo, double given_hi, double data_lo, double data_hi) {
  if (!(data_lo <= data_hi)) data_lo = 0, data_hi = 1;  // no data
  double lo = std::isnan(given_lo) ? data_lo : given_lo;
  double hi = std::isnan(given_hi) ? data_hi : given_hi;
  if (!(lo < hi)) {  // degenerate (or a given bound beyond the data): widen the data side(s)
    const double c = std::isnan(given_lo) ? (std::isnan(given_hi) ? lo : hi) : lo;
    const double d = c == 0 ? 1.0 : std::abs(c) * 0.1;
    if (std::isnan(given_lo)) lo = std::isnan(given_hi) ? c - d : hi - 2 * d;
    if (std::isnan(given_hi)) hi = std::isnan(given_lo) ? c + d : lo + 2 * d;
  }
  const double m = 0.05 * (hi - lo);
  if (std::isnan(given_lo)) lo -= m;
  if (std::isnan(given_hi)) hi += m;
  return {lo, hi};
}

double tick_step(const std::vector<double>& t) { return t.size() >= 2 ? t[1] - t[0] : 1.0; }

struct Rect {
  int x0, y0, x1, y1;
};

// Everything placed, per panel, plus the ticks and their labels.
struct Placed {
  PanelLayout lay;
  std::vector<double> xt, yt;  // ticks inside the ranges
  double xstep = 1, ystep = 1;
  std::vector<std::string> xlabels;  // the labels of xt
};

// Ticks of a log10 axis over [lo, hi] (log10 values): 1, 2, 5 x 10^k (1 x 10^k beyond 4 decades).
std::vector<double> log10_ticks(double lo, double hi) {
  std::vector<double> t;
  const bool sparse = hi - lo > 4;
  for (int k = static_cast<int>(std::floor(lo)) - 1; k <= static_cast<int>(std::ceil(hi)); ++k)
    for (double mant : {1.0, 2.0, 5.0}) {
      if (sparse && mant != 1.0) continue;
      t.push_back(k + std::log10(mant));
    }
  return t;
}

struct Metrics {
  double fh, tick, pad, row;
};

Metrics metrics(const Font& f) {
  const double fh = f.pixel_height();
  return {fh, std::round(fh * 0.4), std::round(fh * 0.5), std::round(fh * 1.3)};
}

float font_px(const PlotOptions& opt, std::size_t panels) {
  const double per_panel = static_cast<double>(opt.width) / static_cast<double>(panels);
  return static_cast<float>(std::clamp(std::round(std::min(opt.height / 34.0, per_panel / 28.0)), 10.0, 32.0));
}

// The polyline of a series in pixels, points closer than 0.75 px to the last kept one dropped
// (the last point is always kept).
std::vector<std::array<double, 2>> pixel_polyline(const PanelLayout& lay, const Series& s) {
  std::vector<std::array<double, 2>> out;
  out.reserve(s.x.size());
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const auto p = lay.to_pixel(s.x[i], s.y[i]);
    if (!out.empty() && i + 1 < s.x.size() && std::hypot(p[0] - out.back()[0], p[1] - out.back()[1]) < 0.75) continue;
    out.push_back(p);
  }
  return out;
}

std::vector<Placed> place(const std::vector<Axes>& panels, const PlotOptions& opt, const Font& font) {
  const Metrics m = metrics(font);
  const int W = opt.width, H = opt.height;
  const std::size_t n = panels.size();
  std::vector<Placed> out(n);
  for (std::size_t p = 0; p < n; ++p) {
    const Axes& a = panels[p];
    Placed& pl = out[p];
    double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
    for (const Series& s : a.series) {
      for (double v : s.x) x_lo = std::min(x_lo, v), x_hi = std::max(x_hi, v);
      for (double v : s.y) y_lo = std::min(y_lo, v), y_hi = std::max(y_hi, v);
    }
    const auto xr = axis_range(a.xmin, a.xmax, x_lo, x_hi);
    const auto yr = axis_range(a.ymin, a.ymax, y_lo, y_hi);
    PanelLayout& L = pl.lay;
    L.xmin = xr[0], L.xmax = xr[1], L.ymin = yr[0], L.ymax = yr[1], L.y_down = a.y_down;
    const auto inside = [](const std::vector<double>& t, double lo, double hi) {
      std::vector<double> r;
      const double eps = (hi - lo) * 1e-9;
      for (double v : t) {
        if (v >= lo - eps && v <= hi + eps) r.push_back(v);
      }
      return r;
    };
    const auto xt = a.x_log10 ? log10_ticks(L.xmin, L.xmax) : nice_ticks(L.xmin, L.xmax),
               yt = nice_ticks(L.ymin, L.ymax);
    pl.xstep = a.x_log10 ? 1 : tick_step(xt), pl.ystep = tick_step(yt);
    pl.xt = inside(xt, L.xmin, L.xmax), pl.yt = inside(yt, L.ymin, L.ymax);
    for (double v : pl.xt) {
      if (!a.x_log10) {
        pl.xlabels.push_back(format_tick(v, pl.xstep));
        continue;
      }
      const double q = std::pow(10.0, v);
      pl.xlabels.push_back(format_tick(q, std::pow(10.0, std::floor(v + 1e-9))));
    }
    double label_w = 0;
    for (double v : pl.yt) label_w = std::max<double>(label_w, font.text_width(format_tick(v, pl.ystep)));

    const int px0 = static_cast<int>(p * static_cast<std::size_t>(W) / n);
    const int px1 = static_cast<int>((p + 1) * static_cast<std::size_t>(W) / n);
    Rect r{};
    r.x0 = px0 + static_cast<int>(std::ceil(m.pad + label_w + m.pad * 0.6 + m.tick));
    r.x1 = px1 - static_cast<int>(std::round(m.fh * 1.4));
    r.y0 = static_cast<int>(std::round(m.fh * 0.4 + m.row * 2.2));
    r.y1 = H - static_cast<int>(std::round(m.tick + m.row * 2.3));
    if (r.x1 - r.x0 < 8 || r.y1 - r.y0 < 8) {
      throw ParameterError(panel_name(a, p) + ": the image " + std::to_string(W) + "x" + std::to_string(H) +
                           " is too small for " + std::to_string(n) + " panel(s)");
    }
    L.area = {r.x0, r.y0, r.x1, r.y1};

    // the legend, in the corner covering the fewest data points
    std::vector<std::size_t> labelled;  // series with a label get a legend row; unlabelled ones (error bars) none
    for (std::size_t k = 0; k < a.series.size(); ++k)
      if (!a.series[k].label.empty()) labelled.push_back(k);
    if (labelled.size() > 1) {
      double text_w = 0;
      for (std::size_t k : labelled) text_w = std::max<double>(text_w, font.text_width(a.series[k].label));
      const int sw = static_cast<int>(std::round(m.fh * 1.8));
      const int lw = static_cast<int>(std::ceil(m.pad + sw + m.pad + text_w + m.pad));
      const int lh = static_cast<int>(m.pad * 2 + m.row * static_cast<double>(labelled.size()));
      const int inset = static_cast<int>(m.pad);
      const std::array<Rect, 4> corners{Rect{r.x1 - inset - lw, r.y0 + inset, r.x1 - inset, r.y0 + inset + lh},
                                        Rect{r.x0 + inset, r.y0 + inset, r.x0 + inset + lw, r.y0 + inset + lh},
                                        Rect{r.x1 - inset - lw, r.y1 - inset - lh, r.x1 - inset, r.y1 - inset},
                                        Rect{r.x0 + inset, r.y1 - inset - lh, r.x0 + inset + lw, r.y1 - inset}};
      std::array<std::size_t, 4> hits{};
      for (const Series& s : a.series) {
        const auto poly = pixel_polyline(L, s);
        for (std::size_t i = 0; i < poly.size(); ++i) {
          const auto& q0 = poly[i];
          const auto& q1 = i + 1 < poly.size() ? poly[i + 1] : poly[i];
          const double len = std::hypot(q1[0] - q0[0], q1[1] - q0[1]);
          const int steps = std::clamp(static_cast<int>(std::ceil(len / 3.0)), 1, 64);
          for (int k = 0; k < steps; ++k) {
            const double t = static_cast<double>(k) / steps;
            const double x = q0[0] + (q1[0] - q0[0]) * t, y = q0[1] + (q1[1] - q0[1]) * t;
            for (std::size_t c = 0; c < 4; ++c) {
              const Rect& b = corners[c];
              if (x >= b.x0 - 2 && x < b.x1 + 2 && y >= b.y0 - 2 && y < b.y1 + 2) ++hits[c];
            }
          }
        }
      }
      const std::size_t best = static_cast<std::size_t>(std::min_element(hits.begin(), hits.end()) - hits.begin());
      const Rect& b = corners[best];
      L.legend = {b.x0, b.y0, b.x1, b.y1};
      const int sh = std::max(3, static_cast<int>(std::round(m.fh * 0.3)));
      for (std::size_t row = 0; row < labelled.size(); ++row) {
        const double cy = b.y0 + m.pad + m.row * (static_cast<double>(row) + 0.5);
        const int y0 = static_cast<int>(std::round(cy - sh / 2.0));
        const int x0 = b.x0 + static_cast<int>(m.pad);
        L.swatches.push_back({x0, y0, x0 + sw, y0 + sh});
        L.legend_series.push_back(labelled[row]);
      }
    }
  }
  return out;
}

void check_options(const PlotOptions& opt) {
  if (opt.width < 1 || opt.width > kMaxImageSize || opt.height < 1 || opt.height > kMaxImageSize) {
    throw ParameterError("plot options width x height = " + std::to_string(opt.width) + "x" +
                         std::to_string(opt.height) + " is out of range; allowed: 1 .. " +
                         std::to_string(kMaxImageSize) + " each");
  }
}

}  // namespace

Rgb plot_color(std::size_t k) {
  static constexpr std::array<Rgb, 10> kTableau10{{{31, 119, 180},
                                                   {255, 127, 14},
                                                   {44, 160, 44},
                                                   {214, 39, 40},
                                                   {148, 103, 189},
                                                   {140, 86, 75},
                                                   {227, 119, 194},
                                                   {127, 127, 127},
                                                   {188, 189, 34},
                                                   {23, 190, 207}}};
  return kTableau10[k % kTableau10.size()];
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    throw ParameterError("nice_ticks: the range [" + format_number(lo) + ", " + format_number(hi) + "] is not finite");
  }
  if (target < 1)
    throw ParameterError("nice_ticks: target = " + std::to_string(target) + " is out of range; allowed: >= 1");
  if (lo > hi) std::swap(lo, hi);
  if (lo == hi) {
    const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= d, hi += d;
  }
  const double raw = (hi - lo) / target;
  int e = static_cast<int>(std::floor(std::log10(raw)));
  double mant = 10;
  for (double c : {1.0, 2.0, 5.0, 10.0}) {
    if (c * std::pow(10.0, e) >= raw * (1 - 1e-12)) {
      mant = c;
      break;
    }
  }
  if (mant == 10) mant = 1, ++e;
  // value k * mant * 10^e, computed so that it is the double nearest the decimal
  const double p10 = std::pow(10.0, std::abs(e));
  const auto value = [&](double k) { return e >= 0 ? k * mant * p10 : k * mant / p10; };
  const double step = value(1);
  const double k0 = std::floor(lo / step + 1e-9), k1 = std::ceil(hi / step - 1e-9);
  std::vector<double> t;
  for (double k = k0; k <= k1; k += 1) {
    const double v = value(k);
    t.push_back(v == 0 ? 0.0 : v);
  }
  return t;
}

std::string format_tick(double v, double step) {
  char buf[64];
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (a >= 1e6 || a < 1e-4 || !(step > 0)) {
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }
  const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 10);
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s == "-0" || s.find_first_not_of("-0.") == std::string::npos) return "0";
  return s;
}

std::array<double, 2> PanelLayout::to_pixel(double x, double y) const {
  const double u = (x - xmin) / (xmax - xmin), w = (y - ymin) / (ymax - ymin);
  const double px = area[0] + u * (area[2] - area[0]);
  const double py = y_down ? area[1] + w * (area[3] - area[1]) : area[3] - w * (area[3] - area[1]);
  return {px, py};
}

std::vector<PanelLayout> plot_layout(const std::vector<Axes>& panels, const PlotOptions& opt) {
  check_options(opt);
  check_panels(panels);
  const Font font = Font::load(opt.font, font_px(opt, panels.size()));
  std::vector<PanelLayout> out;
  for (Placed& p : place(panels, opt, font)) out.push_back(std::move(p.lay));
  return out;
}

DrawList plot_draw_list(const std::vector<Axes>& panels, const PlotOptions& opt) {
  check_options(opt);
  check_panels(panels);
  const auto font_ptr = std::make_shared<const Font>(Font::load(opt.font, font_px(opt, panels.size())));
  const Font& font = *font_ptr;
  const std::vector<Placed> placed = place(panels, opt, font);
  const Metrics m = metrics(font);
  const int W = opt.width, H = opt.height;

  DrawList out;
  out.width = W, out.height = H, out.background = kPlotBackground, out.font = font_ptr;
  // the grid first, then each panel's series clipped to its plot area, then frames, ticks, text
  out.batches.push_back({"grid", std::nullopt, {}, {}, {}, {}});
  for (std::size_t p = 0; p < panels.size(); ++p)
    out.batches.push_back({"series " + std::to_string(p + 1), placed[p].lay.area, {}, {}, {}, {}});
  out.batches.push_back({"axes", std::nullopt, {}, {}, {}, {}});
  std::vector<Segment>& grid = out.batches.front().segments;
  std::vector<Segment>& rects = out.batches.back().segments;
  std::vector<Text>& texts = out.batches.back().texts;
  const auto rect_into = [](std::vector<Segment>& v, double x0, double y0, double x1, double y1, const Rgb& c) {
    v.push_back(make_rect(x0, y0, x1, y1, c));
  };
  const auto text = [&](const std::string& str, double x, double baseline) {
    texts.push_back({str, std::round(x), std::round(baseline), rgba(kPlotFrame)});
  };
  const double mid = (font.ascent() + font.descent()) / 2;  // baseline offset that centres digits

  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Axes& a = panels[p];
    const Placed& pl = placed[p];
    const PanelLayout& L = pl.lay;
    const int x0 = L.area[0], y0 = L.area[1], x1 = L.area[2], y1 = L.area[3];
    const int panel_x0 = static_cast<int>(p * static_cast<std::size_t>(W) / panels.size());
    const int panel_x1 = static_cast<int>((p + 1) * static_cast<std::size_t>(W) / panels.size());

    // grid, ticks and tick labels
    for (std::size_t i = 0; i < pl.xt.size(); ++i) {
      const double v = pl.xt[i];
      const int c = std::clamp(static_cast<int>(std::floor(L.to_pixel(v, L.ymin)[0])), x0, x1 - 1);
      rect_into(grid, c, y0, c + 1, y1, kPlotGrid);
      rect_into(rects, c, y1 + 1, c + 1, y1 + 1 + m.tick, kPlotFrame);
      const std::string& s = pl.xlabels[i];
      text(s, c + 0.5 - font.text_width(s) / 2, y1 + 1 + m.tick + m.fh * 0.2 + font.ascent());
    }
    for (double v : pl.yt) {
      const int r = std::clamp(static_cast<int>(std::floor(L.to_pixel(L.xmin, v)[1])), y0, y1 - 1);
      rect_into(grid, x0, r, x1, r + 1, kPlotGrid);
      rect_into(rects, x0 - 1 - m.tick, r, x0 - 1, r + 1, kPlotFrame);
      const std::string s = format_tick(v, pl.ystep);
      text(s, x0 - 1 - m.tick - m.pad * 0.6 - font.text_width(s), r + 0.5 + mid);
    }
    // the series
    for (std::size_t k = 0; k < a.series.size(); ++k) {
      const Series& sr = a.series[k];
      const auto col = rgba(plot_color(sr.color >= 0 ? static_cast<std::size_t>(sr.color) : k));
      std::vector<Segment>& line = out.batches[p + 1].segments;
      if (sr.markers) {  // 8 px squares: a segment as long as it is wide
        const double r = 4 * kLineHalfWidth;
        for (std::size_t i = 0; i < sr.x.size(); ++i) {
          const auto q0 = L.to_pixel(sr.x[i], sr.y[i]);
          if (i < sr.point_labels.size() && !sr.point_labels[i].empty())  // right of the square, centred on it
            text(sr.point_labels[i], q0[0] + r + m.pad * 0.4, q0[1] + mid);
          if (!sr.hollow) {
            line.push_back({q0[0] - r, q0[1], q0[0] + r, q0[1], r, 1.0, col});
            continue;
          }
          const double x = q0[0], y = q0[1], e = r - 1;  // the four sides, 2 px wide, inside the square
          line.push_back({x - r, y - e, x + r, y - e, 1.0, 1.0, col});
          line.push_back({x - r, y + e, x + r, y + e, 1.0, 1.0, col});
          line.push_back({x - e, y - r, x - e, y + r, 1.0, 1.0, col});
          line.push_back({x + e, y - r, x + e, y + r, 1.0, 1.0, col});
        }
        continue;
      }
      const auto poly = pixel_polyline(L, sr);
      for (std::size_t i = 0; i < poly.size(); ++i) {
        if (poly.size() > 1 && i + 1 == poly.size()) break;
        const auto& q0 = poly[i];
        const auto& q1 = poly.size() > 1 ? poly[i + 1] : poly[i];
        // extend each end by half the width along the segment: the joins have no gaps
        const double dx = q1[0] - q0[0], dy = q1[1] - q0[1], len = std::hypot(dx, dy);
        const double ux = len > 0 ? dx / len : 1.0, uy = len > 0 ? dy / len : 0.0, e = kLineHalfWidth * 0.5;
        line.push_back({q0[0] - ux * e, q0[1] - uy * e, q1[0] + ux * e, q1[1] + uy * e, kLineHalfWidth, 1.0, col});
      }
    }
    // the frame (1 px, just outside the area)
    rect_into(rects, x0 - 1, y0 - 1, x1 + 1, y0, kPlotFrame);
    rect_into(rects, x0 - 1, y1, x1 + 1, y1 + 1, kPlotFrame);
    rect_into(rects, x0 - 1, y0, x0, y1, kPlotFrame);
    rect_into(rects, x1, y0, x1 + 1, y1, kPlotFrame);
    // titles
    const double centre = (x0 + x1) / 2.0;
    if (!a.title.empty()) text(a.title, centre - font.text_width(a.title) / 2, m.fh * 0.4 + font.ascent());
    if (!a.ylabel.empty()) {
      const double lx = std::max<double>(panel_x0 + m.pad, x0 - font.text_width(a.ylabel) / 2);
      // above the top tick label (centred on y0, reaching (ascent + |descent|) / 2 above it), with
      // the label's own descent and a gap clear of it
      const double d = std::abs(font.descent());
      const double baseline = y0 - (font.ascent() + d) / 2 - d - 0.15 * m.fh;
      text(a.ylabel, std::min<double>(lx, panel_x1 - m.pad - font.text_width(a.ylabel)), baseline);
    }
    if (!a.xlabel.empty()) text(a.xlabel, centre - font.text_width(a.xlabel) / 2, H - m.pad * 0.6 + font.descent());
    // the legend
    if (!L.swatches.empty()) {
      const auto& b = L.legend;
      rect_into(rects, b[0], b[1], b[2], b[3], kPlotFrame);
      rect_into(rects, b[0] + 1, b[1] + 1, b[2] - 1, b[3] - 1, kPlotBackground);
      for (std::size_t row = 0; row < L.swatches.size(); ++row) {
        const auto& s = L.swatches[row];
        const std::size_t k = L.legend_series[row];
        const int c = a.series[k].color;
        rect_into(rects, s[0], s[1], s[2], s[3], plot_color(c >= 0 ? static_cast<std::size_t>(c) : k));
        if (a.series[k].markers && a.series[k].hollow)  // an outlined swatch for hollow markers
          rect_into(rects, s[0] + 2, s[1] + 2, s[2] - 2, s[3] - 2, kPlotBackground);
        text(a.series[k].label, s[2] + m.pad, (s[1] + s[3]) / 2.0 + mid);
      }
    }
  }

  return out;
}

Image plot_panels(GlContext& ctx, const std::vector<Axes>& panels, const PlotOptions& opt) {
  check_options(opt);
  check_panels(panels);
  if (ctx.width() != opt.width || ctx.height() != opt.height) {
    throw ParameterError("plot: the GL context is " + std::to_string(ctx.width()) + "x" + std::to_string(ctx.height()) +
                         " but the plot is " + std::to_string(opt.width) + "x" + std::to_string(opt.height));
  }
  const DrawList list = plot_draw_list(panels, opt);
  GlDrawer drawer(ctx, "plot");
  return drawer.draw(list);
}

}  // namespace qs
