// The GL stage (render/gl_draw.h): any draw list into the context's framebuffer.

#include "render/gl_draw.h"

#include <cstddef>
#include <cstdint>

#include "render/font.h"
#include "render/gl_context.h"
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

// GLSL 330 core shared by the frame renderer and the plots: a prelude (pixel -> clip space, the
// quad corner of gl_VertexID), thick segments as quads with 1 px soft edges, and text glyphs
// sampled from an 8-bit atlas; all output premultiplied alpha.
constexpr const char* kCommonVs =
    "#version 330 core\n"
    "uniform vec2 u_viewport;\n"
    "vec4 to_clip(vec2 p) { return vec4(p.x / u_viewport.x * 2.0 - 1.0, 1.0 - p.y / u_viewport.y * 2.0, 0.0, 1.0); }\n"
    "vec2 corner() { return vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)); }\n";

constexpr const char* kSegVs =
    "layout(location = 0) in vec4 a_ends;\n"
    "layout(location = 1) in vec2 a_w;\n"
    "layout(location = 2) in vec4 a_color;\n"
    "out float v_across;\n"
    "flat out float v_hw;\n"
    "flat out float v_feather;\n"
    "flat out vec4 v_color;\n"
    "void main() {\n"
    "  vec2 c = corner();\n"
    "  vec2 d = a_ends.zw - a_ends.xy;\n"
    "  float len = length(d);\n"
    "  vec2 dir = len > 0.0 ? d / len : vec2(1.0, 0.0);\n"
    "  vec2 n = vec2(-dir.y, dir.x);\n"
    "  float across = (c.y * 2.0 - 1.0) * (a_w.x + a_w.y);\n"
    "  v_across = across; v_hw = a_w.x; v_feather = a_w.y; v_color = a_color;\n"
    "  gl_Position = to_clip(a_ends.xy + d * c.x + n * across);\n"
    "}\n";
constexpr const char* kSegFs =
    "#version 330 core\n"
    "in float v_across;\n"
    "flat in float v_hw;\n"
    "flat in float v_feather;\n"
    "flat in vec4 v_color;\n"
    "out vec4 frag;\n"
    "void main() {\n"
    "  float a = v_feather > 0.0 ? clamp((v_hw - abs(v_across)) / v_feather + 0.5, 0.0, 1.0) : 1.0;\n"
    "  a *= v_color.a;\n"
    "  if (a <= 0.0) discard;\n"
    "  frag = vec4(v_color.rgb * a, a);\n"
    "}\n";

constexpr const char* kTextVs =
    "layout(location = 0) in vec4 a_rect;\n"
    "layout(location = 1) in vec4 a_uv;\n"
    "layout(location = 2) in vec4 a_color;\n"
    "out vec2 v_uv;\n"
    "flat out vec4 v_color;\n"
    "void main() {\n"
    "  vec2 c = corner();\n"
    "  v_uv = mix(a_uv.xy, a_uv.zw, c);\n"
    "  v_color = a_color;\n"
    "  gl_Position = to_clip(mix(a_rect.xy, a_rect.zw, c));\n"
    "}\n";
constexpr const char* kTextFs =
    "#version 330 core\n"
    "uniform sampler2D u_atlas;\n"
    "in vec2 v_uv;\n"
    "flat in vec4 v_color;\n"
    "out vec4 frag;\n"
    "void main() {\n"
    "  float a = texture(u_atlas, v_uv).r * v_color.a;\n"
    "  if (a <= 0.0) discard;\n"
    "  frag = vec4(v_color.rgb * a, a);\n"
    "}\n";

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

void put(std::uint8_t (&dst)[4], const Rgba& c) {
  for (int k = 0; k < 4; ++k) dst[k] = c[static_cast<std::size_t>(k)];
}
float f32(double v) { return static_cast<float>(v); }

SegInst seg_inst(const Segment& s) {
  SegInst q{f32(s.x0), f32(s.y0), f32(s.x1), f32(s.y1), f32(s.hw), f32(s.feather), {}};
  put(q.color, s.color);
  return q;
}

}  // namespace

GlDrawer::GlDrawer(GlContext& ctx, std::string owner) : ctx_(ctx), owner_(std::move(owner)) {
  ctx_.make_current();
  const GlFunctions& gl = ctx_.gl();
  const char* who = owner_.c_str();
  prog_disc_ = glu::link_program(gl, kCommonVs, kDiscVs, kDiscFs, who, "disc");
  prog_seg_ = glu::link_program(gl, kCommonVs, kSegVs, kSegFs, who, "segment");
  prog_text_ = glu::link_program(gl, kCommonVs, kTextVs, kTextFs, who, "text");
  u_disc_vp_ = gl.glGetUniformLocation(prog_disc_, "u_viewport");
  u_seg_vp_ = gl.glGetUniformLocation(prog_seg_, "u_viewport");
  u_text_vp_ = gl.glGetUniformLocation(prog_text_, "u_viewport");
  u_text_atlas_ = gl.glGetUniformLocation(prog_text_, "u_atlas");
  glu::make_layer(gl, discs_.vao, discs_.vbo, sizeof(DiscInst),
                  {{0, 3, GL_FLOAT, offsetof(DiscInst, cx)},
                   {1, 1, GL_FLOAT, offsetof(DiscInst, rim)},
                   {2, 4, GL_UNSIGNED_BYTE, offsetof(DiscInst, fill)},
                   {3, 4, GL_UNSIGNED_BYTE, offsetof(DiscInst, rimc)}});
  glu::make_layer(gl, segs_.vao, segs_.vbo, sizeof(SegInst),
                  {{0, 4, GL_FLOAT, offsetof(SegInst, x0)},
                   {1, 2, GL_FLOAT, offsetof(SegInst, hw)},
                   {2, 4, GL_UNSIGNED_BYTE, offsetof(SegInst, color)}});
  glu::make_layer(gl, glyphs_.vao, glyphs_.vbo, sizeof(GlyphInst),
                  {{0, 4, GL_FLOAT, offsetof(GlyphInst, x0)},
                   {1, 4, GL_FLOAT, offsetof(GlyphInst, s0)},
                   {2, 4, GL_UNSIGNED_BYTE, offsetof(GlyphInst, color)}});
  const GLenum err = gl.glGetError();
  if (err != GL_NO_ERROR) throw GlError(owner_ + ": GL error " + std::to_string(err) + " while setting up");
}

GlDrawer::~GlDrawer() {
  try {
    ctx_.make_current();
  } catch (...) {
    return;  // the GL objects go with the context
  }
  const GlFunctions& gl = ctx_.gl();
  for (Layer* l : {&discs_, &segs_, &glyphs_}) {
    gl.glDeleteBuffers(1, &l->vbo);
    gl.glDeleteVertexArrays(1, &l->vao);
  }
  if (atlas_tex_) gl.glDeleteTextures(1, &atlas_tex_);
  for (unsigned p : {prog_disc_, prog_seg_, prog_text_}) gl.glDeleteProgram(p);
}

void GlDrawer::upload(const Layer& l, const void* data, std::size_t bytes) const {
  const GlFunctions& gl = ctx_.gl();
  gl.glBindBuffer(GL_ARRAY_BUFFER, l.vbo);
  // A new data store each draw (orphaning): no wait on the previous frame's draws.
  gl.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, GL_STREAM_DRAW);
}

void GlDrawer::use_font(const std::shared_ptr<const Font>& font) {
  if (font == atlas_font_) return;
  const GlFunctions& gl = ctx_.gl();
  if (!atlas_tex_) gl.glGenTextures(1, &atlas_tex_);
  gl.glActiveTexture(GL_TEXTURE0);
  gl.glBindTexture(GL_TEXTURE_2D, atlas_tex_);
  gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, font->atlas_width(), font->atlas_height(), 0, GL_RED, GL_UNSIGNED_BYTE,
                  font->atlas().data());
  gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  gl.glBindTexture(GL_TEXTURE_2D, 0);
  atlas_font_ = font;
}

Image GlDrawer::draw(const DrawList& list) {
  const int W = list.width, H = list.height;
  if (ctx_.width() != W || ctx_.height() != H) {
    throw ParameterError(owner_ + ": the draw list is " + std::to_string(W) + "x" + std::to_string(H) +
                         " but the GL context is " + std::to_string(ctx_.width()) + "x" +
                         std::to_string(ctx_.height()));
  }
  ctx_.make_current();
  const GlFunctions& gl = ctx_.gl();
  bool any_text = false;
  for (const DrawBatch& b : list.batches) any_text = any_text || !b.texts.empty();
  if (any_text) {
    if (!list.font) throw ParameterError(owner_ + ": the draw list has texts but no font");
    use_font(list.font);
  }

  gl.glBindFramebuffer(GL_FRAMEBUFFER, ctx_.framebuffer());
  gl.glViewport(0, 0, W, H);
  gl.glDisable(GL_DEPTH_TEST);
  gl.glDisable(GL_SCISSOR_TEST);
  const Rgb& bg = list.background;
  gl.glClearColor(bg[0] / 255.0f, bg[1] / 255.0f, bg[2] / 255.0f, 1.0f);
  gl.glClear(GL_COLOR_BUFFER_BIT);
  gl.glEnable(GL_BLEND);
  gl.glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

  const auto run = [&](unsigned prog, int u_vp, const Layer& l, const void* data, std::size_t count, std::size_t size) {
    if (count == 0) return;
    gl.glUseProgram(prog);
    gl.glUniform2f(u_vp, static_cast<float>(W), static_cast<float>(H));
    gl.glBindVertexArray(l.vao);
    upload(l, data, count * size);
    gl.glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(count));
  };
  std::vector<DiscInst> discs;
  std::vector<SegInst> segs;
  std::vector<GlyphInst> glyphs;
  for (const DrawBatch& b : list.batches) {
    if (b.clip) {
      const auto& c = *b.clip;
      gl.glEnable(GL_SCISSOR_TEST);
      gl.glScissor(c[0], H - c[3], c[2] - c[0], c[3] - c[1]);
    } else {
      gl.glDisable(GL_SCISSOR_TEST);
    }
    discs.clear();
    for (const Disc& d : b.discs) {
      DiscInst q{f32(d.cx), f32(d.cy), f32(d.r), f32(d.rim), {}, {}};
      put(q.fill, d.fill);
      put(q.rimc, d.rim_color);
      discs.push_back(q);
    }
    run(prog_disc_, u_disc_vp_, discs_, discs.data(), discs.size(), sizeof(DiscInst));
    segs.clear();
    for (const Segment& s : b.segments) segs.push_back(seg_inst(s));
    for (const ColorBar& bar : b.bars) {
      for (int y = bar.y0; y < bar.y1; ++y)
        segs.push_back(seg_inst(make_rect(bar.x0, y, bar.x1, y + 1, bar.rows[static_cast<std::size_t>(y - bar.y0)])));
    }
    run(prog_seg_, u_seg_vp_, segs_, segs.data(), segs.size(), sizeof(SegInst));
    glyphs.clear();
    for (const Text& t : b.texts) {
      for (const GlyphQuad& g : list.font->layout(t.text, f32(t.x), f32(t.baseline))) {
        GlyphInst q{g.x0, g.y0, g.x1, g.y1, g.s0, g.t0, g.s1, g.t1, {}};
        put(q.color, t.color);
        glyphs.push_back(q);
      }
    }
    if (!glyphs.empty()) {
      gl.glActiveTexture(GL_TEXTURE0);
      gl.glBindTexture(GL_TEXTURE_2D, atlas_tex_);
      gl.glUseProgram(prog_text_);
      gl.glUniform1i(u_text_atlas_, 0);
      run(prog_text_, u_text_vp_, glyphs_, glyphs.data(), glyphs.size(), sizeof(GlyphInst));
      gl.glBindTexture(GL_TEXTURE_2D, 0);
    }
  }
  gl.glDisable(GL_SCISSOR_TEST);
  gl.glBindVertexArray(0);
  gl.glUseProgram(0);
  gl.glDisable(GL_BLEND);
  const GLenum err = gl.glGetError();
  if (err != GL_NO_ERROR) throw GlError(owner_ + ": GL error " + std::to_string(err) + " while drawing");
  return glu::read_rgb(ctx_);
}

}  // namespace qs
