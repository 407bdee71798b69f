#pragma once
// Small GL helpers shared by the frame renderer and the plots: shader compilation and linking
// with the driver's log in the error, and one instanced-attribute vertex array per primitive kind.
// Every call goes through the context's function table (render/gl_functions.h).

#include <initializer_list>
#include <string>

#include "render/gl_context.h"

namespace qs::glu {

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

}  // namespace qs::glu
