// The renderers' GL-free scene stages (render/frame_scene.h, render/plot.h plot_draw_list): given a
// small Frame (or plot panels), the draw list holds the expected discs, segments, colour bar and
// labels, with no GL context anywhere in this file.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "render/colormap.h"
#include "render/draw_list.h"
#include "render/font.h"
#include "render/frame_scene.h"
#include "render/plot.h"
#include "render/render_options.h"
#include "sim/core.h"

namespace {

using qs::DrawBatch;
using qs::DrawList;
using qs::Rgb;

constexpr double kBoxW = 0.05, kBoxH = 0.03;

// Three bed discs (radius 2 mm) at speeds 0, 0.05 and 0.1 m/s, an intruder (4 mm) above the middle
// one, and contacts: bed-bed (1 N), intruder-bed (3 N), the first disc on the floor (2 N).
qs::Frame three_discs() {
  qs::Frame f;
  f.time = 0.25;
  const auto add = [&](double x, double y, double r, std::uint8_t m, double vx) {
    f.id.push_back(static_cast<std::uint32_t>(f.id.size()));
    f.material.push_back(m), f.radius.push_back(r), f.x.push_back(x), f.y.push_back(y);
    f.vx.push_back(vx), f.vy.push_back(0), f.w.push_back(0);
  };
  add(0.010, 0.002, 0.002, 0, 0.0);
  add(0.014, 0.002, 0.002, 0, 0.05);
  add(0.018, 0.002, 0.002, 0, 0.1);
  add(0.014, 0.008, 0.004, 1, 0.0);
  f.contacts.push_back({0, 1, false, 1.0, 0, 1e-6});
  f.contacts.push_back({3, 1, false, 3.0, 0, 1e-6});
  f.contacts.push_back({0, 0, true, 2.0, 0, 1e-6});  // floor
  return f;
}

qs::RenderOptions options(bool overlays) {
  qs::RenderOptions o;
  o.width = 400, o.height = 300;
  o.overlays = overlays;
  return o;
}

bool has_text(const DrawBatch& b, const std::string& s) {
  return std::any_of(b.texts.begin(), b.texts.end(), [&](const qs::Text& t) { return t.text == s; });
}

TEST(FrameScene, DiscsAreTheParticlesInPixelsColouredByTheField) {
  qs::FrameScene scene(options(false), kBoxW, kBoxH);
  const qs::Frame f = three_discs();
  const DrawList dl = scene.build(f);
  EXPECT_EQ(dl.width, 400);
  EXPECT_EQ(dl.height, 300);
  EXPECT_EQ(dl.background, qs::kBackground);
  ASSERT_EQ(dl.batches.size(), 3u);
  const DrawBatch* s = dl.batch("scene");
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->clip.has_value());
  EXPECT_EQ(*s->clip, scene.scene_area());
  ASSERT_EQ(s->discs.size(), 5u);
  // speed range 0 .. 0.1 from the bed discs: colours map(0), map(0.5), map(1); then the
  // intruder's white halo (2 px wider) and the intruder itself, last
  const qs::Colormap v = qs::Colormap::load("viridis");
  const double t[3] = {0.0, 0.5, 1.0};
  for (std::size_t k = 0; k < 5; ++k) {
    const qs::Disc& d = s->discs[k];
    const std::size_t i = std::min<std::size_t>(k, 3);
    const auto p = scene.to_pixel(f.x[i], f.y[i]);
    EXPECT_DOUBLE_EQ(d.cx, p[0]) << k;
    EXPECT_DOUBLE_EQ(d.cy, p[1]) << k;
    EXPECT_DOUBLE_EQ(d.r, f.radius[i] * scene.scale() + (k == 3 ? 2.0 : 0.0)) << k;
    if (k < 3) {
      EXPECT_EQ(d.fill, qs::rgba(v.map(t[k]))) << k;
      EXPECT_EQ(d.rim, 0.0);
    } else if (k == 3) {
      EXPECT_EQ(d.fill, qs::rgba(qs::kIntruderHalo));
    } else {
      EXPECT_EQ(d.fill, qs::rgba(qs::kIntruderFill));
      EXPECT_EQ(d.rim_color, qs::rgba(qs::kIntruderRim));
      EXPECT_EQ(d.rim, 2.0);
    }
  }
  // the intruder's colours are in neither the colour map nor the chain ramp (distance > 60 levels)
  const auto far = [](const Rgb& a, const Rgb& b) {
    return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) > 60;
  };
  for (int k = 0; k <= 100; ++k) {
    EXPECT_TRUE(far(qs::kIntruderFill, v.map(k / 100.0))) << k;
    EXPECT_TRUE(far(qs::kIntruderFill, qs::chain_color(3.0 * k / 100.0))) << k;
  }
  EXPECT_EQ(scene.last_range(), (std::array<double, 2>{0.0, 0.1}));
  // the bed camera: the box fits the scene area, centred, at one scale in x and y
  const auto a = scene.scene_area();
  const auto left = scene.to_pixel(0, 0), right = scene.to_pixel(kBoxW, kBoxH);
  EXPECT_GE(left[0], a[0]);
  EXPECT_LE(right[0], a[2]);
  EXPECT_GE(right[1], a[1]);
  EXPECT_LE(left[1], a[3]);
  EXPECT_NEAR((left[0] - a[0]) - (a[2] - right[0]), 0.0, 1e-9);
  // no overlays: no texts, no bar, no font
  const DrawBatch* o = dl.batch("overlays");
  ASSERT_NE(o, nullptr);
  EXPECT_TRUE(o->texts.empty());
  EXPECT_TRUE(o->bars.empty());
  EXPECT_EQ(dl.font, nullptr);
}

TEST(FrameScene, ChainsJoinTheCentresOrTheWallWithWidthAndColourOfTheirRatio) {
  qs::FrameScene scene(options(false), kBoxW, kBoxH);
  const qs::Frame f = three_discs();
  const DrawList dl = scene.build(f);
  const std::vector<qs::Segment>& ch = dl.batch("scene")->segments;
  ASSERT_EQ(ch.size(), 3u);
  const double mean = (1.0 + 3.0) / 2;  // <Fn> over the particle-particle contacts
  const double r_px = 0.002 * scene.scale();
  const struct {
    std::size_t i;
    double x1, y1, fn;
  } want[3] = {{0, 0.014, 0.002, 1.0}, {3, 0.014, 0.002, 3.0}, {0, 0.010, 0.0, 2.0}};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto p0 = scene.to_pixel(f.x[want[k].i], f.y[want[k].i]);
    const auto p1 = scene.to_pixel(want[k].x1, want[k].y1);
    EXPECT_DOUBLE_EQ(ch[k].x0, p0[0]) << k;
    EXPECT_DOUBLE_EQ(ch[k].y0, p0[1]) << k;
    EXPECT_DOUBLE_EQ(ch[k].x1, p1[0]) << k;
    EXPECT_DOUBLE_EQ(ch[k].y1, p1[1]) << k;
    const double ratio = want[k].fn / mean;
    EXPECT_NEAR(ch[k].hw, std::clamp(ratio, 0.2, 3.0) * 0.35 * r_px / 2, 1e-12) << k;
    EXPECT_EQ(ch[k].color, qs::rgba(qs::chain_color(ratio))) << k;
  }
  // walls: floor, left, right, outside the box
  const std::vector<qs::Segment>& w = dl.batch("walls")->segments;
  ASSERT_EQ(w.size(), 3u);
  for (const qs::Segment& s : w) EXPECT_EQ(s.color, qs::rgba(qs::kWallColor));
  EXPECT_GT(w[0].y0, scene.to_pixel(0, 0)[1]);  // the floor below y = 0
  EXPECT_LT(w[1].x0, scene.to_pixel(0, 0)[0]);  // the left wall left of x = 0
  EXPECT_GT(w[2].x0, scene.to_pixel(kBoxW, 0)[0]);
  // a threshold above 1.5 <Fn> keeps only the 3 N chain (ratio 1.5 exactly is kept: >=)
  qs::RenderOptions o = options(false);
  o.chain_threshold = 1.5;
  qs::FrameScene strict(o, kBoxW, kBoxH);
  EXPECT_EQ(strict.build(f).batch("scene")->segments.size(), 1u);
  o.force_chains = false;
  qs::FrameScene none(o, kBoxW, kBoxH);
  EXPECT_TRUE(none.build(f).batch("scene")->segments.empty());
}

TEST(FrameScene, OverlaysHoldTheLabelsTheColourBarAndTheLegend) {
  qs::RenderOptions o = options(true);
  o.range_min = 0, o.range_max = 0.2;
  qs::FrameScene scene(o, kBoxW, kBoxH);
  const DrawList dl = scene.build(three_discs());
  ASSERT_NE(dl.font, nullptr);
  const DrawBatch& ov = *dl.batch("overlays");
  EXPECT_FALSE(ov.clip.has_value());
  EXPECT_TRUE(has_text(ov, "t = 0.2500 s"));
  EXPECT_TRUE(has_text(ov, "speed (m/s)"));
  EXPECT_TRUE(has_text(ov, "0.2"));  // the bar's top label
  EXPECT_TRUE(has_text(ov, "0"));    // and its bottom one
  EXPECT_TRUE(has_text(ov, "1 cm")) << "the scale bar: 1, 2 or 5 x 10^k m near 1/5 of the 5 cm view";
  // the chain legend: full or compact, with the frame's mean <Fn> = 2 N
  const bool full = has_text(ov, "|Fn|/<Fn>") && has_text(ov, "(<Fn> = 2 N)");
  const bool compact = has_text(ov, "x <Fn> (2 N)");
  EXPECT_TRUE(full || compact);
  EXPECT_EQ(scene.last_chain_legend().compact, compact);
  for (const char* l : {"0.5", "1", "2", "3"}) EXPECT_TRUE(has_text(ov, l)) << l;
  // the colour bar, right of the scene area, from the map's top (1) to its bottom (0)
  ASSERT_EQ(ov.bars.size(), 1u);
  const qs::ColorBar& bar = ov.bars[0];
  EXPECT_GE(bar.x0, scene.scene_area()[2]);
  EXPECT_EQ(bar.lo, 0.0);
  EXPECT_EQ(bar.hi, 0.2);
  ASSERT_EQ(bar.rows.size(), static_cast<std::size_t>(bar.y1 - bar.y0));
  const qs::Colormap v = qs::Colormap::load("viridis");
  const double n = static_cast<double>(bar.rows.size());
  EXPECT_EQ(bar.rows.front(), v.map((n - 0.5) / n));
  EXPECT_EQ(bar.rows.back(), v.map(0.5 / n));
  // every text inside the image
  for (const qs::Text& t : ov.texts) {
    EXPECT_GE(t.x, 0) << t.text;
    EXPECT_LE(t.x + dl.font->text_width(t.text), dl.width) << t.text;
    EXPECT_GT(t.baseline, 0) << t.text;
    EXPECT_LE(t.baseline, dl.height) << t.text;
  }
}

TEST(FrameScene, FollowCameraCentresTheIntruderAndCullsWhatIsOutOfView) {
  qs::RenderOptions o = options(false);
  o.camera = "follow", o.zoom = 2;  // the view spans 25 mm
  qs::FrameScene scene(o, kBoxW, kBoxH);
  qs::Frame f = three_discs();
  f.x[0] = 0.040;  // far right of the intruder, out of the 5 mm view
  const DrawList dl = scene.build(f);
  const auto a = scene.scene_area();
  const auto c = scene.to_pixel(f.x[3], f.y[3]);
  EXPECT_DOUBLE_EQ(c[0], a[0] + (a[2] - a[0]) / 2.0);
  EXPECT_DOUBLE_EQ(c[1], a[1] + (a[3] - a[1]) / 2.0);
  const auto& discs = dl.batch("scene")->discs;
  for (const qs::Disc& d : discs) EXPECT_NE(d.cx, scene.to_pixel(0.040, 0.002)[0]);
  EXPECT_EQ(discs.size(), 4u) << "two bed discs in view, the intruder's halo and the intruder";
}

TEST(FrameScene, LayerColouringHasACategoricalLegendAndContactsAFixedRange) {
  qs::RenderOptions o = options(true);
  o.color_by = "layer";
  qs::FrameScene scene(o, kBoxW, kBoxH);
  scene.set_origin_heights({0.002, 0.002, 0.002, 0.008});  // one layer: still the two categories
  const DrawList dl = scene.build(three_discs());
  const DrawBatch& ov = *dl.batch("overlays");
  EXPECT_TRUE(ov.bars.empty()) << "no continuous bar for two categories";
  EXPECT_TRUE(has_text(ov, "origin layer"));
  EXPECT_TRUE(has_text(ov, "odd"));
  EXPECT_TRUE(has_text(ov, "even"));
  EXPECT_EQ(scene.last_range(), (std::array<double, 2>{0.0, 1.0}));
  const qs::Colormap v = qs::Colormap::load("viridis");
  int swatches = 0;
  for (const qs::Segment& sg : ov.segments)
    swatches += sg.color == qs::rgba(v.map(0)) || sg.color == qs::rgba(v.map(1));
  EXPECT_EQ(swatches, 2);
  // contacts: 0 .. 6 in every frame unless given
  o.color_by = "contacts";
  qs::FrameScene cs(o, kBoxW, kBoxH);
  cs.build(three_discs());
  EXPECT_EQ(cs.last_range(), (std::array<double, 2>{0.0, qs::kContactsRangeMax}));
  o.range_min = 1, o.range_max = 3;
  qs::FrameScene given(o, kBoxW, kBoxH);
  given.build(three_discs());
  EXPECT_EQ(given.last_range(), (std::array<double, 2>{1.0, 3.0}));
  // a given range is honoured by speed, vy and contacts; with layer (categories) it is refused
  o.color_by = "layer";
  EXPECT_THROW(qs::FrameScene(o, kBoxW, kBoxH), qs::ParameterError);
  o.color_by = "vy";
  qs::FrameScene vy(o, kBoxW, kBoxH);
  vy.build(three_discs());
  EXPECT_EQ(vy.last_range(), (std::array<double, 2>{1.0, 3.0}));
}

TEST(FrameScene, FollowViewShowsTheDepthAndTheCaption) {
  qs::RenderOptions o = options(true);
  o.width = 640, o.height = 360;
  o.camera = "follow", o.caption = "quick, psi = 10, zeta = 2";
  qs::FrameScene scene(o, kBoxW, kBoxH);
  qs::Frame f = three_discs();
  f.intruder.depth = 0.0123;
  const DrawList dl = scene.build(f);
  const DrawBatch& ov = *dl.batch("overlays");
  EXPECT_TRUE(has_text(ov, "t = 0.2500 s, depth 12.3 mm"));
  EXPECT_TRUE(has_text(ov, "quick, psi = 10, zeta = 2"));
  o.camera = "bed";
  qs::FrameScene bed(o, kBoxW, kBoxH);
  EXPECT_TRUE(has_text(*bed.build(f).batch("overlays"), "t = 0.2500 s"));
}

TEST(FrameScene, LithostaticScaleShowsTheExcessOverTheStaticLoad) {
  // a column of 8 bed discs (d_p = 4 mm, rho_p = 2500 kg/m^3) in the 5 cm box: the surface is the
  // top disc's top, 32 mm; the bed's mass per unit area sigma_b = 8 rho_p (4/3) pi r^3 / (W 32 mm).
  // Each contact carries F_lith(z) = sigma_b g max(z, d_p) d_p at its midpoint's depth z, except
  // contact 5, which carries three times that.
  qs::Frame f;
  const double r = 0.002, dp = 2 * r, rho = 2500;
  for (int i = 0; i < 8; ++i) {
    f.id.push_back(static_cast<std::uint32_t>(i));
    f.material.push_back(0), f.radius.push_back(r), f.x.push_back(0.025), f.y.push_back(r + 2 * r * i);
    f.vx.push_back(0), f.vy.push_back(0), f.w.push_back(0);
  }
  const double surface = 2 * r * 8;
  const double sigma_b = 8 * rho * 4.0 / 3.0 * std::numbers::pi * r * r * r / (kBoxW * surface);
  const auto f_lith = [&](double y) { return sigma_b * 9.81 * std::max(surface - y, dp) * dp; };
  for (std::uint32_t i = 0; i + 1 < 8; ++i) {
    const double y = (f.y[i] + f.y[i + 1]) / 2;
    f.contacts.push_back({i, i + 1, false, (i == 5 ? 3.0 : 1.0) * f_lith(y), 0, 1e-6});
  }
  qs::RenderOptions o = options(false);
  o.chain_scale = "lithostatic", o.chain_threshold = 1.5, o.bed_density = rho;
  qs::FrameScene scene(o, kBoxW, kBoxH);
  const DrawList dl = scene.build(f);
  const auto& ch = dl.batch("scene")->segments;
  ASSERT_EQ(ch.size(), 1u) << "only the overloaded contact is at least 1.5 F_lith(z)";
  EXPECT_DOUBLE_EQ(ch[0].y0, scene.to_pixel(0, f.y[5])[1]);
  const Rgb c3 = qs::chain_color(3.0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(ch[0].color[k], c3[k], 1) << "ratio 3: the chain colour at 3";
  // at threshold 0 every contact is drawn, the static ones at ratio 1 (width and colour of 1)
  o.chain_threshold = 0;
  qs::FrameScene all(o, kBoxW, kBoxH);
  const DrawList dla = all.build(f);
  const auto& ca = dla.batch("scene")->segments;
  ASSERT_EQ(ca.size(), 7u);
  EXPECT_NEAR(ca[0].hw, ca[6].hw, 1e-9) << "the deepest and the shallowest static contact alike";
  EXPECT_GT(ca[5].hw, 2.5 * ca[0].hw);
  // per-frame mean: the deepest static chain (about 1.9 <Fn>) is the one above 1.5 <Fn> instead
  o.chain_threshold = 1.5, o.chain_scale = "mean";
  qs::FrameScene mean(o, kBoxW, kBoxH);
  const DrawList dlm = mean.build(f);
  const auto& mc = dlm.batch("scene")->segments;
  ASSERT_FALSE(mc.empty());
  EXPECT_DOUBLE_EQ(mc[0].y0, mean.to_pixel(0, f.y[0])[1]);
  o.chain_scale = "fixed";
  EXPECT_THROW(qs::FrameScene(o, kBoxW, kBoxH), qs::ParameterError) << "fixed needs chain_force";
  o.chain_scale = "lithostatic", o.bed_density = 0;
  EXPECT_THROW(qs::FrameScene(o, kBoxW, kBoxH), qs::ParameterError) << "lithostatic needs the bed density";
  o.chain_scale = "sideways";
  EXPECT_THROW(qs::FrameScene(o, kBoxW, kBoxH), qs::ParameterError);
}

// A bed at rest with each frame's own range: a 0 .. 1 mm/s bar, every grain at the map's low end,
// not a "0 .. 0" bar with the grains mid-map.
TEST(FrameScene, AFrameAtRestIsDrawnAtTheLowEndOfASensibleRange) {
  qs::Frame f = three_discs();
  for (auto& v : f.vx) v = 0;
  qs::FrameScene scene(options(true), kBoxW, kBoxH);
  const DrawList dl = scene.build(f);
  EXPECT_EQ(scene.last_range(), (std::array<double, 2>{0.0, 1e-3}));
  const qs::Colormap v = qs::Colormap::load("viridis");
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(dl.batch("scene")->discs[k].fill, qs::rgba(v.map(0))) << k;
  EXPECT_TRUE(has_text(*dl.batch("overlays"), "0.001"));
}

// render.width = 0 (auto): the image takes the bed's aspect, so the bed fills the scene area and
// the colour bar sits right beside it; a narrow bed gives a narrow picture; follow stays 16:9.
TEST(FrameScene, AutoWidthFitsTheBedWithTheColourBarBesideIt) {
  qs::RenderOptions o;
  o.width = 0, o.height = 720;
  const double bw = 0.2, bh = 0.26;
  const qs::RenderOptions fit = qs::fitted_size(o, bw, bh);
  EXPECT_EQ(fit.height, 720);
  EXPECT_EQ(fit.width % 2, 0) << "even, for H.264";
  EXPECT_LT(fit.width, 1280);
  qs::FrameScene scene(fit, bw, bh);
  const DrawList dl = scene.build(three_discs());
  const auto a = scene.scene_area();
  const double tw = qs::wall_thickness_px(fit.width, fit.height);
  // the box (walls included) spans the scene area's height and, within 2 px, its width
  EXPECT_NEAR(bh * scene.scale() + tw, a[3] - a[1], 1.0);
  EXPECT_NEAR(bw * scene.scale() + 2 * tw, a[2] - a[0], 2.0);
  // the colour bar starts less than one text height right of the right wall
  const DrawBatch& ov = *dl.batch("overlays");
  ASSERT_EQ(ov.bars.size(), 1u);
  const double right_wall = scene.to_pixel(bw, 0)[0] + tw;
  EXPECT_GT(ov.bars[0].x0, right_wall);
  EXPECT_LT(ov.bars[0].x0 - right_wall, qs::overlay_bands(720).font_px + 2.0);
  // the quick scene's narrow bed (0.08 x 0.26 m) is a portrait picture, not a strip in 1280 px
  const qs::RenderOptions narrow = qs::fitted_size(o, 0.08, 0.26);
  EXPECT_LT(narrow.width, 720);
  EXPECT_GE(narrow.width, static_cast<int>(14 * qs::overlay_bands(720).font_px)) << "room for the top band";
  // a given width is kept; the follow camera is 16:9
  o.width = 1000;
  EXPECT_EQ(qs::fitted_size(o, 0.08, 0.26).width, 1000);
  o.width = 0, o.camera = "follow";
  EXPECT_EQ(qs::fitted_size(o, 0.08, 0.26).width, 1280);
  // an unresolved width is refused by the scene
  EXPECT_THROW(qs::FrameScene(o, bw, bh), qs::ParameterError);
}

TEST(FrameScene, RefusesAnInconsistentFrame) {
  qs::FrameScene scene(options(false), kBoxW, kBoxH);
  qs::Frame f = three_discs();
  f.radius.pop_back();
  EXPECT_THROW(scene.build(f), qs::ParameterError);
  EXPECT_THROW(qs::FrameScene(options(false), -1, kBoxH), qs::ParameterError);
}

TEST(PlotScene, DrawListHoldsSeriesClippedToTheirPanelAndTheLabels) {
  qs::Axes a;
  a.title = "Depth", a.xlabel = "t (s)", a.ylabel = "depth (mm)";
  a.series.push_back({"run A", {0, 1, 2}, {0, 1, 4}});
  a.series.push_back({"run B", {0, 1, 2}, {0, 2, 3}});
  qs::PlotOptions po;
  po.width = 800, po.height = 400;
  const DrawList dl = qs::plot_draw_list({a}, po);
  ASSERT_EQ(dl.batches.size(), 3u);
  EXPECT_EQ(dl.batches[0].name, "grid");
  EXPECT_EQ(dl.batches[1].name, "series 1");
  EXPECT_EQ(dl.batches[2].name, "axes");
  const auto lay = qs::plot_layout({a}, po);
  EXPECT_EQ(*dl.batches[1].clip, lay[0].area);
  // two polylines of two segments each, in the series' colours
  const auto& seg = dl.batches[1].segments;
  ASSERT_EQ(seg.size(), 4u);
  EXPECT_EQ(seg[0].color, qs::rgba(qs::plot_color(0)));
  EXPECT_EQ(seg[2].color, qs::rgba(qs::plot_color(1)));
  const auto p = lay[0].to_pixel(1, 1);  // the first segment ends (extended by 0.5 px) at (1, 1)
  EXPECT_NEAR(std::hypot(seg[0].x1 - p[0], seg[0].y1 - p[1]), 0.5, 1e-9);
  const DrawBatch& ax = dl.batches[2];
  for (const char* s : {"Depth", "t (s)", "depth (mm)", "run A", "run B", "0", "1", "2"})
    EXPECT_TRUE(has_text(ax, s)) << s;
}

// The y-axis label sits above the panel, clear of every tick label (the model sweep's "Z_max (m)"
// touched its top tick "1.2" when the top of the range was a tick), and of the title.
TEST(PlotScene, NoTwoTextsOverlapWhenTheTopOfTheRangeIsATick) {
  qs::Axes a;
  a.title = "Maximum penetration depth", a.xlabel = "psi", a.ylabel = "Z_max (m)";
  a.series.push_back({"Eq. 8", {1, 100, 350}, {0, 0.5, 1.2}});
  a.xmin = 1, a.xmax = 350, a.ymin = 0, a.ymax = 1.2;
  for (const auto& [w, h] : {std::pair{1600, 700}, std::pair{800, 400}, std::pair{1280, 720}}) {
    qs::PlotOptions po;
    po.width = w, po.height = h;
    const DrawList dl = qs::plot_draw_list({a, a}, po);
    const auto& t = dl.batches.back().texts;
    const auto box = [&](const qs::Text& x) {
      return std::array<double, 4>{x.x, x.baseline - dl.font->ascent(), x.x + dl.font->text_width(x.text),
                                   x.baseline + std::abs(dl.font->descent())};  // stb: descent < 0
    };
    ASSERT_TRUE(has_text(dl.batches.back(), "1.2")) << "the top of the range is a tick";
    for (std::size_t i = 0; i < t.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) {
        const auto bi = box(t[i]), bj = box(t[j]);
        const bool overlap = bi[0] < bj[2] && bj[0] < bi[2] && bi[1] < bj[3] && bj[1] < bi[3];
        EXPECT_FALSE(overlap) << w << "x" << h << ": '" << t[i].text << "' overlaps '" << t[j].text << "'";
      }
  }
}

}  // namespace
