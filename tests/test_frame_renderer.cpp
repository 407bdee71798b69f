// The frame renderer (render/frame_renderer.h), its colour maps (render/colormap.h) and font
// (render/font.h): exact colours at known places of a small fixed scene, orientation,
// anti-aliased edges, a golden image shared by both GL backends, determinism, refused options,
// chain ratios per frame and with a fixed force scale, the chain legend, and the time of a
// 24,000-particle frame at 1920x1080 (printed, not asserted).
//
// Regenerate the golden on purpose: QS_UPDATE_GOLDEN=1 build/bin/qs_tests --gtest_filter='FrameRenderer*Golden*'
// writes tests/golden/frame_small.png from the first available backend (and says so).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "render/colormap.h"
#include "render/font.h"
#include "render/frame_renderer.h"
#include "render/gl_context.h"
#include "render/imgdiff.h"
#include "render/png.h"
#include "sim/core.h"
#include "tests/gl_test_helpers.h"
#include "tests/golden.h"

namespace {

using qs::test::first_backend;
using qs::test::px;
using qs::test::str;

using qs::Rgb;

constexpr const char* kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
constexpr double kBoxW = 0.05, kBoxH = 0.03;
constexpr int kW = 320, kH = 240;

Rgb px_at(const qs::Image& img, const std::array<double, 2>& p) {
  return px(img, static_cast<int>(std::floor(p[0])), static_cast<int>(std::floor(p[1])));
}

// The small fixed scene: 10 x 3 bed discs of radius 2 mm on a 5 mm grid from (2.5, 2.5) mm, one
// more high up at (10, 26) mm, an intruder of radius 4 mm resting on disc (6, 2), and contacts:
// two bed-bed, one strong intruder-bed, one weak, and one with each wall.
struct Scene {
  qs::Frame f;
  static std::uint32_t grid(int i, int j) { return static_cast<std::uint32_t>(j * 10 + i); }
  static constexpr std::uint32_t kTop = 30, kIntruder = 31;
};

Scene small_scene() {
  Scene s;
  qs::Frame& f = s.f;
  f.step = 1234;
  f.time = 0.1234;
  const auto add = [&](double x, double y, double r, std::uint8_t m, double vx, double vy) {
    f.id.push_back(static_cast<std::uint32_t>(f.id.size()));
    f.material.push_back(m);
    f.radius.push_back(r);
    f.x.push_back(x), f.y.push_back(y);
    f.vx.push_back(vx), f.vy.push_back(vy), f.w.push_back(0);
  };
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 10; ++i) add(0.0025 + 0.005 * i, 0.0025 + 0.005 * j, 0.002, 0, 0.01 * i, -0.005 * j);
  }
  add(0.010, 0.026, 0.002, 0, 0.0, 0.05);     // near the top of the box
  add(0.0325, 0.0185, 0.004, 1, 0.0, -0.08);  // the intruder, touching disc (6, 2)
  const auto contact = [&](std::uint32_t i, std::uint32_t j, bool wall, double fn) {
    f.contacts.push_back(qs::FrameContact{i, j, wall, fn, 0.0, 1e-6});
  };
  contact(Scene::grid(2, 0), Scene::grid(3, 0), false, 1.0);
  contact(Scene::grid(2, 1), Scene::grid(2, 0), false, 0.5);
  contact(Scene::kIntruder, Scene::grid(6, 2), false, 4.0);    // strong: 4 / <Fn> = 2.88
  contact(Scene::grid(5, 1), Scene::grid(6, 1), false, 0.05);  // weak: 0.036 < threshold
  contact(Scene::grid(0, 0), 0, true, 1.5);                    // floor
  contact(Scene::grid(0, 1), 1, true, 0.8);                    // left wall
  contact(Scene::grid(9, 1), 2, true, 1.2);                    // right wall
  return s;
}
constexpr double kMeanFn = (1.0 + 0.5 + 4.0 + 0.05) / 4;  // over the particle-particle contacts

qs::RenderOptions geometry_options() {
  qs::RenderOptions o;
  o.width = kW, o.height = kH;
  o.color_by = "flat";
  o.overlays = false;
  o.force_chains = true;
  o.chain_threshold = 0.3;
  return o;
}

qs::RenderOptions golden_options() {
  qs::RenderOptions o;
  o.width = kW, o.height = kH;
  o.color_by = "speed";
  o.range_min = 0.0, o.range_max = 0.1;
  o.force_chains = true;
  o.chain_threshold = 0.3;
  o.overlays = true;
  return o;
}

// ---------------------------------------------------------------- Colormap

TEST(Colormap, ViridisIsMatplotlibsTable) {
  const qs::Colormap v = qs::Colormap::load("viridis");
  EXPECT_EQ(v.name(), "viridis");
  ASSERT_EQ(v.size(), 256u);
  EXPECT_DOUBLE_EQ(v.entry(0)[0], 0.267004);
  EXPECT_DOUBLE_EQ(v.entry(0)[1], 0.004874);
  EXPECT_DOUBLE_EQ(v.entry(0)[2], 0.329415);
  EXPECT_DOUBLE_EQ(v.entry(255)[0], 0.993248);
  EXPECT_DOUBLE_EQ(v.entry(255)[1], 0.906157);
  EXPECT_DOUBLE_EQ(v.entry(255)[2], 0.143936);
  EXPECT_EQ(v.map(0.0), (Rgb{68, 1, 84}));
  EXPECT_EQ(v.map(1.0), (Rgb{253, 231, 37}));
  EXPECT_EQ(v.map(-3.0), v.map(0.0));  // clamped
  EXPECT_EQ(v.map(7.0), v.map(1.0));
  EXPECT_EQ(v.map(std::nan("")), v.map(0.0));
  // t = 0.5 lies halfway between entries 127 and 128
  for (int c = 0; c < 3; ++c) {
    const double want = 0.5 * (v.entry(127)[c] + v.entry(128)[c]) * 255.0;
    EXPECT_EQ(v.map(0.5)[c], static_cast<std::uint8_t>(std::lround(want))) << "channel " << c;
  }
  // t = k / 255 is entry k exactly
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(v.map(100.0 / 255.0)[c], static_cast<std::uint8_t>(std::lround(v.entry(100)[c] * 255.0)));
  }
}

TEST(Colormap, InterpolatesLinearly) {
  const qs::Colormap m = qs::Colormap::from_table("ramp", {{0, 0, 0}, {1, 0.5, 0}});
  EXPECT_EQ(m.map(0.25), (Rgb{64, 32, 0}));  // 63.75 -> 64, 31.875 -> 32
  EXPECT_EQ(m.map(1.0), (Rgb{255, 128, 0}));
}

TEST(Colormap, MissingMapNamesTheFile) {
  try {
    qs::Colormap::load("no_such_map");
    FAIL() << "no error";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("colormaps/no_such_map.txt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(qs::Colormap::load("../viridis"), qs::ParameterError);
}

// ---------------------------------------------------------------- Font

TEST(Font, LoadsDejaVuSansAndMeasuresText) {
  const qs::Font f = qs::Font::load(kFont, 16.0f);
  EXPECT_GT(f.atlas_width(), 0);
  EXPECT_EQ(f.atlas().size(), static_cast<std::size_t>(f.atlas_width()) * f.atlas_height());
  EXPECT_TRUE(std::any_of(f.atlas().begin(), f.atlas().end(), [](std::uint8_t b) { return b > 0; }));
  EXPECT_GT(f.ascent(), 0);
  EXPECT_LT(f.descent(), 0);
  const float a = f.text_width("a"), b = f.text_width("b"), ab = f.text_width("ab");
  EXPECT_GT(a, 0);
  EXPECT_GT(b, 0);
  EXPECT_NEAR(ab, a + b, 1.0);
  EXPECT_GT(f.text_width("WWW"), f.text_width("iii"));  // proportional
  // a glyph quad per visible character; spaces advance without a quad
  const auto q = f.layout("t = 1", 10, 20);
  EXPECT_EQ(q.size(), 3u);
  for (const qs::GlyphQuad& g : q) {
    EXPECT_LT(g.x0, g.x1);
    EXPECT_LT(g.y0, g.y1);
    EXPECT_LE(g.y1, 20 + 1 - f.descent());  // below the baseline by at most the descent
    EXPECT_GE(g.s0, 0);
    EXPECT_LE(g.s1, 1);
  }
}

TEST(Font, MissingOrBadFontIsAClearError) {
  try {
    qs::Font::load("/no/such/font.ttf", 16.0f);
    FAIL() << "no error";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/font.ttf"), std::string::npos) << e.what();
  }
  const std::string not_font = std::string(QS_SOURCE_DIR) + "/README.md";
  try {
    qs::Font::load(not_font, 16.0f);
    FAIL() << "no error";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("not a TrueType"), std::string::npos) << e.what();
  }
  EXPECT_THROW(qs::Font::load(kFont, 0.0f), qs::ParameterError);
}

// ---------------------------------------------------------------- FrameRenderer

TEST(FrameRenderer, ChainColourRamp) {
  EXPECT_EQ(qs::chain_color(0.0), (Rgb{120, 0, 0}));
  EXPECT_EQ(qs::chain_color(1.6), (Rgb{230, 40, 0}));
  EXPECT_EQ(qs::chain_color(3.0), (Rgb{255, 225, 50}));
  EXPECT_EQ(qs::chain_color(9.0), (Rgb{255, 225, 50}));
}

TEST(FrameRenderer, RefusesBadOptionsNamingThem) {
  const auto refused = [](qs::RenderOptions o, const std::string& name) {
    try {
      qs::check_render_options(o);
      ADD_FAILURE() << name << ": no error";
    } catch (const qs::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  qs::RenderOptions o;
  EXPECT_NO_THROW(qs::check_render_options(o));
  o.color_by = "mass";
  refused(o, "color_by");
  o = {}, o.zoom = 0;
  refused(o, "zoom");
  o = {}, o.zoom = -2;
  refused(o, "zoom");
  o = {}, o.width = -1;  // 0 is auto (fitted_size), resolved before drawing
  refused(o, "width");
  o = {}, o.width = 16385;
  refused(o, "width");
  o = {}, o.height = -1;
  refused(o, "height");
  o = {}, o.camera = "orbit";
  refused(o, "camera");
  o = {}, o.chain_width = 0;
  refused(o, "chain_width");
  o = {}, o.chain_threshold = -1;
  refused(o, "chain_threshold");
  o = {}, o.chain_force = -1;
  refused(o, "chain_force");
  o = {}, o.chain_force = std::numeric_limits<double>::quiet_NaN();
  refused(o, "chain_force");
  o = {}, o.range_min = 1, o.range_max = 0;
  refused(o, "range_min");
  {
    qs::RenderOptions m;
    m.color_by = "mass";
    try {
      qs::check_render_options(m);
    } catch (const qs::ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find("speed, vy, contacts, layer, flat"), std::string::npos) << e.what();
    }
  }
  // through the constructor too, before any GL work; and a missing colour map / font names the file
  QS_MAKE_OR_SKIP(ctx, first_backend(), kW, kH);
  qs::RenderOptions g = geometry_options();
  g.zoom = 0;
  EXPECT_THROW(qs::FrameRenderer(*ctx, g, kBoxW, kBoxH), qs::ParameterError);
  g = geometry_options();
  g.width = 321;  // not the context's size
  EXPECT_THROW(qs::FrameRenderer(*ctx, g, kBoxW, kBoxH), qs::ParameterError);
  g = geometry_options();
  EXPECT_THROW(qs::FrameRenderer(*ctx, g, 0.0, kBoxH), qs::ParameterError);
  g.colormap = "nope";
  try {
    qs::FrameRenderer r(*ctx, g, kBoxW, kBoxH);
    ADD_FAILURE() << "no error";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.txt"), std::string::npos) << e.what();
  }
  g = golden_options();
  g.font = "/no/such.ttf";
  try {
    qs::FrameRenderer r(*ctx, g, kBoxW, kBoxH);
    ADD_FAILURE() << "no error";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such.ttf"), std::string::npos) << e.what();
  }
}

TEST(FrameRenderer, SmallSceneGeometry) {
  QS_MAKE_OR_SKIP(ctx, first_backend(), kW, kH);
  const Scene s = small_scene();
  const qs::Frame& f = s.f;
  qs::FrameRenderer r(*ctx, geometry_options(), kBoxW, kBoxH);
  const qs::Image img = r.render(f);
  ASSERT_EQ(img.width, kW);
  ASSERT_EQ(img.height, kH);
  ASSERT_EQ(img.channels, 3);
  const auto P = [&](double x, double y) { return r.to_pixel(x, y); };

  // letterboxed with the same scale in x and y: the box (0.05 wide) fills the width
  EXPECT_GT(r.scale() * kBoxW, 0.9 * kW);
  EXPECT_LE(r.scale() * kBoxW, kW);
  // every bed disc centre has the flat colour
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 10; ++i) {
      const std::uint32_t k = Scene::grid(i, j);
      if (k == Scene::grid(6, 2) || k == Scene::grid(2, 0) || k == Scene::grid(2, 1) || k == Scene::grid(3, 0) ||
          k == Scene::grid(0, 0) || k == Scene::grid(0, 1) || k == Scene::grid(9, 1)) {
        continue;  // a chain ends at these centres
      }
      EXPECT_EQ(px_at(img, P(f.x[k], f.y[k])), qs::kFlatColor) << "disc " << i << "," << j;
    }
  }
  // a gap between four discs is background
  EXPECT_EQ(px_at(img, P(0.005, 0.005)), qs::kBackground);
  EXPECT_EQ(px_at(img, P(0.040, 0.022)), qs::kBackground);
  // the intruder: fill at its centre (the chain leaves it downwards), darker rim 1 px inside its edge
  const double xi = f.x[Scene::kIntruder], yi = f.y[Scene::kIntruder], ri = f.radius[Scene::kIntruder];
  EXPECT_EQ(px_at(img, P(xi - ri / 2, yi)), qs::kIntruderFill);
  {
    const auto e = P(xi, yi + ri);  // top edge, pixel y grows downwards: go 1 px inside
    const Rgb rim = px(img, static_cast<int>(std::floor(e[0])), static_cast<int>(std::floor(e[1] + 1.0)));
    EXPECT_EQ(rim, qs::kIntruderRim) << str(rim);
  }
  // the walls: grey bars just below the floor and just outside each side wall
  const double tw_m = 1.5 / r.scale();  // 1.5 px into a 3 px bar
  EXPECT_EQ(px_at(img, P(0.025, -tw_m)), qs::kWallColor);
  EXPECT_EQ(px_at(img, P(-tw_m, 0.015)), qs::kWallColor);
  EXPECT_EQ(px_at(img, P(kBoxW + tw_m, 0.015)), qs::kWallColor);
  EXPECT_EQ(px_at(img, P(0.025, kBoxH + 3 * tw_m)), qs::kBackground);  // the top is open
  // the strong chain (intruder - disc (6,2)), at its midpoint: the ramp's colour at 4 / <Fn>
  const std::uint32_t d62 = Scene::grid(6, 2);
  const Rgb strong = px_at(img, P((xi + f.x[d62]) / 2, (yi + f.y[d62]) / 2));
  EXPECT_EQ(strong, qs::chain_color(4.0 / kMeanFn)) << str(strong);
  EXPECT_GT(strong[0], 200);
  EXPECT_LT(strong[2], 100);  // red / yellow dominant
  // a bed chain (ratio 1 / <Fn> = 0.72) between discs (2,0) and (3,0), in the gap between them
  const Rgb bed_chain = px_at(img, P(0.0150, 0.0025));
  EXPECT_EQ(bed_chain, qs::chain_color(1.0 / kMeanFn)) << str(bed_chain);
  // the weak contact (below the threshold) is not drawn: its midpoint, in the gap, is background
  EXPECT_EQ(px_at(img, P(0.0300, 0.0075)), qs::kBackground);
  // a wall chain: from disc (0,0) down to the floor, just above the floor
  EXPECT_EQ(px_at(img, P(0.0025, 0.0001)), qs::chain_color(1.5 / kMeanFn));
  // orientation: the disc near the top of the box is in the top half of the image, the floor below
  const auto top = P(f.x[Scene::kTop], f.y[Scene::kTop]);
  EXPECT_LT(top[1], kH / 2.0);
  EXPECT_EQ(px_at(img, top), qs::kFlatColor);
  EXPECT_GT(P(0, 0)[1], kH / 2.0);
  // left stays left
  EXPECT_LT(P(f.x[Scene::grid(0, 0)], 0)[0], kW / 2.0);

  // anti-aliasing: along the row through disc (4,1)'s centre, from the centre out to the right,
  // the colour goes from the disc's to the background within at most 2 px, with an intermediate value
  const std::uint32_t d41 = Scene::grid(4, 1);
  const auto c = P(f.x[d41], f.y[d41]);
  const int row = static_cast<int>(std::floor(c[1]));
  int first_not_disc = -1, first_bg = -1;
  for (int x = static_cast<int>(std::floor(c[0])); x < kW; ++x) {
    const Rgb v = px(img, x, row);
    if (first_not_disc < 0 && v != qs::kFlatColor) first_not_disc = x;
    if (v == qs::kBackground) {
      first_bg = x;
      break;
    }
  }
  ASSERT_GE(first_not_disc, 0);
  ASSERT_GE(first_bg, 0);
  const int ramp = first_bg - first_not_disc;  // intermediate pixels
  EXPECT_GE(ramp, 1);
  EXPECT_LE(ramp, 2);
  const Rgb mid = px(img, first_not_disc, row);
  EXPECT_GT(mid[0], qs::kFlatColor[0]);  // between the disc (90) and the background (246)
  EXPECT_LT(mid[0], qs::kBackground[0]);
  // the edge is where the radius says: the ramp pixel is within 1 px of centre + radius
  EXPECT_NEAR(first_not_disc + 0.5, c[0] + f.radius[d41] * r.scale(), 1.0);
}

TEST(FrameRenderer, ColourByFieldAndFollowCamera) {
  QS_MAKE_OR_SKIP(ctx, first_backend(), kW, kH);
  const Scene s = small_scene();
  qs::RenderOptions o = geometry_options();
  o.color_by = "speed";
  o.force_chains = false;
  qs::FrameRenderer r(*ctx, o, kBoxW, kBoxH);
  const qs::Image img = r.render(s.f);
  // range from the frame: min and max speed over the bed particles
  EXPECT_DOUBLE_EQ(r.last_range()[0], 0.0);
  EXPECT_NEAR(r.last_range()[1], std::hypot(0.09, 0.01), 1e-12);
  const qs::Colormap v = qs::Colormap::load("viridis");
  const std::uint32_t k00 = Scene::grid(0, 0), k92 = Scene::grid(9, 2);
  EXPECT_EQ(px_at(img, r.to_pixel(s.f.x[k00], s.f.y[k00])), v.map(0.0));
  EXPECT_EQ(px_at(img, r.to_pixel(s.f.x[k92], s.f.y[k92])), v.map(1.0));

  o.camera = "follow";
  o.zoom = 2.0;
  qs::FrameRenderer rf(*ctx, o, kBoxW, kBoxH);
  const qs::Image fi = rf.render(s.f);
  const auto c = rf.to_pixel(s.f.x[Scene::kIntruder], s.f.y[Scene::kIntruder]);
  EXPECT_NEAR(c[0], kW / 2.0, 1.0);
  EXPECT_NEAR(c[1], kH / 2.0, 1.0);
  EXPECT_NEAR(rf.scale(), 2 * r.scale() * (kW - 4) / (r.scale() * kBoxW), 1e-6 * rf.scale());
  EXPECT_EQ(px_at(fi, {c[0] - 5, c[1]}), qs::kIntruderFill);
}

TEST(FrameRenderer, Deterministic) {
  QS_MAKE_OR_SKIP(ctx, first_backend(), kW, kH);
  const Scene s = small_scene();
  qs::FrameRenderer r(*ctx, golden_options(), kBoxW, kBoxH);
  const qs::Image a = r.render(s.f);
  const qs::Image b = r.render(s.f);
  EXPECT_TRUE(a.pixels == b.pixels);
  qs::FrameRenderer r2(*ctx, golden_options(), kBoxW, kBoxH);
  EXPECT_TRUE(r2.render(s.f).pixels == a.pixels);
}

// Which contacts become chains at which ratio, per frame (|Fn| / <Fn>) and with a fixed force scale
// (|Fn| / chain_force), and what the legend says: no GL needed.
TEST(FrameRenderer, ChainRatiosPerFrameAndWithAFixedForceScale) {
  const Scene s = small_scene();
  const auto& c = s.f.contacts;
  EXPECT_DOUBLE_EQ(qs::mean_normal_force(c), kMeanFn);
  EXPECT_DOUBLE_EQ(qs::chain_reference_force(c, 0.0), kMeanFn);
  EXPECT_EQ(qs::chain_reference_force(c, 2.0), 2.0);
  // only wall contacts: their mean; none: 0 (and no chains)
  EXPECT_DOUBLE_EQ(qs::mean_normal_force({c[4], c[5], c[6]}), (1.5 + 0.8 + 1.2) / 3);
  EXPECT_EQ(qs::mean_normal_force({}), 0.0);
  const auto picked = [&](const qs::RenderOptions& o) {
    std::vector<std::size_t> idx;
    for (const qs::ChainPick& p : qs::select_chains(c, o)) {
      EXPECT_DOUBLE_EQ(p.ratio, std::abs(c[p.contact].fn) / qs::chain_reference_force(c, o.chain_force));
      idx.push_back(p.contact);
    }
    return idx;
  };
  qs::RenderOptions o;
  o.chain_threshold = 0.3;  // per frame: all but the weak one (0.05 / <Fn> = 0.036)
  EXPECT_EQ(picked(o), (std::vector<std::size_t>{0, 1, 2, 4, 5, 6}));
  // fixed scale 2 N, threshold 0.5: |Fn| >= 1 N, whatever the frame's mean: 1.0, 4.0 (intruder), 1.5
  // (floor) and 1.2 (right wall); not 0.5, 0.05 or 0.8 (left wall)
  o.chain_force = 2.0;
  o.chain_threshold = 0.5;
  EXPECT_EQ(picked(o), (std::vector<std::size_t>{0, 2, 4, 6}));
  ASSERT_EQ(qs::select_chains(c, o).size(), 4u);
  EXPECT_EQ(qs::select_chains(c, o)[1].ratio, 2.0);  // the intruder's 4 N at 2 N
  // twice the mean as the fixed scale: half the per-frame ratios, the same ordering
  o.chain_force = 2 * kMeanFn;
  o.chain_threshold = 0.0;
  const auto fixed = qs::select_chains(c, o);
  o.chain_force = 0.0;
  const auto per_frame = qs::select_chains(c, o);
  ASSERT_EQ(fixed.size(), c.size());
  ASSERT_EQ(per_frame.size(), c.size());
  for (std::size_t k = 0; k < c.size(); ++k) EXPECT_NEAR(fixed[k].ratio, per_frame[k].ratio / 2, 1e-15) << k;
  o.force_chains = false;
  EXPECT_TRUE(qs::select_chains(c, o).empty());

  // the legend: multiples of <Fn> per frame, newtons with a fixed scale; the frame's <Fn> in both
  const qs::ChainLegend lf = qs::chain_legend(0.0, kMeanFn);
  EXPECT_EQ(lf.title, "|Fn|/<Fn>");
  EXPECT_EQ(lf.labels, (std::array<std::string, 4>{"0.5", "1", "2", "3"}));
  EXPECT_EQ(lf.mean, "<Fn> = 1.39 N");
  EXPECT_EQ(lf.compact_tail, "x <Fn> (1.39 N)");
  const qs::ChainLegend lx = qs::chain_legend(2.0, kMeanFn);
  EXPECT_EQ(lx.title, "|Fn| (N)");
  EXPECT_EQ(lx.labels, (std::array<std::string, 4>{"1", "2", "4", "6"}));
  EXPECT_EQ(lx.mean, "<Fn> = 1.39 N");
  EXPECT_EQ(lx.compact_tail, "N (<Fn> = 1.39 N)");
  // forces with the SI prefix that keeps them in [1, 1000): the labels by the scale, the mean by itself
  const qs::ChainLegend lu = qs::chain_legend(2e-4, 4.5e-3);
  EXPECT_EQ(lu.title, "|Fn| (uN)");
  EXPECT_EQ(lu.labels, (std::array<std::string, 4>{"100", "200", "400", "600"}));
  EXPECT_EQ(lu.mean, "<Fn> = 4.5 mN");
  EXPECT_EQ(lu.compact_tail, "uN (<Fn> = 4.5 mN)");
  EXPECT_EQ(qs::chain_legend(0.25, 0.0).labels, (std::array<std::string, 4>{"125", "250", "500", "750"}));
  EXPECT_EQ(qs::chain_legend(0.25, 0.0).title, "|Fn| (mN)");
  EXPECT_EQ(qs::chain_legend(0.5, 0.0).labels, (std::array<std::string, 4>{"0.25", "0.5", "1", "1.5"}));
  EXPECT_EQ(qs::chain_legend(0.5, 0.0).title, "|Fn| (N)");
  EXPECT_EQ(qs::chain_legend(0, 0.9997).mean, "<Fn> = 1 N");  // not "1e+03 mN"
  EXPECT_EQ(qs::chain_legend(0.25, 0.0).mean, "<Fn> = 0 N");
  EXPECT_EQ(qs::chain_legend(1500, 2.5e6).title, "|Fn| (kN)");
  EXPECT_EQ(qs::chain_legend(0, 2.5e6).mean, "<Fn> = 2.5 MN");
  EXPECT_EQ(qs::chain_legend(0, 3e-12).mean, "<Fn> = 0.003 nN");
}

// With a fixed force scale a chain's colour depends on its own |Fn| only; per frame it follows <Fn>.
// The legend sits in the bottom band right of the scale bar, its samples in the chain colours.
TEST(FrameRenderer, FixedForceScaleChainsCompareAcrossFramesAndTheLegendShowsThem) {
  constexpr int W = 1280, H = 720;
  QS_MAKE_OR_SKIP(ctx, first_backend(), W, H);
  const Scene a = small_scene();
  Scene b = small_scene();  // the same, with one more strong contact: a larger <Fn>
  b.f.contacts.push_back(qs::FrameContact{Scene::grid(8, 2), Scene::grid(9, 2), false, 6.0, 0.0, 1e-6});
  const double mean_b = (kMeanFn * 4 + 6.0) / 5;
  qs::RenderOptions o = golden_options();
  o.width = W, o.height = H;
  const std::uint32_t d20 = Scene::grid(2, 0);
  const auto bed_chain = [&](qs::FrameRenderer& r, const qs::Image& img) {  // 1 N, between (2,0) and (3,0)
    return px_at(img, r.to_pixel(a.f.x[d20] + 0.0025, a.f.y[d20]));
  };
  {
    qs::FrameRenderer r(*ctx, o, kBoxW, kBoxH);  // per frame
    const qs::Image ia = r.render(a.f);
    EXPECT_EQ(bed_chain(r, ia), qs::chain_color(1.0 / kMeanFn));
    const qs::Image ib = r.render(b.f);
    EXPECT_EQ(bed_chain(r, ib), qs::chain_color(1.0 / mean_b));
    EXPECT_NE(qs::chain_color(1.0 / kMeanFn), qs::chain_color(1.0 / mean_b));
  }
  o.chain_force = 0.5;  // 1 N is ratio 2 in every frame
  qs::FrameRenderer r(*ctx, o, kBoxW, kBoxH);
  const qs::Image ib = r.render(b.f);
  EXPECT_EQ(bed_chain(r, ib), qs::chain_color(2.0));
  const qs::Image ia = r.render(a.f);
  EXPECT_EQ(bed_chain(r, ia), qs::chain_color(2.0));

  // the legend (full form at 1280x720): in the bottom band, inside the image, nothing drawn just
  // left of it (so clear of the scale bar's label), each sample's centre in its ratio's colour
  const auto& lg = r.last_chain_legend();
  const auto area = r.scene_area();
  EXPECT_FALSE(lg.compact);
  EXPECT_GE(lg.box[1], area[3]) << "below the scene area (the colour bar and the time stamp are beside and above it)";
  EXPECT_LE(lg.box[3], H);
  EXPECT_GT(lg.box[0], W / 3);
  EXPECT_LE(lg.box[2], W);
  for (int y = lg.box[1]; y < lg.box[3]; ++y) {
    for (int x = lg.box[0] - 20; x < lg.box[0]; ++x) ASSERT_EQ(px(ia, x, y), qs::kBackground) << x << "," << y;
  }
  double prev_w = 0;
  for (std::size_t k = 0; k < qs::kChainLegendRatios.size(); ++k) {
    const auto& sm = lg.samples[k];
    EXPECT_GE(sm[0], lg.box[0]);
    EXPECT_LE(sm[2], lg.box[2]);
    EXPECT_EQ(px(ia, static_cast<int>((sm[0] + sm[2]) / 2), static_cast<int>(std::floor((sm[1] + sm[3]) / 2))),
              qs::chain_color(qs::kChainLegendRatios[k]))
        << "sample " << k;
    EXPECT_GT(sm[3] - sm[1], prev_w) << "wider with the ratio";
    prev_w = sm[3] - sm[1];
  }
  // as wide as the chain drawn at that ratio (the bed chain is at ratio 2 here: 1 N / 0.5 N)
  EXPECT_NEAR(lg.samples[2][3] - lg.samples[2][1], 2 * 0.35 * 0.002 * r.scale(), 1e-9);
  // no room at 160x120: no legend
  QS_MAKE_OR_SKIP(tiny, first_backend(), 160, 120);
  o.width = 160, o.height = 120;
  qs::FrameRenderer rt(*tiny, o, kBoxW, kBoxH);
  rt.render(a.f);
  EXPECT_EQ(rt.last_chain_legend().box, (std::array<int, 4>{0, 0, 0, 0}));
}

// The small scene with overlays, colour by speed over [0, 0.1] m/s, chains over 0.3 <Fn>: every
// available backend must match tests/golden/frame_small.png exactly, up to the margin stated in
// tests/golden.h (at most 8 pixels off by at most 2 levels).
TEST(FrameRenderer, SmallSceneMatchesGoldenOnEveryBackend) {
  const std::string golden = std::string(QS_SOURCE_DIR) + "/tests/golden/frame_small.png";
  const auto backends = qs::available_gl_backends();
  if (backends.empty()) GTEST_SKIP() << "no GL backend";
  const Scene s = small_scene();
  if (qs::test::golden_update_requested()) {
    auto ctx = qs::make_gl_context(backends.front(), kW, kH);
    qs::FrameRenderer r(*ctx, golden_options(), kBoxW, kBoxH);
    qs::write_png(golden, r.render(s.f), 9);
    std::cout << "  QS_UPDATE_GOLDEN=1: wrote " << golden << " (backend " << backends.front() << ")\n";
    return;
  }
  for (const std::string& b : backends) {
    SCOPED_TRACE("backend " + b);
    auto ctx = qs::make_gl_context(b, kW, kH);
    qs::FrameRenderer r(*ctx, golden_options(), kBoxW, kBoxH);
    qs::test::golden_check(r.render(s.f), golden, "frame_small_" + b);
  }
}

// 24,000 discs on a lattice with 40,000 contacts at 1920x1080: prints the median of three renders.
TEST(FrameRenderer, Time24kParticlesAt1080p) {
  QS_MAKE_OR_SKIP(ctx, first_backend(), 1920, 1080);
  qs::Frame f;
  const int cols = 160, rows = 150;
  const double d = 0.0045;
  std::uint32_t seed = 12345;
  const auto rnd = [&] {
    seed = seed * 1664525u + 1013904223u;
    return (seed >> 8) / 16777216.0;
  };
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      f.id.push_back(static_cast<std::uint32_t>(f.id.size()));
      f.material.push_back(0);
      f.radius.push_back(0.0025 * (0.9 + 0.2 * rnd()));
      f.x.push_back(d * (i + 0.5) + (j % 2) * d / 2 * 0.5);
      f.y.push_back(d * (j + 0.5));
      f.vx.push_back(0.1 * (rnd() - 0.5)), f.vy.push_back(0.1 * (rnd() - 0.5)), f.w.push_back(0);
    }
  }
  for (int j = 0; j < rows && f.contacts.size() < 40000; ++j) {
    for (int i = 0; i < cols && f.contacts.size() < 40000; ++i) {
      const auto k = static_cast<std::uint32_t>(j * cols + i);
      if (i + 1 < cols) f.contacts.push_back({k, k + 1, false, 2 * rnd(), 0, 1e-6});
      if (j + 1 < rows && f.contacts.size() < 40000) f.contacts.push_back({k, k + cols, false, 2 * rnd(), 0, 1e-6});
    }
  }
  ASSERT_EQ(f.x.size(), 24000u);
  ASSERT_EQ(f.contacts.size(), 40000u);
  qs::RenderOptions o;
  o.width = 1920, o.height = 1080;
  qs::FrameRenderer r(*ctx, o, 0.72, 0.72);
  r.render(f);  // warm-up (shader compilation on first use)
  std::vector<double> ms;
  for (int k = 0; k < 3; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const qs::Image img = r.render(f);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ASSERT_EQ(img.width, 1920);
  }
  std::sort(ms.begin(), ms.end());
  std::cout << "  24,000 discs + 40,000 chains at 1920x1080 (" << ctx->backend() << "): median " << ms[1]
            << " ms per frame (of " << ms[0] << ", " << ms[1] << ", " << ms[2] << ")\n";
}

}  // namespace
