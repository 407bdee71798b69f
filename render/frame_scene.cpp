// The frame renderer's scene stage (render/frame_scene.h): a Frame to a draw list, no GL. The
// overlays (time stamp, colour bar, scale bar, chain legend) are in frame_overlays.cpp.

#include "render/frame_scene.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <unordered_map>

#include "render/font.h"
#include "sim/core.h"
#include "sim/material.h"

namespace qs {

double chain_width_px(double ratio, double chain_width, double r_mean_px) {
  return std::clamp(ratio, 0.2, 3.0) * chain_width * r_mean_px;
}

OverlayBands overlay_bands(int height) {
  OverlayBands b;
  const double fh = std::clamp(static_cast<int>(std::lround(height / 22.0)), 11, 40);
  b.font_px = static_cast<float>(fh);
  b.top = static_cast<int>(std::lround(fh * 1.8)), b.bottom = static_cast<int>(std::lround(fh * 2.2));
  b.right = static_cast<int>(std::lround(fh * 6.5)), b.left = static_cast<int>(std::lround(fh * 0.5));
  return b;
}

int wall_thickness_px(int width, int height) {
  return std::max(3, static_cast<int>(std::lround(std::min(width, height) / 160.0)));
}

RenderOptions fitted_size(const RenderOptions& opt, double box_width, double box_height) {
  RenderOptions o = opt;
  if (o.width != 0) return o;
  const int H = o.height;
  int W = static_cast<int>(std::lround(H * 16.0 / 9.0));
  if (o.camera == "bed" && box_width > 0 && box_height > 0) {
    const OverlayBands b = o.overlays ? overlay_bands(H) : OverlayBands{0, 2, 2, 2, 2};
    const int sh = H - b.top - b.bottom;
    const int min_w = o.overlays ? static_cast<int>(std::lround(14.5 * b.font_px)) : 16;
    for (int pass = 0; pass < 2; ++pass) {  // the wall thickness depends on the width
      const int tw = wall_thickness_px(W, H);
      const double sw = (sh - tw) * box_width / box_height + 2 * tw;
      W = std::clamp(b.left + static_cast<int>(std::ceil(sw)) + b.right, min_w, 3 * H);
    }
  }
  o.width = std::min(kMaxImageSize, W + (W % 2));  // even: H.264 wants it
  return o;
}

FrameScene::FrameScene(const RenderOptions& opt, double box_width, double box_height)
    : opt_(opt), box_w_(box_width), box_h_(box_height), cmap_(Colormap::load(opt.colormap)) {
  check_render_options(opt_);
  if (!(box_w_ > 0) || !std::isfinite(box_w_))
    throw ParameterError("frame renderer: box_width = " + format_number(box_w_) + " is not allowed; allowed: > 0");
  if (!(box_h_ > 0) || !std::isfinite(box_h_))
    throw ParameterError("frame renderer: box_height = " + format_number(box_h_) + " is not allowed; allowed: > 0");
  if (opt_.width == 0) throw ParameterError("frame renderer: width = 0 (auto) must be resolved first (fitted_size)");
  const int W = opt_.width, H = opt_.height;
  wall_px_ = wall_thickness_px(W, H);
  if (opt_.overlays) {
    const OverlayBands b = overlay_bands(H);
    font_ = std::make_shared<const Font>(Font::load(opt_.font, b.font_px));
    sx0_ = b.left, sy0_ = b.top, sw_ = W - b.left - b.right, sh_ = H - b.top - b.bottom;
  } else {
    sx0_ = sy0_ = 2;
    sw_ = W - 4, sh_ = H - 4;
  }
  if (sw_ < 2 * wall_px_ + 8 || sh_ < wall_px_ + 8) {
    throw ParameterError("render options width x height = " + std::to_string(W) + "x" + std::to_string(H) +
                         " is too small" +
                         (opt_.overlays ? " for the overlays (overlays = false, or a larger image)" : ""));
  }
  setup_view(Frame{});
}

void FrameScene::set_box_height(double h) {
  if (!(h > 0) || !std::isfinite(h))
    throw ParameterError("frame renderer: box_height = " + format_number(h) + " is not allowed; allowed: > 0");
  box_h_ = h;
}

void FrameScene::setup_view(const Frame& f) {
  if (opt_.camera == "bed") {
    const double tw = wall_px_;
    scale_ = std::min((sw_ - 2 * tw) / box_w_, (sh_ - tw) / box_h_);
    ox_ = sx0_ + (sw_ - box_w_ * scale_) / 2;
    oy_ = sy0_ + (sh_ - (box_h_ * scale_ + tw)) / 2 + box_h_ * scale_;
    return;
  }
  double cx = box_w_ / 2, cy = box_h_ / 2;
  for (std::size_t k = 0; k < f.material.size() && k < f.x.size() && k < f.y.size(); ++k) {
    if (f.material[k] == 1) {
      cx = f.x[k], cy = f.y[k];
      break;
    }
  }
  scale_ = sw_ / (box_w_ / opt_.zoom);
  ox_ = sx0_ + sw_ / 2.0 - cx * scale_;
  oy_ = sy0_ + sh_ / 2.0 + cy * scale_;
}

namespace {
// Throws ParameterError unless the frame's arrays have the size of frame.x (or are empty where allowed).
void check_frame(const Frame& f) {
  const std::size_t n = f.x.size();
  const auto check_size = [&](std::size_t got, const char* name, bool may_be_empty) {
    if (got != n && !(may_be_empty && got == 0)) {
      throw ParameterError(std::string("frame renderer: frame.") + name + " has " + std::to_string(got) +
                           " entries; expected " + std::to_string(n) + " (the size of frame.x)");
    }
  };
  check_size(f.y.size(), "y", false);
  check_size(f.radius.size(), "radius", false);
  check_size(f.material.size(), "material", true);
  check_size(f.id.size(), "id", true);
  check_size(f.vx.size(), "vx", true);
  check_size(f.vy.size(), "vy", true);
}
}  // namespace

// The frame with its particles found by id (identity when the ids are 0 .. n-1 in order).
struct FrameScene::Indexed {
  const Frame& f;
  std::size_t n;
  bool identity = true;
  std::unordered_map<std::uint32_t, std::size_t> index;
  explicit Indexed(const Frame& fr) : f(fr), n(fr.x.size()) {
    for (std::size_t k = 0; k < f.id.size(); ++k) identity = identity && f.id[k] == k;
    if (!identity) {
      for (std::size_t k = 0; k < n; ++k) index.emplace(f.id[k], k);
    }
  }
  int material(std::size_t k) const { return f.material.empty() ? 0 : f.material[k]; }
  /// The index of particle `id`, n if the frame has none.
  std::size_t find(std::uint32_t id) const {
    if (identity) return id < n ? id : n;
    const auto it = index.find(id);
    return it == index.end() ? n : it->second;
  }
};

// The colour field of every particle (the bed's are the ones coloured).
std::vector<double> FrameScene::color_field(const Indexed& p) const {
  const Frame& f = p.f;
  const std::size_t n = p.n;
  const auto find = [&](std::uint32_t id) { return p.find(id); };
  const auto material = [&](std::size_t k) { return p.material(k); };
  std::vector<double> field(n, 0.0);
  if (opt_.color_by == "contacts") {
    for (const FrameContact& c : f.contacts) {
      const std::size_t i = find(c.i);
      if (i < n) field[i] += 1;
      if (!c.wall) {
        const std::size_t j = find(c.j);
        if (j < n) field[j] += 1;
      }
    }
  } else if (opt_.color_by == "layer") {
    // stripes by the layer each particle started in: 4 mean diameters, alternating 0 / 1
    double dsum = 0, top = -std::numeric_limits<double>::infinity();
    std::size_t nb = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (f.id[k] >= origin_y_.size())
        throw ParameterError("color_by = layer needs the release heights of every particle (frame 0)");
      if (material(k) == 0) dsum += 2 * f.radius[k], ++nb, top = std::max(top, origin_y_[f.id[k]]);
    }
    const double thick = nb ? 4 * dsum / static_cast<double>(nb) : 1.0;
    for (std::size_t k = 0; k < n; ++k)
      field[k] = static_cast<double>(static_cast<long long>(std::floor((top - origin_y_[f.id[k]]) / thick)) % 2);
  } else if (opt_.color_by != "flat") {
    for (std::size_t k = 0; k < n; ++k) {
      const double vx = f.vx.empty() ? 0.0 : f.vx[k], vy = f.vy.empty() ? 0.0 : f.vy[k];
      field[k] = opt_.color_by == "speed" ? std::hypot(vx, vy) : vy;
    }
  }
  return field;
}

// Sets the colour range (the options', else the field's min and max over the bed particles) and
// returns the mean bed radius, m.
double FrameScene::fit_range(const Indexed& p, const std::vector<double>& field) {
  const Frame& f = p.f;
  const std::size_t n = p.n;
  double fmin = std::numeric_limits<double>::infinity(), fmax = -fmin, rsum = 0;
  std::size_t nbed = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (p.material(k) != 0) continue;
    fmin = std::min(fmin, field[k]), fmax = std::max(fmax, field[k]);
    rsum += f.radius[k], ++nbed;
  }
  if (nbed == 0) fmin = 0, fmax = 1;
  if (opt_.color_by == "contacts") fmin = 0, fmax = kContactsRangeMax;  // one range for every frame
  lo_ = std::isnan(opt_.range_min) ? fmin : opt_.range_min;
  hi_ = std::isnan(opt_.range_max) ? fmax : opt_.range_max;
  if (opt_.color_by == "layer") lo_ = 0, hi_ = 1;  // two categories, always the map's two ends
  // a field without spread (a bed at rest, each frame's own range): a 1 mm/s (or 1 contact) wide
  // bar from its value, every grain at the low end, instead of a "0 .. 0" bar
  if (!(hi_ > lo_)) hi_ = lo_ + (opt_.color_by == "contacts" ? 1.0 : 1e-3);
  return nbed > 0 ? rsum / static_cast<double>(nbed) : (n > 0 ? f.radius[0] : 1e-3);
}

// The discs: bed and wall material first, then the intruder(s) on top; those out of view skipped.
void FrameScene::add_discs(const Indexed& p, const std::vector<double>& field, std::vector<Disc>& discs) const {
  const Frame& f = p.f;
  const std::size_t n = p.n;
  const double s = scale_;
  discs.reserve(n);
  const double vx0 = sx0_, vy0 = sy0_, vx1 = sx0_ + sw_, vy1 = sy0_ + sh_;
  const auto visible = [&](double px, double py, double r) {
    return px + r >= vx0 && px - r <= vx1 && py + r >= vy0 && py - r <= vy1;
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t k = 0; k < n; ++k) {
      const int m = p.material(k);
      if ((m == 1) != (pass == 1)) continue;
      const double px = ox_ + f.x[k] * s, py = oy_ - f.y[k] * s, r = f.radius[k] * s;
      if (!visible(px, py, r + 1)) continue;
      Disc d{px, py, r, 0.0, {}, {}};
      Rgb fill = kWallColor, rim = kWallColor;
      if (m == 1) {  // a white halo, then the disc with its dark rim: it stands out on any colouring
        discs.push_back({px, py, r + 2.0, 0.0, rgba(kIntruderHalo), rgba(kIntruderHalo)});
        fill = kIntruderFill, rim = kIntruderRim, d.rim = 2.0;
      } else if (m == 0) {
        if (opt_.color_by == "flat") {
          fill = kFlatColor;
        } else {
          const double t = hi_ > lo_ ? (field[k] - lo_) / (hi_ - lo_) : 0.0;
          fill = cmap_.map(t);
        }
        rim = fill;
      }
      d.fill = rgba(fill), d.rim_color = rgba(rim);
      discs.push_back(d);
    }
  }
}

// chain_scale = lithostatic: F_lith(z) = sigma_b g max(z, d_p) d_p for every contact of the frame
// (render_options.h), z the depth of the contact's midpoint (as drawn: halfway to the floor for a
// floor contact, the particle's centre for a side-wall one) below the bed's surface. The surface is
// the median, over columns one d_p wide, of the highest bed particle's top (one splashed grain
// does not move it); sigma_b the mass of the bed particles below it per unit area of the plane.
std::vector<double> FrameScene::lithostatic_forces(const Indexed& p, double r_mean) const {
  const Frame& f = p.f;
  const std::size_t n = p.n;
  const double dp = 2 * r_mean;
  const std::size_t ncol = static_cast<std::size_t>(std::max(1.0, std::ceil(box_w_ / dp)));
  std::vector<double> col_top(ncol, -std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < n; ++k) {
    if (p.material(k) != 0) continue;
    const double c = std::clamp(std::floor(f.x[k] / dp), 0.0, static_cast<double>(ncol - 1));
    double& t = col_top[static_cast<std::size_t>(c)];
    t = std::max(t, f.y[k] + f.radius[k]);
  }
  std::vector<double> tops;
  for (double t : col_top)
    if (std::isfinite(t)) tops.push_back(t);
  double surface = 0;
  if (!tops.empty()) {
    std::nth_element(tops.begin(), tops.begin() + static_cast<std::ptrdiff_t>(tops.size() / 2), tops.end());
    surface = tops[tops.size() / 2];
  }
  double mass = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (p.material(k) == 0 && f.y[k] <= surface) mass += sphere_mass(f.radius[k], opt_.bed_density);
  const double sigma_b = surface > 0 ? mass / (box_w_ * surface) : 0.0;  // kg/m^2
  std::vector<double> out;
  out.reserve(f.contacts.size());
  for (const FrameContact& c : f.contacts) {
    const std::size_t i = p.find(c.i), j = c.wall ? n : p.find(c.j);
    double y = i < n ? f.y[i] : surface;
    if (i < n && c.wall && c.j == 0) y = f.y[i] / 2;  // halfway to the floor, as drawn
    if (i < n && j < n) y = (f.y[i] + f.y[j]) / 2;
    out.push_back(sigma_b * kLithostaticGravity * std::max(surface - y, dp) * dp);
  }
  return out;
}

// The force chains (select_chains), centre to centre or to the wall; those out of view skipped.
void FrameScene::add_chains(const Indexed& p, double r_mean, std::vector<Segment>& chains) const {
  const Frame& f = p.f;
  const std::size_t n = p.n;
  const double s = scale_;
  const double vx0 = sx0_, vy0 = sy0_, vx1 = sx0_ + sw_, vy1 = sy0_ + sh_;
  {
    std::vector<double> lith;  // chain_scale = lithostatic: F_lith(z) of each contact, N
    if (opt_.chain_scale == "lithostatic") lith = lithostatic_forces(p, r_mean);
    const std::vector<ChainPick> picks = select_chains(f.contacts, opt_, &lith);
    chains.reserve(picks.size());
    for (const ChainPick& pick : picks) {
      const FrameContact& c = f.contacts[pick.contact];
      const double ratio = pick.ratio;
      const std::size_t i = p.find(c.i);
      if (i >= n) continue;
      double x1 = 0, y1 = 0;
      if (c.wall) {
        if (c.j == 0) {
          x1 = f.x[i], y1 = 0;
        } else if (c.j == 1) {
          x1 = 0, y1 = f.y[i];
        } else if (c.j == 2) {
          x1 = box_w_, y1 = f.y[i];
        } else {
          continue;
        }
      } else {
        const std::size_t j = p.find(c.j);
        if (j >= n) continue;
        x1 = f.x[j], y1 = f.y[j];
      }
      const double px0 = ox_ + f.x[i] * s, py0 = oy_ - f.y[i] * s;
      const double px1 = ox_ + x1 * s, py1 = oy_ - y1 * s;
      if (std::max(px0, px1) < vx0 - 4 || std::min(px0, px1) > vx1 + 4 || std::max(py0, py1) < vy0 - 4 ||
          std::min(py0, py1) > vy1 + 4) {
        continue;
      }
      const double width = chain_width_px(ratio, opt_.chain_width, r_mean * s);
      chains.push_back({px0, py0, px1, py1, width / 2, 1.0, rgba(chain_color(ratio))});
    }
  }
}

// The container: floor and side walls as bars outside the box (the top is open).
void FrameScene::add_walls(std::vector<Segment>& walls) const {
  const double s = scale_;
  {
    const double tw = wall_px_;
    const double xl = ox_, xr = ox_ + box_w_ * s, yf = oy_, yt = oy_ - box_h_ * s;
    const auto wc = rgba(kWallColor);
    const auto bar = [&](double x0, double y0, double x1, double y1, double hw) {
      walls.push_back({x0, y0, x1, y1, hw, 1.0, wc});
    };
    bar(xl - tw, yf + tw / 2, xr + tw, yf + tw / 2, tw / 2);  // floor
    bar(xl - tw / 2, yf + tw, xl - tw / 2, yt, tw / 2);       // left
    bar(xr + tw / 2, yf + tw, xr + tw / 2, yt, tw / 2);       // right
  }
}

DrawList FrameScene::build(const Frame& f) {
  check_frame(f);
  setup_view(f);
  const Indexed p(f);
  const std::vector<double> field = color_field(p);
  const double r_mean = fit_range(p, field);

  DrawList out;
  out.width = opt_.width, out.height = opt_.height, out.background = kBackground, out.font = font_;
  const std::array<int, 4> area = scene_area();
  out.batches.push_back({"scene", area, {}, {}, {}, {}});
  out.batches.push_back({"walls", area, {}, {}, {}, {}});
  out.batches.push_back({"overlays", std::nullopt, {}, {}, {}, {}});
  add_discs(p, field, out.batches[0].discs);
  add_chains(p, r_mean, out.batches[0].segments);
  add_walls(out.batches[1].segments);
  add_overlays(f, r_mean, out.batches[2]);
  return out;
}

}  // namespace qs
