// The EGL backend of GlContext (render/gl_context.h): EGL on Mesa's surfaceless platform, an
// OpenGL 3.3 core context current with no surface, drawing into GlContext's framebuffer object.

#include <map>
#include <mutex>
#include <string>

#include "render/gl_backends.h"

namespace qs {

namespace {

std::string egl_error_text() {
  const EGLint e = eglGetError();
  const char* name = "unknown EGL error";
  switch (e) {
    case EGL_SUCCESS:
      name = "EGL_SUCCESS";
      break;
    case EGL_NOT_INITIALIZED:
      name = "EGL_NOT_INITIALIZED";
      break;
    case EGL_BAD_ACCESS:
      name = "EGL_BAD_ACCESS";
      break;
    case EGL_BAD_ALLOC:
      name = "EGL_BAD_ALLOC";
      break;
    case EGL_BAD_ATTRIBUTE:
      name = "EGL_BAD_ATTRIBUTE";
      break;
    case EGL_BAD_CONFIG:
      name = "EGL_BAD_CONFIG";
      break;
    case EGL_BAD_CONTEXT:
      name = "EGL_BAD_CONTEXT";
      break;
    case EGL_BAD_CURRENT_SURFACE:
      name = "EGL_BAD_CURRENT_SURFACE";
      break;
    case EGL_BAD_DISPLAY:
      name = "EGL_BAD_DISPLAY";
      break;
    case EGL_BAD_MATCH:
      name = "EGL_BAD_MATCH";
      break;
    case EGL_BAD_NATIVE_PIXMAP:
      name = "EGL_BAD_NATIVE_PIXMAP";
      break;
    case EGL_BAD_NATIVE_WINDOW:
      name = "EGL_BAD_NATIVE_WINDOW";
      break;
    case EGL_BAD_PARAMETER:
      name = "EGL_BAD_PARAMETER";
      break;
    case EGL_BAD_SURFACE:
      name = "EGL_BAD_SURFACE";
      break;
    case EGL_CONTEXT_LOST:
      name = "EGL_CONTEXT_LOST";
      break;
    default:
      break;
  }
  return std::string(name) + " (" + hex(static_cast<unsigned>(e)) + ")";
}

/// The surfaceless display is one per process: eglGetPlatformDisplayEXT returns the same handle
/// every time, and eglTerminate would pull it from under every other context. So it is counted,
/// initialised by the first user and terminated by the last.
class EglDisplayRef {
 public:
  EglDisplayRef() = default;
  EglDisplayRef(const EglDisplayRef&) = delete;
  EglDisplayRef& operator=(const EglDisplayRef&) = delete;
  ~EglDisplayRef() {
    if (display_ == EGL_NO_DISPLAY) return;
    std::lock_guard<std::mutex> lock(mutex());
    if (--counts()[display_] == 0) {
      counts().erase(display_);
      eglTerminate(display_);
    }
  }

  /// Gets and initialises the display; returns an empty string on success, else what failed.
  std::string acquire() {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (client == nullptr) {
      return "this EGL has no client extensions (EGL_EXT_client_extensions), so no surfaceless platform";
    }
    if (!has_extension(client, "EGL_MESA_platform_surfaceless")) {
      return std::string("EGL_MESA_platform_surfaceless is not supported (client extensions: ") +
             (*client != '\0' ? client : "none") + ")";
    }
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_display == nullptr) return "eglGetProcAddress(\"eglGetPlatformDisplayEXT\") returned null";
    std::lock_guard<std::mutex> lock(mutex());
    EGLDisplay d = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d == EGL_NO_DISPLAY)
      return "eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA) gave no display: " + egl_error_text();
    int& count = counts()[d];
    if (count == 0 && !eglInitialize(d, &major_, &minor_)) {
      counts().erase(d);
      return "eglInitialize on the surfaceless display failed: " + egl_error_text();
    }
    if (count > 0) eglInitialize(d, &major_, &minor_);  // already initialised: only reads the version
    ++count;
    display_ = d;
    return {};
  }

  EGLDisplay get() const { return display_; }
  int major() const { return major_; }
  int minor() const { return minor_; }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static std::map<EGLDisplay, int>& counts() {
    static std::map<EGLDisplay, int> c;
    return c;
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLint major_ = 0;
  EGLint minor_ = 0;
};

/// Owns an EGL context handle (destroyed before its display is released).
struct EglContextHandle {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext ctx = EGL_NO_CONTEXT;
  EglContextHandle() = default;
  EglContextHandle(const EglContextHandle&) = delete;
  EglContextHandle& operator=(const EglContextHandle&) = delete;
  ~EglContextHandle() {
    if (ctx != EGL_NO_CONTEXT) eglDestroyContext(display, ctx);
  }
};

class EglContext final : public GlContext {
 public:
  EglContext(int width, int height) : GlContext(width, height) {
    try {
      if (std::string why = display_.acquire(); !why.empty()) fail(why);
      const EGLDisplay d = display_.get();
      const char* ext = eglQueryString(d, EGL_EXTENSIONS);
      if (!has_extension(ext, "EGL_KHR_surfaceless_context")) {
        fail("the display lacks EGL_KHR_surfaceless_context (a context current with no surface)");
      }
      const bool egl15 = display_.major() > 1 || (display_.major() == 1 && display_.minor() >= 5);
      if (!egl15 && !has_extension(ext, "EGL_KHR_create_context")) {
        fail("EGL " + std::to_string(display_.major()) + "." + std::to_string(display_.minor()) +
             " without EGL_KHR_create_context cannot ask for an OpenGL 3.3 core profile");
      }
      if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API) failed: " + egl_error_text());

      EGLConfig config = nullptr;
      EGLint n = 0;
      const EGLint pbuffer[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      const EGLint any[] = {EGL_SURFACE_TYPE, 0, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      if (!eglChooseConfig(d, pbuffer, &config, 1, &n) || n < 1) {
        n = 0;
        if (!eglChooseConfig(d, any, &config, 1, &n) || n < 1) {
          fail("eglChooseConfig found no config with EGL_RENDERABLE_TYPE EGL_OPENGL_BIT");
        }
      }

      const EGLint attribs[] = {
          EGL_CONTEXT_MAJOR_VERSION,           3,       EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
          EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
      handle_.display = d;
      handle_.ctx = eglCreateContext(d, config, EGL_NO_CONTEXT, attribs);
      if (handle_.ctx == EGL_NO_CONTEXT) {
        fail("eglCreateContext for OpenGL 3.3 core failed: " + egl_error_text());
      }
      bind_native();
      mark_current();
      init_gl(eglGetProcAddress);
    } catch (...) {
      teardown(true);
      throw;
    }
  }
  ~EglContext() override { teardown(false); }

  std::string backend() const override { return "egl"; }

 protected:
  void bind_native() const override {
    eglBindAPI(EGL_OPENGL_API);
    // EGL may skip a make-current of the context it believes current, but an OSMesa context made
    // current since then owns Mesa's dispatch: release first so that the bind really happens.
    if (eglGetCurrentContext() == handle_.ctx) {
      eglMakeCurrent(handle_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    if (!eglMakeCurrent(handle_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, handle_.ctx)) {
      fail("eglMakeCurrent with no surface failed: " + egl_error_text());
    }
  }
  void unbind_native() const noexcept override {
    if (handle_.ctx == EGL_NO_CONTEXT) return;
    eglBindAPI(EGL_OPENGL_API);
    if (eglGetCurrentContext() == handle_.ctx) {
      eglMakeCurrent(handle_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
  }

 private:
  EglDisplayRef display_;    // declared first: released last
  EglContextHandle handle_;  // destroyed before the display is released
};

}  // namespace

std::unique_ptr<GlContext> make_egl_context(int width, int height) {
  return std::make_unique<EglContext>(width, height);
}

}  // namespace qs
