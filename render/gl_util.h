#pragma once
// Small GL helpers of the GL stage (render/gl_draw.cpp) and the GL tests: shader compilation and
// linking with the driver's log in the error, one instanced-attribute vertex array per primitive
// kind, and the read-back as an RGB image.
// Every call goes through the context's function table (render/gl_functions.h).

#include <initializer_list>
#include <string>

#include "render/gl_context.h"
#include "render/png.h"

namespace qs::glu {

/// Throws GlError "<owner>: the <what> <kind> <fails>: <log>" and deletes obj unless its status is
/// GL_TRUE (shaders: GL_COMPILE_STATUS through glGetShaderiv, programs: GL_LINK_STATUS).
template <class GetIv, class GetLog, class Delete>
void check_status(GLuint obj, GLenum status, GetIv get_iv, GetLog get_log, Delete del, const char* owner,
                  const char* what, const char* kind, const char* fails) {
  GLint ok = 0;
  get_iv(obj, status, &ok);
  if (ok) return;
  char log[4096] = {};
  get_log(obj, sizeof log, nullptr, log);
  del(obj);
  throw GlError(std::string(owner) + ": the " + what + " " + kind + " " + fails + ": " + log);
}

/// Compiles one shader; GlError "<owner>: the <what> shader does not compile: <log>".
inline unsigned compile_shader(const GlFunctions& gl, GLenum kind, const std::string& src, const char* owner,
                               const char* what) {
  const GLuint s = gl.glCreateShader(kind);
  const char* p = src.c_str();
  gl.glShaderSource(s, 1, &p, nullptr);
  gl.glCompileShader(s);
  check_status(s, GL_COMPILE_STATUS, gl.glGetShaderiv, gl.glGetShaderInfoLog, gl.glDeleteShader, owner, what, "shader",
               "does not compile");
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
  check_status(p, GL_LINK_STATUS, gl.glGetProgramiv, gl.glGetProgramInfoLog, gl.glDeleteProgram, owner, what, "program",
               "does not link");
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
