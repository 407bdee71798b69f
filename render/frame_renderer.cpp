#include "render/frame_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <unordered_map>

#include "render/gl_util.h"
#include "sim/core.h"

namespace qs {

namespace {

// ---- instance layouts (what the vertex shaders read, one record per quad) ----
struct DiscInst {
  float cx, cy, r;  // centre and radius, pixels (y down)
  float rim;        // rim width, pixels (0: none)
  std::uint8_t fill[4];
  std::uint8_t rimc[4];
};
struct SegInst {
  float x0, y0, x1, y1;  // ends, pixels
  float hw;              // half width, pixels
  float feather;         // 0: hard edges; 1: a 1 px coverage ramp across
  std::uint8_t color[4];
};
struct GlyphInst {
  float x0, y0, x1, y1;
  float s0, t0, s1, t1;
  std::uint8_t color[4];
};
static_assert(sizeof(DiscInst) == 24 && sizeof(SegInst) == 28 && sizeof(GlyphInst) == 36);

// Pixel coordinates (y down) to clip space; the quad's corner from gl_VertexID (triangle strip).
using glu::kCommonVs;

constexpr const char* kDiscVs =
    "layout(location = 0) in vec3 a_disc;\n"
    "layout(location = 1) in float a_rim;\n"
    "layout(location = 2) in vec4 a_fill;\n"
    "layout(location = 3) in vec4 a_rimc;\n"
    "out vec2 v_local;\n"
    "flat out float v_r;\n"
    "flat out float v_rim;\n"
    "flat out vec4 v_fill;\n"
    "flat out vec4 v_rimc;\n"
    "void main() {\n"
    "  float ext = a_disc.z + 1.0;\n"
    "  v_local = (corner() * 2.0 - 1.0) * ext;\n"
    "  v_r = a_disc.z; v_rim = a_rim; v_fill = a_fill; v_rimc = a_rimc;\n"
    "  gl_Position = to_clip(a_disc.xy + v_local);\n"
    "}\n";
constexpr const char* kDiscFs =
    "#version 330 core\n"
    "in vec2 v_local;\n"
    "flat in float v_r;\n"
    "flat in float v_rim;\n"
    "flat in vec4 v_fill;\n"
    "flat in vec4 v_rimc;\n"
    "out vec4 frag;\n"
    "void main() {\n"
    "  float d = length(v_local) - v_r;\n"  // signed distance to the edge, pixels
    "  float a = clamp(0.5 - d, 0.0, 1.0);\n"
    "  if (a <= 0.0) discard;\n"
    "  float inner = v_rim > 0.0 ? clamp(0.5 - (d + v_rim), 0.0, 1.0) : 1.0;\n"
    "  frag = vec4(mix(v_rimc.rgb, v_fill.rgb, inner) * a, a);\n"  // premultiplied
    "}\n";

using glu::kSegFs;
using glu::kSegVs;
using glu::kTextFs;
using glu::kTextVs;

// shared helpers (render/gl_util.h), named for this file's messages
unsigned link_program(const GlFunctions& gl, const char* vs_body, const char* fs, const char* what) {
  return glu::link_program(gl, kCommonVs, vs_body, fs, "frame renderer", what);
}
using glu::Attr;
using glu::make_layer;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::array<std::uint8_t, 4> rgba(const Rgb& c, std::uint8_t a = 255) { return {c[0], c[1], c[2], a}; }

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

// A chain's width, pixels, at ratio = |Fn| / F_ref (r_mean_px: the mean bed radius in pixels).
double chain_width_px(double ratio, double chain_width, double r_mean_px) {
  return std::clamp(ratio, 0.2, 3.0) * chain_width * r_mean_px;
}

std::string length_label(double L) {
  if (L >= 1.0) return fmt("%g m", L);
  if (L >= 0.01) return fmt("%g cm", std::round(L * 100.0 * 1e6) / 1e6);
  return fmt("%g mm", std::round(L * 1000.0 * 1e6) / 1e6);
}

}  // namespace

namespace {
RenderOptions checked(const RenderOptions& o, const GlContext& ctx, double bw, double bh) {
  check_render_options(o);
  if (!(bw > 0) || !std::isfinite(bw))
    throw ParameterError("frame renderer: box_width = " + format_number(bw) + " is not allowed; allowed: > 0");
  if (!(bh > 0) || !std::isfinite(bh))
    throw ParameterError("frame renderer: box_height = " + format_number(bh) + " is not allowed; allowed: > 0");
  if (ctx.width() != o.width || ctx.height() != o.height) {
    throw ParameterError("render options width x height = " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         " must equal the GL context's framebuffer " + std::to_string(ctx.width()) + "x" +
                         std::to_string(ctx.height()));
  }
  return o;
}
}  // namespace

FrameRenderer::FrameRenderer(GlContext& ctx, const RenderOptions& opt, double box_width, double box_height)
    : ctx_(ctx),
      opt_(checked(opt, ctx, box_width, box_height)),
      box_w_(box_width),
      box_h_(box_height),
      cmap_(Colormap::load(opt.colormap)) {
  const int W = opt_.width, H = opt_.height;
  wall_px_ = std::max(3, static_cast<int>(std::lround(std::min(W, H) / 160.0)));
  if (opt_.overlays) {
    const float fh = static_cast<float>(std::clamp(static_cast<int>(std::lround(H / 22.0)), 11, 40));
    font_ = Font::load(opt_.font, fh);
    const int top = static_cast<int>(std::lround(fh * 1.8)), bottom = static_cast<int>(std::lround(fh * 2.2));
    const int right = static_cast<int>(std::lround(fh * 6.5)), left = static_cast<int>(std::lround(fh * 0.5));
    sx0_ = left, sy0_ = top, sw_ = W - left - right, sh_ = H - top - bottom;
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

  ctx_.make_current();
  const GlFunctions& gl = ctx_.gl();
  prog_disc_ = link_program(gl, kDiscVs, kDiscFs, "disc");
  prog_seg_ = link_program(gl, kSegVs, kSegFs, "segment");
  prog_text_ = link_program(gl, kTextVs, kTextFs, "text");
  u_disc_vp_ = gl.glGetUniformLocation(prog_disc_, "u_viewport");
  u_seg_vp_ = gl.glGetUniformLocation(prog_seg_, "u_viewport");
  u_text_vp_ = gl.glGetUniformLocation(prog_text_, "u_viewport");
  u_text_atlas_ = gl.glGetUniformLocation(prog_text_, "u_atlas");

  make_layer(gl, discs_.vao, discs_.vbo, sizeof(DiscInst),
             {{0, 3, GL_FLOAT, offsetof(DiscInst, cx)},
              {1, 1, GL_FLOAT, offsetof(DiscInst, rim)},
              {2, 4, GL_UNSIGNED_BYTE, offsetof(DiscInst, fill)},
              {3, 4, GL_UNSIGNED_BYTE, offsetof(DiscInst, rimc)}});
  for (Layer* l : {&chains_, &walls_, &rects_}) {
    make_layer(gl, l->vao, l->vbo, sizeof(SegInst),
               {{0, 4, GL_FLOAT, offsetof(SegInst, x0)},
                {1, 2, GL_FLOAT, offsetof(SegInst, hw)},
                {2, 4, GL_UNSIGNED_BYTE, offsetof(SegInst, color)}});
  }
  make_layer(gl, glyphs_.vao, glyphs_.vbo, sizeof(GlyphInst),
             {{0, 4, GL_FLOAT, offsetof(GlyphInst, x0)},
              {1, 4, GL_FLOAT, offsetof(GlyphInst, s0)},
              {2, 4, GL_UNSIGNED_BYTE, offsetof(GlyphInst, color)}});
  if (font_) {
    gl.glGenTextures(1, &atlas_tex_);
    gl.glActiveTexture(GL_TEXTURE0);
    gl.glBindTexture(GL_TEXTURE_2D, atlas_tex_);
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, font_->atlas_width(), font_->atlas_height(), 0, GL_RED, GL_UNSIGNED_BYTE,
                    font_->atlas().data());
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl.glBindTexture(GL_TEXTURE_2D, 0);
  }
  const GLenum err = gl.glGetError();
  if (err != GL_NO_ERROR) throw GlError("frame renderer: GL error " + std::to_string(err) + " while setting up");
}

FrameRenderer::~FrameRenderer() {
  try {
    ctx_.make_current();
  } catch (...) {
    return;  // the GL objects go with the context
  }
  const GlFunctions& gl = ctx_.gl();
  for (Layer* l : {&discs_, &chains_, &walls_, &rects_, &glyphs_}) {
    gl.glDeleteBuffers(1, &l->vbo);
    gl.glDeleteVertexArrays(1, &l->vao);
  }
  if (atlas_tex_) gl.glDeleteTextures(1, &atlas_tex_);
  for (unsigned p : {prog_disc_, prog_seg_, prog_text_}) gl.glDeleteProgram(p);
}

void FrameRenderer::set_box_height(double h) {
  if (!(h > 0) || !std::isfinite(h))
    throw ParameterError("frame renderer: box_height = " + format_number(h) + " is not allowed; allowed: > 0");
  box_h_ = h;
}

void FrameRenderer::setup_view(const Frame& f) {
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

void FrameRenderer::upload(const Layer& l, const void* data, std::size_t bytes) {
  const GlFunctions& gl = ctx_.gl();
  gl.glBindBuffer(GL_ARRAY_BUFFER, l.vbo);
  // A new data store each frame (orphaning): no wait on the previous frame's draws.
  gl.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, GL_STREAM_DRAW);
}

Image FrameRenderer::render(const Frame& f) {
  // ---- check the frame ----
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
  const auto material = [&](std::size_t k) -> int { return f.material.empty() ? 0 : f.material[k]; };

  setup_view(f);
  const double s = scale_;
  const int W = opt_.width, H = opt_.height;

  // id -> index (identity when the ids are 0 .. n-1 in order)
  bool identity = true;
  for (std::size_t k = 0; k < f.id.size(); ++k) identity = identity && f.id[k] == k;
  std::unordered_map<std::uint32_t, std::size_t> index;
  if (!identity) {
    for (std::size_t k = 0; k < n; ++k) index.emplace(f.id[k], k);
  }
  const auto find = [&](std::uint32_t id) -> std::size_t {
    if (identity) return id < n ? id : n;
    const auto it = index.find(id);
    return it == index.end() ? n : it->second;
  };

  // ---- the colour field over the bed particles ----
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
  double fmin = std::numeric_limits<double>::infinity(), fmax = -fmin, rsum = 0;
  std::size_t nbed = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (material(k) != 0) continue;
    fmin = std::min(fmin, field[k]), fmax = std::max(fmax, field[k]);
    rsum += f.radius[k], ++nbed;
  }
  if (nbed == 0) fmin = 0, fmax = 1;
  lo_ = std::isnan(opt_.range_min) ? fmin : opt_.range_min;
  hi_ = std::isnan(opt_.range_max) ? fmax : opt_.range_max;
  const double r_mean = nbed > 0 ? rsum / static_cast<double>(nbed) : (n > 0 ? f.radius[0] : 1e-3);

  // ---- discs: bed and wall material first, then the intruder(s) on top ----
  std::vector<DiscInst> discs;
  discs.reserve(n);
  const double vx0 = sx0_, vy0 = sy0_, vx1 = sx0_ + sw_, vy1 = sy0_ + sh_;
  const auto visible = [&](double px, double py, double r) {
    return px + r >= vx0 && px - r <= vx1 && py + r >= vy0 && py - r <= vy1;
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t k = 0; k < n; ++k) {
      const int m = material(k);
      if ((m == 1) != (pass == 1)) continue;
      const double px = ox_ + f.x[k] * s, py = oy_ - f.y[k] * s, r = f.radius[k] * s;
      if (!visible(px, py, r + 1)) continue;
      DiscInst d{static_cast<float>(px), static_cast<float>(py), static_cast<float>(r), 0.0f, {}, {}};
      Rgb fill = kWallColor, rim = kWallColor;
      if (m == 1) {
        fill = kIntruderFill, rim = kIntruderRim, d.rim = 2.0f;
      } else if (m == 0) {
        if (opt_.color_by == "flat") {
          fill = kFlatColor;
        } else {
          const double t = hi_ > lo_ ? (field[k] - lo_) / (hi_ - lo_) : 0.0;
          fill = cmap_.map(t);
        }
        rim = fill;
      }
      const auto fc = rgba(fill), rc = rgba(rim);
      std::copy(fc.begin(), fc.end(), d.fill);
      std::copy(rc.begin(), rc.end(), d.rimc);
      discs.push_back(d);
    }
  }

  // ---- force chains ----
  const double mean_fn = mean_normal_force(f.contacts);
  std::vector<SegInst> chains;
  {
    const std::vector<ChainPick> picks = select_chains(f.contacts, opt_);
    chains.reserve(picks.size());
    for (const ChainPick& pick : picks) {
      const FrameContact& c = f.contacts[pick.contact];
      const double ratio = pick.ratio;
      const std::size_t i = find(c.i);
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
        const std::size_t j = find(c.j);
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
      const auto col = rgba(chain_color(ratio));
      SegInst q{static_cast<float>(px0),
                static_cast<float>(py0),
                static_cast<float>(px1),
                static_cast<float>(py1),
                static_cast<float>(width / 2),
                1.0f,
                {}};
      std::copy(col.begin(), col.end(), q.color);
      chains.push_back(q);
    }
  }

  // ---- walls: bars outside the box ----
  std::vector<SegInst> walls;
  {
    const double tw = wall_px_;
    const double xl = ox_, xr = ox_ + box_w_ * s, yf = oy_, yt = oy_ - box_h_ * s;
    const auto wc = rgba(kWallColor);
    const auto bar = [&](double x0, double y0, double x1, double y1, double hw) {
      SegInst q{static_cast<float>(x0),
                static_cast<float>(y0),
                static_cast<float>(x1),
                static_cast<float>(y1),
                static_cast<float>(hw),
                1.0f,
                {}};
      std::copy(wc.begin(), wc.end(), q.color);
      walls.push_back(q);
    };
    bar(xl - tw, yf + tw / 2, xr + tw, yf + tw / 2, tw / 2);  // floor
    bar(xl - tw / 2, yf + tw, xl - tw / 2, yt, tw / 2);       // left
    bar(xr + tw / 2, yf + tw, xr + tw / 2, yt, tw / 2);       // right
  }

  // ---- overlays ----
  legend_ = {};
  std::vector<SegInst> rects;
  std::vector<GlyphInst> glyphs;
  if (font_) {
    const Font& font = *font_;
    const float fh = font.pixel_height();
    const auto tc = rgba(kTextColor);
    const auto text = [&](const std::string& str, double x, double baseline) {
      for (const GlyphQuad& g :
           font.layout(str, static_cast<float>(std::round(x)), static_cast<float>(std::round(baseline)))) {
        GlyphInst q{g.x0, g.y0, g.x1, g.y1, g.s0, g.t0, g.s1, g.t1, {}};
        std::copy(tc.begin(), tc.end(), q.color);
        glyphs.push_back(q);
      }
    };
    const auto rect = [&](double x0, double y0, double x1, double y1, const Rgb& c) {  // axis-aligned, hard edges
      const auto cc = rgba(c);
      SegInst q{static_cast<float>(x0),
                static_cast<float>((y0 + y1) / 2),
                static_cast<float>(x1),
                static_cast<float>((y0 + y1) / 2),
                static_cast<float>((y1 - y0) / 2),
                0.0f,
                {}};
      std::copy(cc.begin(), cc.end(), q.color);
      rects.push_back(q);
    };
    const double mid = (font.ascent() + font.descent()) / 2;  // baseline offset that centres digits
    // time stamp, top left; field name, top right
    const double top_base = sy0_ / 2.0 + mid;
    text(fmt("t = %.4f s", f.time), sx0_ + fh * 0.3, top_base);
    std::string field_name;
    if (opt_.color_by == "speed") field_name = "speed (m/s)";
    if (opt_.color_by == "vy") field_name = "vy (m/s)";
    if (opt_.color_by == "contacts") field_name = "contacts";
    if (opt_.color_by == "layer") field_name = "origin layer";
    if (!field_name.empty()) text(field_name, W - fh * 0.5 - font.text_width(field_name), top_base);
    // colour bar, right band
    if (!field_name.empty()) {
      const int bx0 = sx0_ + sw_ + static_cast<int>(std::lround(fh * 0.6));
      const int bx1 = bx0 + static_cast<int>(std::lround(fh * 0.9));
      const int by0 = sy0_ + static_cast<int>(std::lround(fh * 0.4));
      const int by1 = sy0_ + sh_ - static_cast<int>(std::lround(fh * 0.4));
      rect(bx0 - 1, by0 - 1, bx1 + 1, by1 + 1, kTextColor);  // 1 px frame
      for (int y = by0; y < by1; ++y) {
        const double t = (by1 - (y + 0.5)) / (by1 - by0);
        rect(bx0, y, bx1, y + 1, cmap_.map(t));
      }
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
      const ChainLegend lg = chain_legend(opt_.chain_force, mean_fn);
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
          const auto col = rgba(chain_color(p[m].ratio));
          SegInst si{static_cast<float>(x),
                     static_cast<float>(bar_y),
                     static_cast<float>(x + seg_len),
                     static_cast<float>(bar_y),
                     static_cast<float>(hw),
                     1.0f,
                     {}};
          std::copy(col.begin(), col.end(), si.color);
          rects.push_back(si);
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

  // ---- draw ----
  ctx_.make_current();
  const GlFunctions& gl = ctx_.gl();
  gl.glBindFramebuffer(GL_FRAMEBUFFER, ctx_.framebuffer());
  gl.glViewport(0, 0, W, H);
  gl.glDisable(GL_DEPTH_TEST);
  gl.glDisable(GL_SCISSOR_TEST);
  gl.glClearColor(kBackground[0] / 255.0f, kBackground[1] / 255.0f, kBackground[2] / 255.0f, 1.0f);
  gl.glClear(GL_COLOR_BUFFER_BIT);
  gl.glEnable(GL_BLEND);
  gl.glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  // the scene stays inside its area (the overlay bands are never covered)
  gl.glEnable(GL_SCISSOR_TEST);
  gl.glScissor(sx0_, H - (sy0_ + sh_), sw_, sh_);
  const float vp[2] = {static_cast<float>(W), static_cast<float>(H)};

  const auto draw = [&](unsigned prog, int u_vp, const Layer& l, const void* data, std::size_t count,
                        std::size_t size) {
    if (count == 0) return;
    gl.glUseProgram(prog);
    gl.glUniform2f(u_vp, vp[0], vp[1]);
    gl.glBindVertexArray(l.vao);
    upload(l, data, count * size);
    gl.glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(count));
  };
  draw(prog_disc_, u_disc_vp_, discs_, discs.data(), discs.size(), sizeof(DiscInst));
  draw(prog_seg_, u_seg_vp_, chains_, chains.data(), chains.size(), sizeof(SegInst));
  draw(prog_seg_, u_seg_vp_, walls_, walls.data(), walls.size(), sizeof(SegInst));
  gl.glDisable(GL_SCISSOR_TEST);
  draw(prog_seg_, u_seg_vp_, rects_, rects.data(), rects.size(), sizeof(SegInst));
  if (!glyphs.empty()) {
    gl.glActiveTexture(GL_TEXTURE0);
    gl.glBindTexture(GL_TEXTURE_2D, atlas_tex_);
    gl.glUseProgram(prog_text_);
    gl.glUniform1i(u_text_atlas_, 0);
    draw(prog_text_, u_text_vp_, glyphs_, glyphs.data(), glyphs.size(), sizeof(GlyphInst));
    gl.glBindTexture(GL_TEXTURE_2D, 0);
  }
  gl.glBindVertexArray(0);
  gl.glUseProgram(0);
  gl.glDisable(GL_BLEND);
  const GLenum err = gl.glGetError();
  if (err != GL_NO_ERROR) throw GlError("frame renderer: GL error " + std::to_string(err) + " while drawing");

  return glu::read_rgb(ctx_);
}

}  // namespace qs
