#pragma once
// Small GL helpers shared by the frame renderer and the plots: shader compilation and linking
// with the driver's log in the error, and one instanced-attribute vertex array per primitive kind.
// Every call goes through the context's function table (render/gl_functions.h).

#include <initializer_list>
#include <string>

#include "render/gl_context.h"
#include "render/png.h"

namespace qs::glu {

// GLSL 330 core shared by the frame renderer and the plots: a prelude (pixel -> clip space, the
// quad corner of gl_VertexID), thick segments as quads with 1 px soft edges, and text glyphs
// sampled from an 8-bit atlas; all output premultiplied alpha.
inline constexpr const char* kCommonVs =
    "#version 330 core\n"
    "uniform vec2 u_viewport;\n"
    "vec4 to_clip(vec2 p) { return vec4(p.x / u_viewport.x * 2.0 - 1.0, 1.0 - p.y / u_viewport.y * 2.0, 0.0, 1.0); }\n"
    "vec2 corner() { return vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)); }\n";

inline constexpr const char* kSegVs =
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
inline constexpr const char* kSegFs =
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

inline constexpr const char* kTextVs =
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
inline constexpr const char* kTextFs =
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

/// Compiles one shader; GlError "<owner>: the <what> shader does not compile: <log>".
inline unsigned compile_shader(const GlFunctions& gl, GLenum kind, const std::string& src, const char* owner,
                               const char* what) {
  const GLuint s = gl.glCreateShader(kind);
  const char* p = src.c_str();
  gl.glShaderSource(s, 1, &p, nullptr);
  gl.glCompileShader(s);
  GLint ok = 0;
  gl.glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {};
    gl.glGetShaderInfoLog(s, sizeof log, nullptr, log);
    gl.glDeleteShader(s);
    throw GlError(std::string(owner) + ": the " + what + " shader does not compile: " + log);
  }
  return s;
}

/// Links prelude + vs_body with fs into a program; GlError naming owner and what on failure.
inline unsigned link_program(const GlFunctions& gl, const char* prelude, const char* vs_body, const char* fs,
                             const char* owner, const char* what) {
  const GLuint v = compile_shader(gl, GL_VERTEX_SHADER, std::string(prelude) + vs_body, owner, what);
  GLuint f = 0;
  try {
    f = compile_shader(gl, GL_FRAGMENT_SHADER, fs, owner, what);
  } catch (...) {
    gl.glDeleteShader(v);
    throw;
  }
  const GLuint p = gl.glCreateProgram();
  gl.glAttachShader(p, v);
  gl.glAttachShader(p, f);
  gl.glLinkProgram(p);
  gl.glDeleteShader(v);
  gl.glDeleteShader(f);
  GLint ok = 0;
  gl.glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {};
    gl.glGetProgramInfoLog(p, sizeof log, nullptr, log);
    gl.glDeleteProgram(p);
    throw GlError(std::string(owner) + ": the " + what + " program does not link: " + log);
  }
  return p;
}

/// One per-instance vertex attribute: location, component count, type, byte offset.
struct Attr {
  GLuint loc;
  GLint n;
  GLenum type;
  std::size_t offset;
};

/// A vertex array whose attributes advance once per instance (unsigned bytes are normalised).
inline void make_layer(const GlFunctions& gl, unsigned& vao, unsigned& vbo, GLsizei stride,
                       std::initializer_list<Attr> attrs) {
  gl.glGenVertexArrays(1, &vao);
  gl.glBindVertexArray(vao);
  gl.glGenBuffers(1, &vbo);
  gl.glBindBuffer(GL_ARRAY_BUFFER, vbo);
  for (const Attr& a : attrs) {
    gl.glVertexAttribPointer(a.loc, a.n, a.type, a.type == GL_UNSIGNED_BYTE ? GL_TRUE : GL_FALSE, stride,
                             reinterpret_cast<const void*>(a.offset));
    gl.glEnableVertexAttribArray(a.loc);
    gl.glVertexAttribDivisor(a.loc, 1);
  }
  gl.glBindVertexArray(0);
}

/// The context's framebuffer as an RGB Image, row 0 at the top.
inline Image read_rgb(const GlContext& ctx) {
  std::vector<std::uint8_t> px;
  ctx.read_pixels(px);
  Image img;
  img.width = ctx.width(), img.height = ctx.height(), img.channels = 3;
  img.pixels.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3);
  for (std::size_t s = 0, d = 0; d < img.pixels.size(); s += 4, d += 3) {
    img.pixels[d] = px[s], img.pixels[d + 1] = px[s + 1], img.pixels[d + 2] = px[s + 2];
  }
  return img;
}

}  // namespace qs::glu
