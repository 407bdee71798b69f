// The OSMesa backend of GlContext (render/gl_context.h): Mesa's OSMesa with llvmpipe, an OpenGL
// 3.3 core context drawing into the framebuffer object that GlContext makes.

#include <cstdint>
#include <new>
#include <string>
#include <vector>

#include "render/gl_backends.h"

namespace qs {

namespace {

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
      // An OpenGL 3.3 core profile; failing that, the default (compatibility) profile, still >= 3.3.
      for (const bool core : {true, false}) {
        std::vector<int> attribs{OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0};
        if (core) attribs.insert(attribs.end(), {OSMESA_PROFILE, OSMESA_CORE_PROFILE});
        attribs.insert(attribs.end(), {OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0});
        handle_.ctx = OSMesaCreateContextAttribs(attribs.data(), nullptr);
        if (handle_.ctx != nullptr) break;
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

}  // namespace

std::unique_ptr<GlContext> make_osmesa_context(int width, int height) {
  return std::make_unique<OsmesaContext>(width, height);
}

}  // namespace qs
