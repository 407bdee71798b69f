// GlContext (render/gl_context.h): what both backends share (the function table, the version
// check, the framebuffer object, current-ness, the read-back) and the factory. The backends are
// render/gl_osmesa.cpp and render/gl_egl.cpp; the loader render/gl_loader.cpp.

#include "render/gl_context.h"

#include <algorithm>
#include <cstring>
#include <utility>

#include "render/gl_backends.h"
#include "render/render_options.h"

namespace qs {

namespace {
constexpr int kMaxSize = kMaxImageSize;  // render/render_options.h
constexpr const char* kAllowed = "osmesa, egl";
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
    if (backend == "osmesa") return make_osmesa_context(width, height);
    return make_egl_context(width, height);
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
