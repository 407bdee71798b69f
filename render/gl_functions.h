#pragma once
// The OpenGL entry points the renderer uses, as a table of function pointers.
//
// No GL symbol is linked: qs_render links libOSMesa and libEGL only (not libGL/libOpenGL, whose
// glvnd dispatch has no current context under OSMesa). Every pointer is loaded through the
// backend's get-proc-address (OSMesaGetProcAddress / eglGetProcAddress) right after the context
// is made current, and a missing one is a GlError naming it (see gl_context.h). The pointers
// dispatch to the context that is current on the calling thread, so call them only while their
// GlContext is current (GlContext::make_current()).
//
// Types: GL 1.0/1.1 functions have no PFN typedef in Mesa's headers, so their type is taken from
// the prototype in <GL/gl.h> (decltype, never called or linked); later ones use the PFN typedefs
// of <GL/glext.h>.

#include <GL/gl.h>
#include <GL/glext.h>

namespace qs {

// X(name, type): every entry point in the table, in one place (loading and tests iterate it).
#define QS_GL_FUNCTIONS(X)                                                     \
  /* state, errors, queries (GL 1.0/1.1) */                                    \
  X(glGetString, decltype(&::glGetString))                                     \
  X(glGetError, decltype(&::glGetError))                                       \
  X(glGetIntegerv, decltype(&::glGetIntegerv))                                 \
  X(glViewport, decltype(&::glViewport))                                       \
  X(glScissor, decltype(&::glScissor))                                         \
  X(glClearColor, decltype(&::glClearColor))                                   \
  X(glClear, decltype(&::glClear))                                             \
  X(glEnable, decltype(&::glEnable))                                           \
  X(glDisable, decltype(&::glDisable))                                         \
  X(glBlendFunc, decltype(&::glBlendFunc))                                     \
  X(glDrawArrays, decltype(&::glDrawArrays))                                   \
  X(glGenTextures, decltype(&::glGenTextures))                                 \
  X(glBindTexture, decltype(&::glBindTexture))                                 \
  X(glTexImage2D, decltype(&::glTexImage2D))                                   \
  X(glTexParameteri, decltype(&::glTexParameteri))                             \
  X(glDeleteTextures, decltype(&::glDeleteTextures))                           \
  X(glReadPixels, decltype(&::glReadPixels))                                   \
  X(glPixelStorei, decltype(&::glPixelStorei))                                 \
  X(glFinish, decltype(&::glFinish))                                           \
  /* blending, textures (GL 1.3/1.4) */                                        \
  X(glBlendFuncSeparate, PFNGLBLENDFUNCSEPARATEPROC)                           \
  X(glActiveTexture, PFNGLACTIVETEXTUREPROC)                                   \
  /* shaders and programs (GL 2.0) */                                          \
  X(glCreateShader, PFNGLCREATESHADERPROC)                                     \
  X(glShaderSource, PFNGLSHADERSOURCEPROC)                                     \
  X(glCompileShader, PFNGLCOMPILESHADERPROC)                                   \
  X(glGetShaderiv, PFNGLGETSHADERIVPROC)                                       \
  X(glGetShaderInfoLog, PFNGLGETSHADERINFOLOGPROC)                             \
  X(glDeleteShader, PFNGLDELETESHADERPROC)                                     \
  X(glCreateProgram, PFNGLCREATEPROGRAMPROC)                                   \
  X(glAttachShader, PFNGLATTACHSHADERPROC)                                     \
  X(glLinkProgram, PFNGLLINKPROGRAMPROC)                                       \
  X(glGetProgramiv, PFNGLGETPROGRAMIVPROC)                                     \
  X(glGetProgramInfoLog, PFNGLGETPROGRAMINFOLOGPROC)                           \
  X(glUseProgram, PFNGLUSEPROGRAMPROC)                                         \
  X(glDeleteProgram, PFNGLDELETEPROGRAMPROC)                                   \
  X(glGetUniformLocation, PFNGLGETUNIFORMLOCATIONPROC)                         \
  X(glUniform1i, PFNGLUNIFORM1IPROC)                                           \
  X(glUniform1f, PFNGLUNIFORM1FPROC)                                           \
  X(glUniform2f, PFNGLUNIFORM2FPROC)                                           \
  X(glUniform3f, PFNGLUNIFORM3FPROC)                                           \
  X(glUniform4f, PFNGLUNIFORM4FPROC)                                           \
  X(glUniformMatrix4fv, PFNGLUNIFORMMATRIX4FVPROC)                             \
  /* vertex arrays and buffers (GL 1.5/2.0/3.0/3.1/3.3) */                     \
  X(glGenVertexArrays, PFNGLGENVERTEXARRAYSPROC)                               \
  X(glBindVertexArray, PFNGLBINDVERTEXARRAYPROC)                               \
  X(glDeleteVertexArrays, PFNGLDELETEVERTEXARRAYSPROC)                         \
  X(glGenBuffers, PFNGLGENBUFFERSPROC)                                         \
  X(glBindBuffer, PFNGLBINDBUFFERPROC)                                         \
  X(glBufferData, PFNGLBUFFERDATAPROC)                                         \
  X(glBufferSubData, PFNGLBUFFERSUBDATAPROC)                                   \
  X(glDeleteBuffers, PFNGLDELETEBUFFERSPROC)                                   \
  X(glVertexAttribPointer, PFNGLVERTEXATTRIBPOINTERPROC)                       \
  X(glVertexAttribDivisor, PFNGLVERTEXATTRIBDIVISORPROC)                       \
  X(glEnableVertexAttribArray, PFNGLENABLEVERTEXATTRIBARRAYPROC)               \
  X(glDrawArraysInstanced, PFNGLDRAWARRAYSINSTANCEDPROC)                       \
  /* framebuffer objects (GL 3.0) */                                           \
  X(glGenFramebuffers, PFNGLGENFRAMEBUFFERSPROC)                               \
  X(glBindFramebuffer, PFNGLBINDFRAMEBUFFERPROC)                               \
  X(glFramebufferTexture2D, PFNGLFRAMEBUFFERTEXTURE2DPROC)                     \
  X(glGenRenderbuffers, PFNGLGENRENDERBUFFERSPROC)                             \
  X(glBindRenderbuffer, PFNGLBINDRENDERBUFFERPROC)                             \
  X(glRenderbufferStorage, PFNGLRENDERBUFFERSTORAGEPROC)                       \
  X(glRenderbufferStorageMultisample, PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC) \
  X(glFramebufferRenderbuffer, PFNGLFRAMEBUFFERRENDERBUFFERPROC)               \
  X(glCheckFramebufferStatus, PFNGLCHECKFRAMEBUFFERSTATUSPROC)                 \
  X(glBlitFramebuffer, PFNGLBLITFRAMEBUFFERPROC)                               \
  X(glDeleteFramebuffers, PFNGLDELETEFRAMEBUFFERSPROC)                         \
  X(glDeleteRenderbuffers, PFNGLDELETERENDERBUFFERSPROC)

/// The GL entry points, loaded for one context (GlContext::gl()). Members are named like the GL
/// functions: `gl.glClear(GL_COLOR_BUFFER_BIT)`.
struct GlFunctions {
#define QS_GL_MEMBER(name, type) type name = nullptr;
  QS_GL_FUNCTIONS(QS_GL_MEMBER)
#undef QS_GL_MEMBER
};

}  // namespace qs
