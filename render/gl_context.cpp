// Off-screen GL contexts: OSMesa and EGL surfaceless behind GlContext (see gl_context.h).

#include "render/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <new>
#include <utility>

// ---- the GL libraries are loaded at run time -------------------------------------------------
// quicksand does not link libOSMesa or libEGL: they are dlopen'ed when a context is first asked
// for, so a user who only wants data needs no GL library installed, and a missing one is a
// GlError naming it, not a loader failure at start-up.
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

struct OsmesaApi {
  decltype(&::OSMesaCreateContextAttribs) CreateContextAttribs;
  decltype(&::OSMesaDestroyContext) DestroyContext;
  decltype(&::OSMesaGetCurrentContext) GetCurrentContext;
  decltype(&::OSMesaMakeCurrent) MakeCurrent;
  decltype(&::OSMesaGetProcAddress) GetProcAddress;
};

const OsmesaApi& osmesa_api() {
  static const OsmesaApi api = [] {
    static const char* const names[] = {"libOSMesa.so.8", "libOSMesa.so", nullptr};
    void* h = open_library(names, "osmesa", "install libosmesa6 (apt-get install libosmesa6-dev), or try --gl egl");
    const char* L = "libOSMesa";
    return OsmesaApi{load_symbol<decltype(&::OSMesaCreateContextAttribs)>(h, "OSMesaCreateContextAttribs", L),
                     load_symbol<decltype(&::OSMesaDestroyContext)>(h, "OSMesaDestroyContext", L),
                     load_symbol<decltype(&::OSMesaGetCurrentContext)>(h, "OSMesaGetCurrentContext", L),
                     load_symbol<decltype(&::OSMesaMakeCurrent)>(h, "OSMesaMakeCurrent", L),
                     load_symbol<decltype(&::OSMesaGetProcAddress)>(h, "OSMesaGetProcAddress", L)};
  }();
  return api;
}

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

const EglApi& egl_api() {
  static const EglApi api = [] {
    static const char* const names[] = {"libEGL.so.1", "libEGL.so", nullptr};
    void* h =
        open_library(names, "egl", "install libegl1 and libegl-mesa0 (apt-get install libegl-dev), or try --gl osmesa");
    const char* L = "libEGL";
    return EglApi{load_symbol<decltype(&::eglBindAPI)>(h, "eglBindAPI", L),
                  load_symbol<decltype(&::eglChooseConfig)>(h, "eglChooseConfig", L),
                  load_symbol<decltype(&::eglCreateContext)>(h, "eglCreateContext", L),
                  load_symbol<decltype(&::eglDestroyContext)>(h, "eglDestroyContext", L),
                  load_symbol<decltype(&::eglGetCurrentContext)>(h, "eglGetCurrentContext", L),
                  load_symbol<decltype(&::eglGetError)>(h, "eglGetError", L),
                  load_symbol<decltype(&::eglGetProcAddress)>(h, "eglGetProcAddress", L),
                  load_symbol<decltype(&::eglInitialize)>(h, "eglInitialize", L),
                  load_symbol<decltype(&::eglMakeCurrent)>(h, "eglMakeCurrent", L),
                  load_symbol<decltype(&::eglQueryString)>(h, "eglQueryString", L),
                  load_symbol<decltype(&::eglTerminate)>(h, "eglTerminate", L)};
  }();
  return api;
}

}  // namespace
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

namespace qs {
namespace {

constexpr int kMaxSize = 16384;
constexpr const char* kAllowed = "osmesa, egl";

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

/// Whether the space-separated extension list contains `name` as a whole word.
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

// ---------------------------------------------------------------------------------------------
// OSMesa

/// Owns an OSMesa context handle.
struct OsmesaHandle {
  OSMesaContext ctx = nullptr;
  OsmesaHandle() = default;
  OsmesaHandle(const OsmesaHandle&) = delete;
  OsmesaHandle& operator=(const OsmesaHandle&) = delete;
  ~OsmesaHandle() {
    if (ctx != nullptr) OSMesaDestroyContext(ctx);
  }
};

class OsmesaContext final : public GlContext {
 public:
  OsmesaContext(int width, int height) : GlContext(width, height) {
    try {
      // OSMesaMakeCurrent needs a buffer of its own; the drawing goes to the FBO. No depth or
      // stencil bits for it, the FBO has its own.
      buffer_.reset(new (std::nothrow) std::uint8_t[static_cast<std::size_t>(width) * height * 4]);
      if (!buffer_)
        fail("cannot allocate the " + std::to_string(width) + "x" + std::to_string(height) + " RGBA buffer");
      const int core[] = {OSMESA_FORMAT,
                          OSMESA_RGBA,
                          OSMESA_DEPTH_BITS,
                          0,
                          OSMESA_STENCIL_BITS,
                          0,
                          OSMESA_PROFILE,
                          OSMESA_CORE_PROFILE,
                          OSMESA_CONTEXT_MAJOR_VERSION,
                          3,
                          OSMESA_CONTEXT_MINOR_VERSION,
                          3,
                          0};
      handle_.ctx = OSMesaCreateContextAttribs(core, nullptr);
      if (handle_.ctx == nullptr) {
        // Fall back to the default (compatibility) profile, still asking for at least 3.3.
        const int any[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
        handle_.ctx = OSMesaCreateContextAttribs(any, nullptr);
      }
      if (handle_.ctx == nullptr) {
        fail(
            "OSMesaCreateContextAttribs failed, both for an OpenGL 3.3 core profile and for any OpenGL >= 3.3 "
            "(MESA_GL_VERSION_OVERRIDE or a GALLIUM_DRIVER other than llvmpipe/softpipe can cap the version)");
      }
      bind_native();
      mark_current();
      init_gl(OSMesaGetProcAddress);
    } catch (...) {
      teardown(true);
      throw;
    }
  }
  ~OsmesaContext() override { teardown(false); }

  std::string backend() const override { return "osmesa"; }

 protected:
  void bind_native() const override {
    if (!OSMesaMakeCurrent(handle_.ctx, buffer_.get(), GL_UNSIGNED_BYTE, width(), height())) {
      fail("OSMesaMakeCurrent failed for a " + std::to_string(width()) + "x" + std::to_string(height()) +
           " RGBA buffer");
    }
  }
  void unbind_native() const noexcept override {
    if (handle_.ctx != nullptr && OSMesaGetCurrentContext() == handle_.ctx) {
      OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    }
  }

 private:
  std::unique_ptr<std::uint8_t[]> buffer_;
  OsmesaHandle handle_;
};

// ---------------------------------------------------------------------------------------------
// EGL, surfaceless platform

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

// ---------------------------------------------------------------------------------------------
// GlContext

GlContext::GlContext(int width, int height)
    : width_(width), height_(height), owner_(std::this_thread::get_id()), created_over_(current_slot()) {}

GlContext::~GlContext() = default;

const GlContext*& GlContext::current_slot() {
  thread_local const GlContext* current = nullptr;
  return current;
}

void GlContext::fail(const std::string& what) const { fail_backend(backend(), what); }

void GlContext::mark_current() const { current_slot() = this; }

bool GlContext::is_current() const { return current_slot() == this; }

const GlContext* GlContext::current() { return current_slot(); }

void GlContext::make_current() const {
  if (std::this_thread::get_id() != owner_) {
    fail("the context is used from a thread other than the one that created it; keep all GL use on that thread");
  }
  if (is_current()) return;
  bind_native();
  mark_current();
}

void GlContext::init_gl(GetProcAddress get_proc) {
#define QS_GL_LOAD(name, type)                                                                   \
  {                                                                                              \
    GlProc p = get_proc(#name);                                                                  \
    if (p == nullptr) fail("missing GL entry point " #name " (get-proc-address returned null)"); \
    gl_.name = reinterpret_cast<type>(p);                                                        \
  }
  QS_GL_FUNCTIONS(QS_GL_LOAD)
#undef QS_GL_LOAD

  const auto* version = reinterpret_cast<const char*>(gl_.glGetString(GL_VERSION));
  const auto* name = reinterpret_cast<const char*>(gl_.glGetString(GL_RENDERER));
  if (version == nullptr || name == nullptr) fail("glGetString(GL_VERSION) returned null: no current context");
  const char* digits = version;
  while (*digits != '\0' && (*digits < '0' || *digits > '9')) ++digits;
  if (std::sscanf(digits, "%d.%d", &gl_major_, &gl_minor_) != 2)
    fail(std::string("unreadable GL_VERSION '") + version + "'");
  renderer_ = std::string(name) + "; OpenGL " + version;
  if (gl_major_ < 3 || (gl_major_ == 3 && gl_minor_ < 3)) {
    fail("got OpenGL " + std::string(version) + " (" + name + "), need 3.3 or newer");
  }

  GLint max_rb = 0;
  GLint max_vp[2] = {0, 0};
  gl_.glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  gl_.glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_vp);
  if (width_ > max_rb || height_ > max_rb || width_ > max_vp[0] || height_ > max_vp[1]) {
    fail(std::to_string(width_) + "x" + std::to_string(height_) + " exceeds GL_MAX_RENDERBUFFER_SIZE " +
         std::to_string(max_rb) + " or GL_MAX_VIEWPORT_DIMS " + std::to_string(max_vp[0]) + "x" +
         std::to_string(max_vp[1]));
  }

  gl_.glGenRenderbuffers(1, &color_rb_);
  gl_.glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  gl_.glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width_, height_);
  gl_.glGenRenderbuffers(1, &depth_rb_);
  gl_.glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  gl_.glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, width_, height_);
  gl_.glBindRenderbuffer(GL_RENDERBUFFER, 0);
  gl_.glGenFramebuffers(1, &fbo_);
  gl_.glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  gl_.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (const GLenum e = gl_.glGetError(); e != GL_NO_ERROR) {
    fail("creating the " + std::to_string(width_) + "x" + std::to_string(height_) +
         " framebuffer object failed: " + gl_error_text(e));
  }
  if (const GLenum status = gl_.glCheckFramebufferStatus(GL_FRAMEBUFFER); status != GL_FRAMEBUFFER_COMPLETE) {
    fail("the framebuffer object (RGBA8 + DEPTH24_STENCIL8) is incomplete: status " + hex(status));
  }
  gl_.glViewport(0, 0, width_, height_);
}

void GlContext::teardown(bool constructing) noexcept {
  const GlContext*& current = current_slot();
  const GlContext* restore = constructing ? created_over_ : (current == this ? nullptr : current);
  if (!constructing && fbo_ != 0) {
    bool bound = current == this;
    if (!bound) {
      try {
        bind_native();
        current = this;
        bound = true;
      } catch (...) {
        // Cannot make it current: the objects go with the context.
      }
    }
    if (bound) {
      gl_.glBindFramebuffer(GL_FRAMEBUFFER, 0);
      gl_.glDeleteFramebuffers(1, &fbo_);
      gl_.glDeleteRenderbuffers(1, &color_rb_);
      gl_.glDeleteRenderbuffers(1, &depth_rb_);
      gl_.glFinish();
    }
  }
  fbo_ = color_rb_ = depth_rb_ = 0;
  unbind_native();
  if (current == this) current = nullptr;
  if (restore != nullptr && restore != this) {
    try {
      restore->bind_native();
      current = restore;
    } catch (...) {
      current = nullptr;
    }
  } else {
    current = nullptr;
  }
}

void GlContext::read_pixels(std::vector<std::uint8_t>& rgba_top_down) const {
  make_current();
  const std::size_t row = static_cast<std::size_t>(width_) * 4;
  rgba_top_down.resize(row * static_cast<std::size_t>(height_));

  GLint read_fbo = 0, pack_buffer = 0, alignment = 4, row_length = 0, skip_rows = 0, skip_pixels = 0;
  gl_.glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fbo);
  gl_.glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &pack_buffer);
  gl_.glGetIntegerv(GL_PACK_ALIGNMENT, &alignment);
  gl_.glGetIntegerv(GL_PACK_ROW_LENGTH, &row_length);
  gl_.glGetIntegerv(GL_PACK_SKIP_ROWS, &skip_rows);
  gl_.glGetIntegerv(GL_PACK_SKIP_PIXELS, &skip_pixels);

  gl_.glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  gl_.glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  gl_.glPixelStorei(GL_PACK_ALIGNMENT, 1);
  gl_.glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  gl_.glPixelStorei(GL_PACK_SKIP_ROWS, 0);
  gl_.glPixelStorei(GL_PACK_SKIP_PIXELS, 0);
  gl_.glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba_top_down.data());

  gl_.glPixelStorei(GL_PACK_SKIP_PIXELS, skip_pixels);
  gl_.glPixelStorei(GL_PACK_SKIP_ROWS, skip_rows);
  gl_.glPixelStorei(GL_PACK_ROW_LENGTH, row_length);
  gl_.glPixelStorei(GL_PACK_ALIGNMENT, alignment);
  gl_.glBindBuffer(GL_PIXEL_PACK_BUFFER, static_cast<GLuint>(pack_buffer));
  gl_.glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read_fbo));

  if (const GLenum e = gl_.glGetError(); e != GL_NO_ERROR) {
    fail("glReadPixels of the " + std::to_string(width_) + "x" + std::to_string(height_) + " framebuffer (or an " +
         "earlier GL call) raised " + gl_error_text(e));
  }
  // GL's row 0 is the bottom of the image: flip so that row 0 is the top.
  for (int top = 0, bottom = height_ - 1; top < bottom; ++top, --bottom) {
    std::swap_ranges(rgba_top_down.begin() + static_cast<std::ptrdiff_t>(row * top),
                     rgba_top_down.begin() + static_cast<std::ptrdiff_t>(row * (top + 1)),
                     rgba_top_down.begin() + static_cast<std::ptrdiff_t>(row * bottom));
  }
}

// ---------------------------------------------------------------------------------------------
// Factory

std::unique_ptr<GlContext> make_gl_context(const std::string& backend, int width, int height) {
  if (backend != "osmesa" && backend != "egl") {
    throw GlError("unknown GL backend '" + backend + "'; allowed: " + kAllowed);
  }
  const auto check = [&](const char* key, int v) {
    if (v < 1 || v > kMaxSize) {
      throw GlError("GL backend '" + backend + "': " + key + " = " + std::to_string(v) +
                    " is out of range; allowed: 1 <= " + key + " <= " + std::to_string(kMaxSize));
    }
  };
  check("width", width);
  check("height", height);
  try {
    if (backend == "osmesa") return std::make_unique<OsmesaContext>(width, height);
    return std::make_unique<EglContext>(width, height);
  } catch (const GlError&) {
    throw;
  } catch (const std::exception& e) {
    fail_backend(backend, std::string("creating a ") + std::to_string(width) + "x" + std::to_string(height) +
                              " context failed: " + e.what());
  }
}

std::vector<std::string> available_gl_backends() {
  std::vector<std::string> names;
  // Probing makes each new context current and leaves none current: restore the caller's.
  const GlContext* before = GlContext::current();
  for (const char* name : {"osmesa", "egl"}) {
    try {
      make_gl_context(name, 16, 16);
      names.emplace_back(name);
    } catch (const std::exception&) {
      // Not available here.
    }
  }
  if (before != nullptr) before->make_current();
  return names;
}

}  // namespace qs
