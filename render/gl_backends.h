#pragma once
// Inside render/ only: the pieces the GL backends share. The GL libraries are loaded at run time:
// quicksand does not link libOSMesa or libEGL, they are dlopen'ed when a context is first asked
// for (osmesa_api(), egl_api(), render/gl_loader.cpp), so a user who only wants data needs no GL
// library installed, and a missing one is a GlError naming it, not a loader failure at start-up.
// The backends (render/gl_osmesa.cpp, render/gl_egl.cpp) call the OSMesa and EGL functions by
// their usual names, which the macros below send through those tables. Each backend gives one
// factory function that make_gl_context (render/gl_context.cpp) calls.

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <memory>
#include <string>

#include "render/gl_context.h"

namespace qs {

struct OsmesaApi {
  decltype(&::OSMesaCreateContextAttribs) CreateContextAttribs;
  decltype(&::OSMesaDestroyContext) DestroyContext;
  decltype(&::OSMesaGetCurrentContext) GetCurrentContext;
  decltype(&::OSMesaMakeCurrent) MakeCurrent;
  decltype(&::OSMesaGetProcAddress) GetProcAddress;
};

/// libOSMesa's entry points (GlError naming the library and a hint if it cannot be loaded).
const OsmesaApi& osmesa_api();

struct EglApi {
  decltype(&::eglBindAPI) BindAPI;
  decltype(&::eglChooseConfig) ChooseConfig;
  decltype(&::eglCreateContext) CreateContext;
  decltype(&::eglDestroyContext) DestroyContext;
  decltype(&::eglGetCurrentContext) GetCurrentContext;
  decltype(&::eglGetError) GetError;
  decltype(&::eglGetProcAddress) GetProcAddress;
  decltype(&::eglInitialize) Initialize;
  decltype(&::eglMakeCurrent) MakeCurrent;
  decltype(&::eglQueryString) QueryString;
  decltype(&::eglTerminate) Terminate;
};

/// libEGL's entry points (GlError naming the library and a hint if it cannot be loaded).
const EglApi& egl_api();

/// What to install or try instead when backend ("osmesa" or "egl") fails.
std::string hint_for(const std::string& backend);
/// Throws GlError "GL backend 'B': what (hint: ...)".
[[noreturn]] void fail_backend(const std::string& backend, const std::string& what);
/// "0x%04X".
std::string hex(unsigned v);
/// The name of a glGetError code ("GL_INVALID_ENUM", ...).
std::string gl_error_text(GLenum e);
/// Whether the space-separated extension list contains `name` as a whole word.
bool has_extension(const char* list, const char* name);

/// The backends, each current on the calling thread when made (GlError on failure).
std::unique_ptr<GlContext> make_osmesa_context(int width, int height);
std::unique_ptr<GlContext> make_egl_context(int width, int height);

}  // namespace qs

#define OSMesaCreateContextAttribs qs::osmesa_api().CreateContextAttribs
#define OSMesaDestroyContext qs::osmesa_api().DestroyContext
#define OSMesaGetCurrentContext qs::osmesa_api().GetCurrentContext
#define OSMesaMakeCurrent qs::osmesa_api().MakeCurrent
#define OSMesaGetProcAddress qs::osmesa_api().GetProcAddress
#define eglBindAPI qs::egl_api().BindAPI
#define eglChooseConfig qs::egl_api().ChooseConfig
#define eglCreateContext qs::egl_api().CreateContext
#define eglDestroyContext qs::egl_api().DestroyContext
#define eglGetCurrentContext qs::egl_api().GetCurrentContext
#define eglGetError qs::egl_api().GetError
#define eglGetProcAddress qs::egl_api().GetProcAddress
#define eglInitialize qs::egl_api().Initialize
#define eglMakeCurrent qs::egl_api().MakeCurrent
#define eglQueryString qs::egl_api().QueryString
#define eglTerminate qs::egl_api().Terminate
