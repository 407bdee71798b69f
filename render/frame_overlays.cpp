// The frame scene's overlays (FrameScene::add_overlays, render/frame_scene.h): the time stamp,
// caption, field name, colour bar or layer swatches, scale bar and chain legend, in the bands
// around the scene area. Apart from frame_scene.cpp (the view, discs, chains and walls) because
// the overlay layout is a responsibility of its own; no GL.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "render/font.h"
#include "render/frame_scene.h"

namespace qs {

namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The scale bar length: 1, 2 or 5 x 10^k m, closest (in ratio) to target.
double nice_length(double target) {
  const double k = std::floor(std::log10(target));
  double best = 0, best_err = 1e300;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    const double v = m * std::pow(10.0, k);
    const double err = std::abs(std::log(v / target));
    if (err < best_err) best = v, best_err = err;
  }
  return best;
}

std::string length_label(double L) {
  if (L >= 1.0) return fmt("%g m", L);
  if (L >= 0.01) return fmt("%g cm", std::round(L * 100.0 * 1e6) / 1e6);
  return fmt("%g mm", std::round(L * 1000.0 * 1e6) / 1e6);
}

}  // namespace

// The overlays in the bands around the scene area: time stamp, field name, colour bar, scale bar
// and chain legend (legend_ says where it went).
void FrameScene::add_overlays(const Frame& f, double r_mean, DrawBatch& ov) {
  legend_ = {};
  const double s = scale_;
  const int W = opt_.width, H = opt_.height;
  const double mean_fn = mean_normal_force(f.contacts);
  std::vector<Segment>& rects = ov.segments;
  std::vector<Text>& texts = ov.texts;
  if (font_) {
    const Font& font = *font_;
    const float fh = font.pixel_height();
    const auto tc = rgba(kTextColor);
    const auto text = [&](const std::string& str, double x, double baseline) {
      texts.push_back({str, std::round(x), std::round(baseline), tc});
    };
    const auto rect = [&](double x0, double y0, double x1, double y1, const Rgb& c) {  // axis-aligned, hard edges
      rects.push_back(make_rect(x0, y0, x1, y1, c));
    };
    const double mid = (font.ascent() + font.descent()) / 2;  // baseline offset that centres digits
    // time stamp, top left; field name, top right
    const double top_base = sy0_ / 2.0 + mid;
    std::string stamp = fmt("t = %.4f s", f.time);
    if (opt_.camera == "follow") stamp += ", depth " + fmt("%.1f mm", f.intruder.depth * 1000.0);
    text(stamp, sx0_ + fh * 0.3, top_base);
    const double stamp_end = std::round(sx0_ + fh * 0.3) + font.text_width(stamp);
    std::string field_name;
    if (opt_.color_by == "speed") field_name = "speed (m/s)";
    if (opt_.color_by == "vy") field_name = "vy (m/s)";
    if (opt_.color_by == "contacts") field_name = "contacts";
    if (opt_.color_by == "layer") field_name = "origin layer";
    const double name_x = W - fh * 0.5 - font.text_width(field_name);
    if (!field_name.empty()) text(field_name, name_x, top_base);
    // the caption, centred in the top band between the time stamp and the field name if it fits
    if (!opt_.caption.empty()) {
      const double cw = font.text_width(opt_.caption);
      const double right = field_name.empty() ? W - fh * 0.5 : name_x;
      const double x = std::max(stamp_end + fh, std::min((W - cw) / 2, right - fh - cw));
      if (x + cw <= right - fh) text(opt_.caption, x, top_base);
    }
    // layer colouring: a categorical legend (two swatches) instead of a bar
    if (opt_.color_by == "layer") {
      const int sx0 = sx0_ + sw_ + static_cast<int>(std::lround(fh * 0.6));
      const int side = static_cast<int>(std::lround(fh * 0.9));
      const std::array<const char*, 2> names{"odd", "even"};  // layers counted from the top, 4 d thick
      for (int k = 0; k < 2; ++k) {
        const int y0 = sy0_ + static_cast<int>(std::lround(fh * (0.4 + 1.6 * k)));
        rect(sx0 - 1, y0 - 1, sx0 + side + 1, y0 + side + 1, kTextColor);
        rect(sx0, y0, sx0 + side, y0 + side, cmap_.map(k));
        text(names[static_cast<std::size_t>(k)], sx0 + side + fh * 0.4, y0 + side / 2.0 + mid);
      }
    }
    // colour bar, right band
    if (!field_name.empty() && opt_.color_by != "layer") {
      const int bx0 = sx0_ + sw_ + static_cast<int>(std::lround(fh * 0.6));
      const int bx1 = bx0 + static_cast<int>(std::lround(fh * 0.9));
      const int by0 = sy0_ + static_cast<int>(std::lround(fh * 0.4));
      const int by1 = sy0_ + sh_ - static_cast<int>(std::lround(fh * 0.4));
      rect(bx0 - 1, by0 - 1, bx1 + 1, by1 + 1, kTextColor);  // 1 px frame
      ColorBar bar{bx0, by0, bx1, by1, {}, lo_, hi_};
      for (int y = by0; y < by1; ++y) {
        const double t = (by1 - (y + 0.5)) / (by1 - by0);
        bar.rows.push_back(cmap_.map(t));
      }
      ov.bars.push_back(std::move(bar));
      text(fmt("%.3g", hi_), bx1 + fh * 0.4, by0 + font.ascent() - 1);
      text(fmt("%.3g", lo_), bx1 + fh * 0.4, by1);
    }
    // scale bar, bottom left
    const double view_w = sw_ / s;
    const double L = nice_length(view_w / 5);
    const double bar_y = sy0_ + sh_ + (H - sy0_ - sh_) / 2.0;
    const double thick = std::max(2.0, std::round(static_cast<double>(fh) / 4));
    const double bx = sx0_ + std::round(fh * 0.3), bl = std::round(L * s);
    rect(bx, std::round(bar_y - thick / 2), bx + bl, std::round(bar_y - thick / 2) + thick, kTextColor);
    const std::string scale_label = length_label(L);
    text(scale_label, bx + bl + fh * 0.5, bar_y + mid);
    const double scale_end = std::round(bx + bl + fh * 0.5) + font.text_width(scale_label);
    // chain legend, bottom band, right-aligned, at least fh right of the scale bar's label: the
    // full form if it fits, else the compact one, else none
    if (opt_.force_chains) {
      const ChainLegend lg = chain_legend(opt_.chain_force, mean_fn, opt_.chain_scale == "lithostatic");
      struct Piece {
        std::string text;  // empty: a sample segment at ratio
        double ratio, gap;
      };
      const double seg_len = std::round(fh * 1.2), g_seg = std::round(fh * 0.25), g_entry = std::round(fh * 0.6);
      const auto form = [&](bool compact) {
        std::vector<Piece> p;
        if (!compact) p.push_back({lg.title, 0, std::round(fh * 0.5)});
        for (std::size_t k = 0; k < kChainLegendRatios.size(); ++k) {
          p.push_back({"", kChainLegendRatios[k], g_seg});
          p.push_back({lg.labels[k], 0, g_entry});
        }
        if (compact) {
          p.back().gap = std::round(fh * 0.3);
          p.push_back({lg.compact_tail, 0, 0});
        } else {
          p.back().gap = std::round(fh * 0.8);
          p.push_back({"(" + lg.mean + ")", 0, 0});
        }
        return p;
      };
      const auto width_of = [&](const Piece& q) { return q.text.empty() ? seg_len : font.text_width(q.text); };
      for (const bool compact : {false, true}) {
        const std::vector<Piece> p = form(compact);
        std::vector<double> at;  // each piece's left edge, from the legend's left edge (whole pixels)
        double w = 0;
        for (const Piece& q : p) at.push_back(w), w = std::round(w + width_of(q) + q.gap);
        const double x_begin = W - std::round(fh * 0.5) - w;
        if (x_begin < scale_end + fh) continue;  // no room: try the compact form, then none
        legend_.compact = compact;
        // the samples as wide as those chains are drawn, all narrowed by one factor if the widest
        // would not fit the band
        const double seg_cap = std::round(fh * 1.4);
        const double widest = chain_width_px(kChainLegendRatios.back(), opt_.chain_width, r_mean * s);
        const double narrow = widest > seg_cap ? seg_cap / widest : 1.0;
        std::size_t k = 0;
        for (std::size_t m = 0; m < p.size(); ++m) {
          const double x = x_begin + at[m];
          if (!p[m].text.empty()) {
            text(p[m].text, x, bar_y + mid);
            continue;
          }
          const double hw = narrow * chain_width_px(p[m].ratio, opt_.chain_width, r_mean * s) / 2;
          rects.push_back({x, bar_y, x + seg_len, bar_y, hw, 1.0, rgba(chain_color(p[m].ratio))});
          legend_.samples[k++] = {x, bar_y - hw, x + seg_len, bar_y + hw};
        }
        const double base = std::round(bar_y + mid);
        const double max_hw = narrow * widest / 2;
        legend_.box = {static_cast<int>(x_begin),
                       static_cast<int>(std::floor(std::min(base - font.ascent(), bar_y - max_hw))),
                       static_cast<int>(x_begin + w),
                       static_cast<int>(std::ceil(std::max(base - font.descent(), bar_y + max_hw)))};
        break;
      }
    }
  }
}

}  // namespace qs
