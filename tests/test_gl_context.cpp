// The off-screen GL contexts (render/gl_context.h): both backends create a 3.3+ context, draw the
// same predictable picture with the exact expected colours and top-down orientation, agree byte for
// byte, refuse bad input with a GlError, and can be created and destroyed many times.

#include <dirent.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "render/gl_context.h"
#include "render/gl_util.h"
#include "tests/gl_test_helpers.h"

namespace {

using qs::GlContext;
using qs::GlError;

constexpr int kW = 64;
constexpr int kH = 48;

struct Rgba {
  std::uint8_t r, g, b, a;
  bool operator==(const Rgba&) const = default;
};

std::ostream& operator<<(std::ostream& os, const Rgba& c) {
  return os << "(" << int(c.r) << "," << int(c.g) << "," << int(c.b) << "," << int(c.a) << ")";
}

constexpr Rgba kClear{51, 102, 153, 255};  // glClearColor(0.2, 0.4, 0.6, 1)
constexpr Rgba kRed{255, 0, 0, 255};
constexpr Rgba kGreen{0, 255, 0, 255};
constexpr Rgba kBlue{0, 0, 255, 255};

Rgba at(const std::vector<std::uint8_t>& px, int width, int col, int row_from_top) {
  const std::size_t i = (static_cast<std::size_t>(row_from_top) * width + col) * 4;
  return {px[i], px[i + 1], px[i + 2], px[i + 3]};
}

// The pixel whose centre is nearest to NDC (x, y), as (column, row from the top).
std::pair<int, int> pixel_of(double x, double y, int width, int height) {
  const int col = static_cast<int>((x + 1) / 2 * width);
  const int row_from_bottom = static_cast<int>((y + 1) / 2 * height);
  return {col, height - 1 - row_from_bottom};
}

// Clears to kClear and draws, in NDC:
//   red    one triangle (0,-3) (0,3) (-3,0): after clipping, exactly the left half x < 0;
//   green  the quadrant x > 0, y > 0 (two triangles): the TOP right of the image;
//   blue   the triangle (0.25,-0.25) (0.75,-0.25) (0.5,-0.75), in the bottom right.
// Then reads the image back, row 0 at the top.
void draw_scene(const GlContext& ctx, std::vector<std::uint8_t>& px) {
  ctx.make_current();
  const qs::GlFunctions& gl = ctx.gl();
  const char* vs =
      "#version 330 core\n"
      "layout(location = 0) in vec2 pos;\n"
      "void main() { gl_Position = vec4(pos, 0.0, 1.0); }\n";
  const char* fs =
      "#version 330 core\n"
      "uniform vec4 color;\n"
      "out vec4 frag;\n"
      "void main() { frag = color; }\n";
  const GLuint prog = qs::glu::link_program(gl, "", vs, fs, "test", "scene");  // GlError fails the test

  const float verts[] = {
      0.0f,  -3.0f,  0.0f,  3.0f,   -3.0f, 0.0f,                                        // red
      0.0f,  0.0f,   1.0f,  0.0f,   1.0f,  1.0f,   0.0f, 0.0f, 1.0f, 1.0f, 0.0f, 1.0f,  // green
      0.25f, -0.25f, 0.75f, -0.25f, 0.5f,  -0.75f,                                      // blue
  };
  GLuint vao = 0, vbo = 0;
  gl.glGenVertexArrays(1, &vao);
  gl.glBindVertexArray(vao);
  gl.glGenBuffers(1, &vbo);
  gl.glBindBuffer(GL_ARRAY_BUFFER, vbo);
  gl.glBufferData(GL_ARRAY_BUFFER, sizeof verts, verts, GL_STATIC_DRAW);
  gl.glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  gl.glEnableVertexAttribArray(0);

  gl.glBindFramebuffer(GL_FRAMEBUFFER, ctx.framebuffer());
  gl.glViewport(0, 0, ctx.width(), ctx.height());
  gl.glClearColor(0.2f, 0.4f, 0.6f, 1.0f);
  gl.glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  gl.glUseProgram(prog);
  const GLint color = gl.glGetUniformLocation(prog, "color");
  ASSERT_GE(color, 0);
  gl.glUniform4f(color, 1, 0, 0, 1);
  gl.glDrawArrays(GL_TRIANGLES, 0, 3);
  gl.glUniform4f(color, 0, 1, 0, 1);
  gl.glDrawArrays(GL_TRIANGLES, 3, 6);
  gl.glUniform4f(color, 0, 0, 1, 1);
  gl.glDrawArrays(GL_TRIANGLES, 9, 3);
  ASSERT_EQ(gl.glGetError(), static_cast<GLenum>(GL_NO_ERROR));

  ctx.read_pixels(px);

  gl.glUseProgram(0);
  gl.glDeleteProgram(prog);
  gl.glBindVertexArray(0);
  gl.glDeleteVertexArrays(1, &vao);
  gl.glBindBuffer(GL_ARRAY_BUFFER, 0);
  gl.glDeleteBuffers(1, &vbo);
  ASSERT_EQ(gl.glGetError(), static_cast<GLenum>(GL_NO_ERROR));
}

// Every pixel of the scene is predictable from its centre, except centres exactly on an edge (odd
// sizes; which side gets them is the rasteriser's rule) and those near the blue triangle's edges.
void check_scene(const std::vector<std::uint8_t>& px, int w, int h) {
  ASSERT_EQ(px.size(), static_cast<std::size_t>(w) * h * 4);
  int checked = 0;
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const double x = (col + 0.5) / w * 2 - 1;  // NDC of the pixel centre, row 0 at the top
      const double y = 1 - (row + 0.5) / h * 2;
      if (x == 0 || y == 0) continue;
      if (x > 0.2 && x < 0.8 && y < -0.2 && y > -0.8) continue;  // around the blue triangle
      const bool top = y > 0;  // the top half of NDC must come out as rows 0 .. h/2 of the image
      const Rgba want = x < 0 ? kRed : (top ? kGreen : kClear);
      ASSERT_EQ(at(px, w, col, row), want) << "pixel (col " << col << ", row " << row << " from the top)";
      ++checked;
    }
  }
  EXPECT_GT(checked, w * h * 3 / 4);
  // Orientation, explicitly: green (top of NDC) in the first rows, clear colour in the last rows.
  EXPECT_EQ(at(px, w, w - 1, 0), kGreen);
  EXPECT_EQ(at(px, w, w - 1, h - 1), kClear);
  EXPECT_EQ(at(px, w, 0, 0), kRed);
  EXPECT_EQ(at(px, w, 0, h - 1), kRed);
  // The triangle: its centroid and points inside are blue, points just outside its edges are not.
  const auto [cx, cy] = pixel_of(0.5, -0.4166, w, h);
  EXPECT_EQ(at(px, w, cx, cy), kBlue) << "centroid pixel " << cx << "," << cy;
  const auto [ix, iy] = pixel_of(0.5, -0.3, w, h);
  EXPECT_EQ(at(px, w, ix, iy), kBlue);
  const auto [ox, oy] = pixel_of(0.3, -0.7, w, h);  // left of the edge (0.25,-0.25)-(0.5,-0.75)
  EXPECT_EQ(at(px, w, ox, oy), kClear);
  const auto [qx, qy] = pixel_of(0.72, -0.7, w, h);  // right of the edge (0.75,-0.25)-(0.5,-0.75)
  EXPECT_EQ(at(px, w, qx, qy), kClear);
}

class GlContextBackend : public ::testing::TestWithParam<std::string> {};

TEST_P(GlContextBackend, CreatesA33CoreContextWithItsFramebuffer) {
  QS_MAKE_OR_SKIP(ctx, GetParam(), kW, kH);
  EXPECT_EQ(ctx->backend(), GetParam());
  EXPECT_EQ(ctx->width(), kW);
  EXPECT_EQ(ctx->height(), kH);
  EXPECT_TRUE(ctx->is_current());
  EXPECT_EQ(GlContext::current(), ctx.get());
  const std::string r = ctx->renderer();
  EXPECT_FALSE(r.empty());
  if (std::getenv("GALLIUM_DRIVER") == nullptr) {
    EXPECT_NE(r.find("llvmpipe"), std::string::npos) << r;
  }
  EXPECT_NE(r.find("OpenGL "), std::string::npos) << r;
  std::cout << "  " << GetParam() << ": " << r << "\n";

  const qs::GlFunctions& gl = ctx->gl();
  GLint major = 0, minor = 0;
  gl.glGetIntegerv(GL_MAJOR_VERSION, &major);
  gl.glGetIntegerv(GL_MINOR_VERSION, &minor);
  EXPECT_TRUE(major > 3 || (major == 3 && minor >= 3)) << major << "." << minor;
  EXPECT_EQ(ctx->gl_major(), major);
  EXPECT_EQ(ctx->gl_minor(), minor);
  GLint profile = 0;
  gl.glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT) << "profile mask " << profile;

  // The FBO is bound for drawing and reading, the viewport covers it.
  EXPECT_NE(ctx->framebuffer(), 0u);
  GLint draw_fbo = -1, read_fbo = -1;
  gl.glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw_fbo);
  gl.glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fbo);
  EXPECT_EQ(static_cast<unsigned>(draw_fbo), ctx->framebuffer());
  EXPECT_EQ(static_cast<unsigned>(read_fbo), ctx->framebuffer());
  EXPECT_EQ(gl.glCheckFramebufferStatus(GL_FRAMEBUFFER), static_cast<GLenum>(GL_FRAMEBUFFER_COMPLETE));
  GLint vp[4] = {-1, -1, -1, -1};
  gl.glGetIntegerv(GL_VIEWPORT, vp);
  EXPECT_EQ(vp[0], 0);
  EXPECT_EQ(vp[1], 0);
  EXPECT_EQ(vp[2], kW);
  EXPECT_EQ(vp[3], kH);
  EXPECT_EQ(gl.glGetError(), static_cast<GLenum>(GL_NO_ERROR));

  // Every entry point of the table was loaded.
#define QS_CHECK_LOADED(name, type) EXPECT_NE(gl.name, nullptr) << #name;
  QS_GL_FUNCTIONS(QS_CHECK_LOADED)
#undef QS_CHECK_LOADED
}

TEST_P(GlContextBackend, DrawsTheExpectedPixelsTopDown) {
  QS_MAKE_OR_SKIP(ctx, GetParam(), kW, kH);
  std::vector<std::uint8_t> px;
  ASSERT_NO_FATAL_FAILURE(draw_scene(*ctx, px));
  ASSERT_NO_FATAL_FAILURE(check_scene(px, kW, kH));

  // The same drawing again in the same context is identical; an odd size works too.
  std::vector<std::uint8_t> again;
  ASSERT_NO_FATAL_FAILURE(draw_scene(*ctx, again));
  EXPECT_TRUE(px == again);
  ctx.reset();
  QS_MAKE_OR_SKIP(odd, GetParam(), 37, 23);
  ASSERT_NO_FATAL_FAILURE(draw_scene(*odd, px));
  ASSERT_NO_FATAL_FAILURE(check_scene(px, 37, 23));
}

INSTANTIATE_TEST_SUITE_P(GlContext, GlContextBackend, ::testing::Values("osmesa", "egl"),
                         [](const auto& info) { return info.param; });

TEST(GlContextCompare, OsmesaAndEglGiveByteIdenticalPixels) {
  std::vector<std::uint8_t> osmesa1, osmesa2, egl;
  {
    QS_MAKE_OR_SKIP(ctx, "osmesa", kW, kH);
    ASSERT_NO_FATAL_FAILURE(draw_scene(*ctx, osmesa1));
  }
  {
    QS_MAKE_OR_SKIP(ctx, "osmesa", kW, kH);
    ASSERT_NO_FATAL_FAILURE(draw_scene(*ctx, osmesa2));
  }
  {
    QS_MAKE_OR_SKIP(ctx, "egl", kW, kH);
    ASSERT_NO_FATAL_FAILURE(draw_scene(*ctx, egl));
  }
  ASSERT_NO_FATAL_FAILURE(check_scene(osmesa1, kW, kH));
  EXPECT_TRUE(osmesa1 == osmesa2) << "two OSMesa renders of the same drawing differ";
  EXPECT_TRUE(osmesa1 == egl) << "OSMesa and EGL renders of the same drawing differ";
}

TEST(GlContextCompare, TwoLiveContextsOnOneThreadStaySeparate) {
  QS_MAKE_OR_SKIP(a, "osmesa", kW, kH);
  QS_MAKE_OR_SKIP(b, "egl", kW, kH);
  EXPECT_TRUE(b->is_current());  // the newest is current
  // Clear each to its own colour, interleaved.
  a->make_current();
  a->gl().glClearColor(1, 0, 0, 1);
  a->gl().glClear(GL_COLOR_BUFFER_BIT);
  b->make_current();
  b->gl().glClearColor(0, 0, 1, 1);
  b->gl().glClear(GL_COLOR_BUFFER_BIT);
  std::vector<std::uint8_t> pa, pb;
  a->read_pixels(pa);  // makes a current itself
  EXPECT_TRUE(a->is_current());
  b->read_pixels(pb);
  EXPECT_EQ(at(pa, kW, 5, 5), kRed);
  EXPECT_EQ(at(pb, kW, 5, 5), kBlue);
  // Both still draw the full scene correctly after switching back and forth.
  ASSERT_NO_FATAL_FAILURE(draw_scene(*a, pa));
  ASSERT_NO_FATAL_FAILURE(draw_scene(*b, pb));
  ASSERT_NO_FATAL_FAILURE(check_scene(pa, kW, kH));
  EXPECT_TRUE(pa == pb);
  // Destroying the context that is not current leaves the current one current and working.
  a->make_current();
  b.reset();
  EXPECT_TRUE(a->is_current());
  ASSERT_NO_FATAL_FAILURE(draw_scene(*a, pa));
  ASSERT_NO_FATAL_FAILURE(check_scene(pa, kW, kH));
  // Destroying the current one leaves none.
  a.reset();
  EXPECT_EQ(GlContext::current(), nullptr);
}

TEST(GlContextThreads, UseFromAnotherThreadIsRefused) {
  QS_MAKE_OR_SKIP(ctx, "osmesa", 16, 16);
  std::string error;
  std::thread t([&] {
    std::vector<std::uint8_t> px;
    try {
      ctx->read_pixels(px);
    } catch (const GlError& e) {
      error = e.what();
    }
  });
  t.join();
  EXPECT_NE(error.find("thread"), std::string::npos) << error;
  std::vector<std::uint8_t> px;
  EXPECT_NO_THROW(ctx->read_pixels(px));  // still fine on its own thread
}

std::string error_of(const std::string& backend, int w, int h) {
  try {
    qs::make_gl_context(backend, w, h);
  } catch (const GlError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a GlError: ") + e.what();
  }
  return "no error";
}

TEST(GlContextErrors, BadBackendAndSizeAreRefused) {
  const std::string bad = error_of("vulkan", kW, kH);
  EXPECT_NE(bad.find("'vulkan'"), std::string::npos) << bad;
  EXPECT_NE(bad.find("osmesa"), std::string::npos) << bad;
  EXPECT_NE(bad.find("egl"), std::string::npos) << bad;
  EXPECT_NE(error_of("", kW, kH).find("allowed: osmesa, egl"), std::string::npos);

  for (const std::string backend : {"osmesa", "egl"}) {
    const std::string w0 = error_of(backend, 0, kH);
    EXPECT_NE(w0.find("width = 0"), std::string::npos) << w0;
    EXPECT_NE(w0.find("1 <= width <= 16384"), std::string::npos) << w0;
    EXPECT_NE(w0.find(backend), std::string::npos) << w0;
    const std::string h0 = error_of(backend, kW, 0);
    EXPECT_NE(h0.find("height = 0"), std::string::npos) << h0;
    const std::string w20k = error_of(backend, 20000, kH);
    EXPECT_NE(w20k.find("width = 20000"), std::string::npos) << w20k;
    EXPECT_NE(w20k.find("1 <= width <= 16384"), std::string::npos) << w20k;
    const std::string h20k = error_of(backend, kW, 20000);
    EXPECT_NE(h20k.find("height = 20000"), std::string::npos) << h20k;
    EXPECT_NE(h20k.find("1 <= height <= 16384"), std::string::npos) << h20k;
    const std::string neg = error_of(backend, -5, kH);
    EXPECT_NE(neg.find("width = -5"), std::string::npos) << neg;
  }
  // The refusals left no context current and did not break creation.
  EXPECT_EQ(GlContext::current(), nullptr);
  QS_MAKE_OR_SKIP(ctx, "osmesa", 8, 8);
}

TEST(GlContextBackends, BothAreAvailableHere) {
  const std::vector<std::string> names = qs::available_gl_backends();
  EXPECT_EQ(names, (std::vector<std::string>{"osmesa", "egl"}));
  EXPECT_EQ(GlContext::current(), nullptr);
  // Probing leaves the caller's current context current.
  QS_MAKE_OR_SKIP(ctx, "osmesa", 8, 8);
  EXPECT_EQ(qs::available_gl_backends().size(), 2u);
  EXPECT_TRUE(ctx->is_current());
  std::vector<std::uint8_t> px;
  ctx->gl().glClearColor(0, 1, 0, 1);
  ctx->gl().glClear(GL_COLOR_BUFFER_BIT);
  ctx->read_pixels(px);
  EXPECT_EQ(at(px, 8, 3, 3), kGreen);
}

int open_fds() {
  int n = 0;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (readdir(d) != nullptr) ++n;
    closedir(d);
  }
  return n;
}

TEST(GlContextLifetime, TwentyContextsInARowPerBackend) {
  for (const std::string backend : {"osmesa", "egl"}) {
    { QS_MAKE_OR_SKIP(warm, backend, 16, 16); }  // loads the drivers once
    const int fds_before = open_fds();
    for (int i = 0; i < 20; ++i) {
      QS_MAKE_OR_SKIP(ctx, backend, 32 + i, 24 + i);
      const float g = static_cast<float>(i) / 255.0f;
      ctx->gl().glClearColor(0, g, 1, 1);
      ctx->gl().glClear(GL_COLOR_BUFFER_BIT);
      std::vector<std::uint8_t> px;
      ctx->read_pixels(px);
      ASSERT_EQ(px.size(), static_cast<std::size_t>(32 + i) * (24 + i) * 4);
      ASSERT_EQ(at(px, 32 + i, 31 + i, 23 + i), (Rgba{0, static_cast<std::uint8_t>(i), 255, 255}))
          << backend << " context " << i;
    }
    EXPECT_EQ(GlContext::current(), nullptr);
    EXPECT_LE(open_fds(), fds_before) << backend << ": file descriptors leak";
    // And a full drawing still works afterwards.
    QS_MAKE_OR_SKIP(last, backend, kW, kH);
    std::vector<std::uint8_t> px;
    ASSERT_NO_FATAL_FAILURE(draw_scene(*last, px));
    ASSERT_NO_FATAL_FAILURE(check_scene(px, kW, kH));
  }
}

}  // namespace

namespace qs {
namespace {

// A user who only wants data needs no GL library: the binary does not link OSMesa or EGL (they
// are loaded when a context is first made), and a run without pictures never loads them.
TEST(GlContextLoading, TheBinaryDoesNotLinkTheGlLibraries) {
  FILE* f = popen((std::string("ldd ") + QS_BINARY + " 2>&1").c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, f)) out += buf;
  pclose(f);
  ASSERT_NE(out.find("libc.so"), std::string::npos) << out;  // ldd did run
  EXPECT_EQ(out.find("libOSMesa"), std::string::npos) << out;
  EXPECT_EQ(out.find("libEGL"), std::string::npos) << out;
  EXPECT_EQ(out.find("libGL"), std::string::npos) << out;
}

}  // namespace
}  // namespace qs
