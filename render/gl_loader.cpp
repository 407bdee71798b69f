// The dlopen loader of libOSMesa and libEGL and the error texts the backends share
// (render/gl_backends.h).

#include <dlfcn.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "render/gl_backends.h"

namespace qs {

namespace {
template <class F>
F load_symbol(void* lib, const char* name, const char* libname) {
  void* p = dlsym(lib, name);
  if (!p) throw GlError(std::string(libname) + " has no symbol " + name);
  return reinterpret_cast<F>(p);
}

void* open_library(const char* const* names, const char* backend, const char* hint) {
  std::string tried;
  for (const char* const* n = names; *n; ++n) {
    if (void* h = dlopen(*n, RTLD_NOW | RTLD_LOCAL)) return h;
    tried += (tried.empty() ? "" : ", ") + std::string(*n);
  }
  throw GlError(std::string("GL backend '") + backend + "': cannot load " + tried + " (hint: " + hint + ")");
}

}  // namespace

const OsmesaApi& osmesa_api() {
  static const OsmesaApi api = [] {
    static const char* const names[] = {"libOSMesa.so.8", "libOSMesa.so", nullptr};
    void* h = open_library(names, "osmesa", "install libosmesa6 (apt-get install libosmesa6-dev), or try --gl egl");
    const char* L = "libOSMesa";
    return OsmesaApi{load_symbol<decltype(OsmesaApi::CreateContextAttribs)>(h, "OSMesaCreateContextAttribs", L),
                     load_symbol<decltype(OsmesaApi::DestroyContext)>(h, "OSMesaDestroyContext", L),
                     load_symbol<decltype(OsmesaApi::GetCurrentContext)>(h, "OSMesaGetCurrentContext", L),
                     load_symbol<decltype(OsmesaApi::MakeCurrent)>(h, "OSMesaMakeCurrent", L),
                     load_symbol<decltype(OsmesaApi::GetProcAddress)>(h, "OSMesaGetProcAddress", L)};
  }();
  return api;
}

const EglApi& egl_api() {
  static const EglApi api = [] {
    static const char* const names[] = {"libEGL.so.1", "libEGL.so", nullptr};
    void* h =
        open_library(names, "egl", "install libegl1 and libegl-mesa0 (apt-get install libegl-dev), or try --gl osmesa");
    const char* L = "libEGL";
    return EglApi{load_symbol<decltype(EglApi::BindAPI)>(h, "eglBindAPI", L),
                  load_symbol<decltype(EglApi::ChooseConfig)>(h, "eglChooseConfig", L),
                  load_symbol<decltype(EglApi::CreateContext)>(h, "eglCreateContext", L),
                  load_symbol<decltype(EglApi::DestroyContext)>(h, "eglDestroyContext", L),
                  load_symbol<decltype(EglApi::GetCurrentContext)>(h, "eglGetCurrentContext", L),
                  load_symbol<decltype(EglApi::GetError)>(h, "eglGetError", L),
                  load_symbol<decltype(EglApi::GetProcAddress)>(h, "eglGetProcAddress", L),
                  load_symbol<decltype(EglApi::Initialize)>(h, "eglInitialize", L),
                  load_symbol<decltype(EglApi::MakeCurrent)>(h, "eglMakeCurrent", L),
                  load_symbol<decltype(EglApi::QueryString)>(h, "eglQueryString", L),
                  load_symbol<decltype(EglApi::Terminate)>(h, "eglTerminate", L)};
  }();
  return api;
}

std::string hint_for(const std::string& backend) {
  if (backend == "osmesa") return "install libosmesa6 (apt-get install libosmesa6-dev), or try --gl egl";
  return "needs Mesa's EGL with EGL_MESA_platform_surfaceless and its software driver (apt-get install libegl1 "
         "libegl-mesa0 libgl1-mesa-dri), or try --gl osmesa";
}

[[noreturn]] void fail_backend(const std::string& backend, const std::string& what) {
  throw GlError("GL backend '" + backend + "': " + what + " (hint: " + hint_for(backend) + ")");
}

std::string hex(unsigned v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", v);
  return buf;
}

std::string gl_error_text(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "GL error " + hex(e);
  }
}

bool has_extension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == '\0' || p[n] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

}  // namespace qs
