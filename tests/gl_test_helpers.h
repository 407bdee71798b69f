#pragma once
// What the GL tests share (test_gl_context, test_frame_renderer, test_plot): a context or a
// skip with the backend's error, the first available backend, pixel reads and colour text.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include "render/gl_context.h"
#include "render/png.h"
#include "render/render_options.h"

namespace qs::test {

// llvmpipe reads LP_NUM_THREADS when its first context is created: set it before any test runs.
inline const bool kSingleThreadedLlvmpipe = [] { return setenv("LP_NUM_THREADS", "1", 0) == 0; }();

/// The first backend that makes a context here ("osmesa" if none does: its tests then skip).
inline std::string first_backend() {
  const auto b = qs::available_gl_backends();
  return b.empty() ? std::string("osmesa") : b.front();
}

/// The RGB of pixel (x, y), row 0 at the top.
inline qs::Rgb px(const qs::Image& img, int x, int y) {
  const std::uint8_t* p = img.at(x, y);
  return {p[0], p[1], p[2]};
}

/// "(r,g,b)".
inline std::string str(const qs::Rgb& c) {
  return "(" + std::to_string(c[0]) + "," + std::to_string(c[1]) + "," + std::to_string(c[2]) + ")";
}

}  // namespace qs::test

// Creates a w x h context of `backend` into `var`, or skips the test with the error text.
#define QS_MAKE_OR_SKIP(var, backend, w, h)                    \
  std::unique_ptr<qs::GlContext> var;                          \
  try {                                                        \
    var = qs::make_gl_context(backend, w, h);                  \
  } catch (const qs::GlError& e) {                             \
    GTEST_SKIP() << "backend " << backend << ": " << e.what(); \
  }
