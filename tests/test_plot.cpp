// Kinematics plots (render/plot.h) and the `plot` command (app/plot_cmd.h): tick choice, geometry
// of a straight line in the plot area (and its flip with y_down), the frame, the legend, refused
// input, a golden image shared by every GL backend, and the command end to end on small files.
//
// Regenerate the golden on purpose: QS_UPDATE_GOLDEN=1 build/bin/qs_tests --gtest_filter='Plot*Golden*'
// writes tests/golden/plot_small.png from the first available backend (and says so).

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "app/h5md.h"
#include "app/plot_cmd.h"
#include "render/gl_context.h"
#include "render/imgdiff.h"
#include "render/plot.h"
#include "render/png.h"
#include "sim/core.h"
#include "tests/gl_test_helpers.h"
#include "tests/golden.h"

namespace {

using qs::test::first_backend;
using qs::test::px;
using qs::test::str;

namespace fs = std::filesystem;
using qs::Rgb;

// Whether some pixel within +-1 px of (x, y) is exactly c.
bool near_has(const qs::Image& img, double x, double y, const Rgb& c) {
  const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (i + dx >= 0 && i + dx < img.width && j + dy >= 0 && j + dy < img.height && px(img, i + dx, j + dy) == c)
        return true;
    }
  }
  return false;
}

void expect_ticks(const std::vector<double>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < got.size(); ++k) EXPECT_NEAR(got[k], want[k], 1e-12) << "tick " << k;
}

qs::Axes diagonal(bool y_down) {
  qs::Axes a;
  a.title = "diagonal";
  a.xlabel = "x";
  a.ylabel = "y";
  a.y_down = y_down;
  a.series.push_back({"y = x", {0.0, 1.0}, {0.0, 1.0}});
  return a;
}

// Two synthetic runs: v = A t exp(-t / tau) (m/s), depth its integral (mm), t in [0, 0.2] s.
std::vector<qs::Axes> golden_panels() {
  qs::Axes depth, vel;
  depth.title = "Depth", depth.xlabel = "t (s)", depth.ylabel = "depth (mm)", depth.y_down = true;
  vel.title = "Velocity", vel.xlabel = "t (s)", vel.ylabel = "velocity (m/s)";
  const double amp[2] = {8.0, 5.0}, tau[2] = {0.04, 0.06};
  const char* labels[2] = {"quick, psi = 10", "quick, psi = 100"};
  for (int r = 0; r < 2; ++r) {
    qs::Series d{labels[r], {}, {}}, v{labels[r], {}, {}};
    double z = 0, t_prev = 0, v_prev = 0;
    for (int k = 0; k <= 200; ++k) {
      const double t = 0.001 * k, vv = amp[r] * t * std::exp(-t / tau[r]);
      z += 0.5 * (vv + v_prev) * (t - t_prev);
      t_prev = t, v_prev = vv;
      d.x.push_back(t), d.y.push_back(z * 1000.0);
      v.x.push_back(t), v.y.push_back(vv);
    }
    depth.series.push_back(d);
    vel.series.push_back(v);
  }
  return {depth, vel};
}

TEST(PlotTicks, NiceSteps) {
  expect_ticks(qs::nice_ticks(0, 1), {0, 0.2, 0.4, 0.6, 0.8, 1.0});
  const auto t = qs::nice_ticks(0, 0.37);
  ASSERT_GE(t.size(), 2u);
  const double step = t[1] - t[0];
  EXPECT_TRUE(std::abs(step - 0.05) < 1e-12 || std::abs(step - 0.1) < 1e-12) << step;
  EXPECT_LE(t.front(), 0.0);
  EXPECT_GE(t.back(), 0.37);
  expect_ticks(qs::nice_ticks(-3, 17), {-5, 0, 5, 10, 15, 20});
  expect_ticks(qs::nice_ticks(17, -3), {-5, 0, 5, 10, 15, 20});  // swapped
  // degenerate ranges: widened, still 1-2-5 steps covering the value
  for (double v : {0.0, 5.0, -0.003}) {
    const auto d = qs::nice_ticks(v, v);
    ASSERT_GE(d.size(), 2u) << v;
    EXPECT_LT(d.front(), v);
    EXPECT_GT(d.back(), v);
  }
  // exact decimals, no -0
  const auto n = qs::nice_ticks(-0.3, 0.3);
  for (double v : n) EXPECT_FALSE(v == 0 && std::signbit(v));
  EXPECT_EQ(qs::format_tick(0.05, 0.05), "0.05");
  EXPECT_EQ(qs::format_tick(100, 20), "100");
  EXPECT_EQ(qs::format_tick(0.6000000000000001, 0.2), "0.6");
  EXPECT_EQ(qs::format_tick(-5, 5), "-5");
  EXPECT_THROW(qs::nice_ticks(0, std::numeric_limits<double>::infinity()), qs::ParameterError);
  EXPECT_THROW(qs::nice_ticks(0, 1, 0), qs::ParameterError);
}

TEST(PlotGeometry, DiagonalLineFrameAndFlip) {
  qs::PlotOptions o;
  o.width = 400, o.height = 300;
  QS_MAKE_OR_SKIP(ctx, first_backend(), o.width, o.height);
  const Rgb line = qs::plot_color(0);
  for (bool down : {false, true}) {
    SCOPED_TRACE(down ? "y_down" : "y up");
    const std::vector<qs::Axes> panels{diagonal(down)};
    const auto lay = qs::plot_layout(panels, o);
    ASSERT_EQ(lay.size(), 1u);
    const auto& A = lay[0].area;
    const qs::Image img = qs::plot_panels(*ctx, panels, o);
    ASSERT_EQ(img.width, o.width);
    ASSERT_EQ(img.height, o.height);
    // the line is along the diagonal of the plot area (5 % margins on both axes)
    for (double t = 0.1; t < 0.95; t += 0.1) {
      const auto p = lay[0].to_pixel(t, t);
      EXPECT_TRUE(near_has(img, p[0], p[1], line)) << "t = " << t << " at " << p[0] << ", " << p[1];
      const auto q = lay[0].to_pixel(t, 1 - t + (t < 0.5 ? 0.3 : -0.3));  // well off the line
      EXPECT_NE(px(img, static_cast<int>(q[0]), static_cast<int>(q[1])), line);
    }
    // the frame, 1 px just outside the area
    const int mx = (A[0] + A[2]) / 2, my = (A[1] + A[3]) / 2;
    EXPECT_EQ(px(img, A[0] - 1, my), qs::kPlotFrame) << str(px(img, A[0] - 1, my));
    EXPECT_EQ(px(img, A[2], my), qs::kPlotFrame);
    EXPECT_EQ(px(img, mx, A[1] - 1), qs::kPlotFrame);
    EXPECT_EQ(px(img, mx, A[3]), qs::kPlotFrame);
    // near the left corners: the line is at the bottom-left without y_down, top-left with it
    const double w = A[2] - A[0], h = A[3] - A[1];
    const double cx = A[0] + 0.1 * w, top = A[1] + 0.1 * h, bottom = A[3] - 0.1 * h;
    EXPECT_EQ(near_has(img, cx, top, line), down);
    EXPECT_EQ(near_has(img, cx, bottom, line), !down);
    // one series: no legend
    EXPECT_TRUE(lay[0].swatches.empty());
  }
}

TEST(PlotLegend, TwoSeriesGetALegend) {
  qs::PlotOptions o;
  o.width = 400, o.height = 300;
  QS_MAKE_OR_SKIP(ctx, first_backend(), o.width, o.height);
  qs::Axes a = diagonal(false);
  a.series.push_back({"y = x / 2", {0.0, 1.0}, {0.0, 0.5}});
  const std::vector<qs::Axes> panels{a};
  const auto lay = qs::plot_layout(panels, o);
  ASSERT_EQ(lay[0].swatches.size(), 2u);
  const qs::Image img = qs::plot_panels(*ctx, panels, o);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& s = lay[0].swatches[k];
    const Rgb c = px(img, (s[0] + s[2]) / 2, (s[1] + s[3]) / 2);
    EXPECT_EQ(c, qs::plot_color(k)) << "swatch " << k << ": " << str(c);
  }
  EXPECT_NE(qs::plot_color(0), qs::plot_color(1));
  // the legend sits inside the plot area, framed, and avoids the data (top left is empty here)
  const auto& L = lay[0].legend;
  const auto& A = lay[0].area;
  EXPECT_GE(L[0], A[0]);
  EXPECT_LE(L[2], A[2]);
  EXPECT_GE(L[1], A[1]);
  EXPECT_LE(L[3], A[3]);
  EXPECT_EQ(px(img, L[0], (L[1] + L[3]) / 2), qs::kPlotFrame);
  EXPECT_LT(L[0], (A[0] + A[2]) / 2);
  EXPECT_LT(L[1], (A[1] + A[3]) / 2);
  // the second series is drawn too
  const auto p = lay[0].to_pixel(0.5, 0.25);
  EXPECT_TRUE(near_has(img, p[0], p[1], qs::plot_color(1)));
}

TEST(PlotMarkers, FilledSquaresAndHollowOnesWithOutlinedSwatches) {
  qs::PlotOptions o;
  o.width = 400, o.height = 300;
  QS_MAKE_OR_SKIP(ctx, first_backend(), o.width, o.height);
  qs::Axes a;
  a.series.push_back({"filled", {0.2}, {0.2}});
  a.series.push_back({"hollow", {0.73}, {0.73}});  // off the grid lines
  a.series[0].markers = a.series[1].markers = true;
  a.series[1].hollow = true;
  a.series[0].color = a.series[1].color = 3;
  a.xmin = a.ymin = 0, a.xmax = a.ymax = 1;
  const std::vector<qs::Axes> panels{a};
  const auto lay = qs::plot_layout(panels, o);
  const qs::Image img = qs::plot_panels(*ctx, panels, o);
  const Rgb c = qs::plot_color(3);
  const auto f = lay[0].to_pixel(0.2, 0.2), h = lay[0].to_pixel(0.73, 0.73);
  // the filled square is the colour at its centre and 3 px out; the hollow one is background at
  // its centre and the colour on its 2 px rim, 3 px out
  EXPECT_EQ(px(img, static_cast<int>(f[0]), static_cast<int>(f[1])), c);
  EXPECT_EQ(px(img, static_cast<int>(f[0]) + 2, static_cast<int>(f[1])), c);
  EXPECT_EQ(px(img, static_cast<int>(h[0]), static_cast<int>(h[1])), qs::kPlotBackground)
      << str(px(img, static_cast<int>(h[0]), static_cast<int>(h[1])));
  EXPECT_TRUE(near_has(img, h[0] + 3, h[1], c));
  EXPECT_TRUE(near_has(img, h[0], h[1] - 3, c));
  // the legend: a filled swatch, and an outlined one
  ASSERT_EQ(lay[0].swatches.size(), 2u);
  const auto& s0 = lay[0].swatches[0];
  const auto& s1 = lay[0].swatches[1];
  EXPECT_EQ(px(img, (s0[0] + s0[2]) / 2, (s0[1] + s0[3]) / 2), c);
  EXPECT_EQ(px(img, (s1[0] + s1[2]) / 2, (s1[1] + s1[3]) / 2), qs::kPlotBackground);
  EXPECT_EQ(px(img, s1[0], (s1[1] + s1[3]) / 2), c);
}

// A marker's point label is dark text (the frame colour, antialiased) just right of its square; a point without one
// has none there. Labels that do not match the points, or on a line, are refused by series.
TEST(PlotMarkers, APointLabelIsDrawnRightOfItsSquare) {
  qs::PlotOptions o;
  o.width = 400, o.height = 300;
  qs::Axes a;
  a.series.push_back({"levers", {0.27, 0.27}, {0.27, 0.73}});  // off the grid lines
  a.series[0].markers = true;
  a.series[0].point_labels = {"0.5", ""};
  a.xmin = a.ymin = 0, a.xmax = a.ymax = 1;
  std::vector<qs::Axes> panels{a};
  auto bad = panels;
  bad[0].series[0].point_labels = {"0.5"};
  try {
    qs::plot_layout(bad, o);
    ADD_FAILURE() << "one label for two points was taken";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("series 1 ('levers'): 1 point labels for 2 points"), std::string::npos)
        << e.what();
  }
  bad[0].series[0].point_labels = {"a", "b"};
  bad[0].series[0].markers = false;
  EXPECT_THROW(qs::plot_layout(bad, o), qs::ParameterError) << "labels on a line";

  QS_MAKE_OR_SKIP(ctx, first_backend(), o.width, o.height);
  const auto lay = qs::plot_layout(panels, o);
  const qs::Image img = qs::plot_panels(*ctx, panels, o);
  const auto frame_pixels_right_of = [&](double x, double y) {
    const auto q = lay[0].to_pixel(x, y);
    int n = 0;
    for (int dy = -8; dy <= 8; ++dy)
      for (int dx = 7; dx <= 40; ++dx) {  // dark pixels: the text's (antialiased), not the light grid's
        const Rgb c = px(img, static_cast<int>(q[0]) + dx, static_cast<int>(q[1]) + dy);
        n += c[0] + c[1] + c[2] < 3 * 128;
      }
    return n;
  };
  EXPECT_GT(frame_pixels_right_of(0.27, 0.27), 5) << "the label '0.5'";
  EXPECT_EQ(frame_pixels_right_of(0.27, 0.73), 0) << "no label";
}

TEST(PlotInput, RefusedNamingPanelAndSeries) {
  qs::PlotOptions o;
  o.width = 400, o.height = 300;
  const auto message = [&](const std::vector<qs::Axes>& panels) -> std::string {
    try {
      qs::plot_layout(panels, o);
    } catch (const qs::ParameterError& e) {
      return e.what();
    }
    return "(nothing thrown)";
  };
  auto panels = golden_panels();
  panels[1].series[1].x.clear(), panels[1].series[1].y.clear();
  std::string m = message(panels);
  EXPECT_NE(m.find("plot panel 2 ('Velocity')"), std::string::npos) << m;
  EXPECT_NE(m.find("series 2 ('quick, psi = 100')"), std::string::npos) << m;
  EXPECT_NE(m.find("empty"), std::string::npos) << m;

  panels = golden_panels();
  panels[0].series[0].y[17] = std::numeric_limits<double>::quiet_NaN();
  m = message(panels);
  EXPECT_NE(m.find("plot panel 1 ('Depth')"), std::string::npos) << m;
  EXPECT_NE(m.find("series 1 ('quick, psi = 10')"), std::string::npos) << m;
  EXPECT_NE(m.find("point 17"), std::string::npos) << m;
  EXPECT_NE(m.find("not finite"), std::string::npos) << m;

  panels = golden_panels();
  panels[0].series[1].x.pop_back();
  m = message(panels);
  EXPECT_NE(m.find("series 2"), std::string::npos) << m;
  EXPECT_NE(m.find("200 values but y has 201"), std::string::npos) << m;

  panels = golden_panels();
  panels[0].xmin = 1, panels[0].xmax = 0;
  EXPECT_NE(message(panels).find("x range"), std::string::npos);
  EXPECT_NE(message({}).find("no panels"), std::string::npos);

  // plot_panels refuses the same, and a context of the wrong size
  QS_MAKE_OR_SKIP(ctx, first_backend(), o.width, o.height);
  panels = golden_panels();
  panels[0].series[0].x[3] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(qs::plot_panels(*ctx, panels, o), qs::ParameterError);
  qs::PlotOptions big = o;
  big.width = 500;
  EXPECT_THROW(qs::plot_panels(*ctx, golden_panels(), big), qs::ParameterError);
}

// Two panels (depth with y_down, velocity), two synthetic runs each, 640x280: every available
// backend must match tests/golden/plot_small.png exactly, up to the margin of tests/golden.h.
TEST(PlotGolden, SmallMatchesGoldenOnEveryBackend) {
  const std::string golden = std::string(QS_SOURCE_DIR) + "/tests/golden/plot_small.png";
  const auto backends = qs::available_gl_backends();
  if (backends.empty()) GTEST_SKIP() << "no GL backend";
  qs::PlotOptions o;
  o.width = 640, o.height = 280;
  if (qs::test::golden_update_requested()) {
    auto ctx = qs::make_gl_context(backends.front(), o.width, o.height);
    qs::write_png(golden, qs::plot_panels(*ctx, golden_panels(), o), 9);
    std::cout << "  QS_UPDATE_GOLDEN=1: wrote " << golden << " (backend " << backends.front() << ")\n";
    return;
  }
  for (const std::string& b : backends) {
    SCOPED_TRACE("backend " + b);
    auto ctx = qs::make_gl_context(b, o.width, o.height);
    const qs::Image got = qs::plot_panels(*ctx, golden_panels(), o);
    EXPECT_TRUE(qs::plot_panels(*ctx, golden_panels(), o).pixels == got.pixels) << "not deterministic";
    qs::test::golden_check(got, golden, "plot_small_" + b);
  }
}

// A small result file with these parameters and 51 samples of z = 0.25 (r + 1) t^2.
std::string small_run(const fs::path& path, const std::vector<std::pair<std::string, std::string>>& params, int r) {
  qs::RunMeta m;
  m.parameters = params;
  m.scene_text = "# test\n";
  m.code_version = "test";
  m.box_width = 0.1, m.box_height = 0.1;
  m.material_names = {"bed", "intruder"};
  m.wall_names = {"floor", "left", "right"};
  m.intruder_id = 1;
  m.n_particles = 2;
  m.dt = 1e-6;
  fs::create_directories(path.parent_path());
  auto w = qs::H5mdWriter::create(path.string(), m);
  for (int k = 0; k <= 50; ++k) {
    qs::KinematicsSample s;
    s.step = k;
    s.time = 0.002 * k;
    s.velocity = (r + 1) * 0.5 * s.time;
    s.depth = (r + 1) * 0.25 * s.time * s.time;
    w.write_sample(s);
  }
  w.close();
  return path.string();
}

// The command: two small result files -> one PNG of the requested size; an existing output is
// refused, naming it; a missing input is refused.
TEST(PlotCommand, WritesOnePngAndRefusesToOverwrite) {
  const auto backends = qs::available_gl_backends();
  if (backends.empty()) GTEST_SKIP() << "no GL backend";
  const fs::path dir = fs::path(::testing::TempDir()) / "qs_plot_cmd";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> files;
  for (int r = 0; r < 2; ++r)
    files.push_back(small_run(dir / ("run" + std::to_string(r) + ".h5"),
                              {{"name", "quick"}, {"intruder.psi", r == 0 ? "10" : "100"}}, r));
  const std::string out = (dir / "plots" / "kinematics.png").string();
  ASSERT_EQ(qs::cmd_plot(files, out, backends.front(), 480, 220), 0);
  const qs::Image img = qs::read_png(out);
  EXPECT_EQ(img.width, 480);
  EXPECT_EQ(img.height, 220);
  try {
    qs::cmd_plot(files, out, backends.front(), 480, 220);
    ADD_FAILURE() << "an existing output was overwritten";
  } catch (const qs::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find(out), std::string::npos) << e.what();
  }
  EXPECT_THROW(qs::cmd_plot({(dir / "missing.h5").string()}, (dir / "other.png").string(), backends.front(), 480, 220),
               qs::ParameterError);
  EXPECT_FALSE(fs::exists(dir / "other.png"));
  if (!HasFailure()) fs::remove_all(dir);
}

// The text of every <text> element of an SVG file, parsed by Python's xml.etree (one a line).
std::vector<std::string> svg_texts(const std::string& svg) {
  const std::string cmd =
      "python3 -c \"import sys, xml.etree.ElementTree as E; "
      "[print(t.text) for t in E.parse(sys.argv[1]).getroot().iter('{http://www.w3.org/2000/svg}text')]\" " +
      svg + " 2>&1";
  std::vector<std::string> out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char line[4096];
  while (fgets(line, sizeof line, p)) {
    std::string l = line;
    if (!l.empty() && l.back() == '\n') l.pop_back();
    out.push_back(l);
  }
  EXPECT_EQ(pclose(p), 0) << "python3 could not parse " << svg << ": " << (out.empty() ? "" : out.front());
  return out;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(PlotCommand, LabelsGoIntoAnSvgThatParses) {
  const fs::path dir = fs::path(::testing::TempDir()) / "qs_plot_svg";
  fs::remove_all(dir);
  const std::vector<std::string> files{
      small_run(dir / "a" / "run.h5", {{"name", "quick"}, {"intruder.psi", "10"}, {"bed.count", "800"}}, 0),
      small_run(dir / "b" / "run.h5", {{"name", "quick"}, {"intruder.psi", "10"}, {"bed.count", "1600"}}, 1)};
  qs::PlotCmdOptions o;
  o.files = files, o.width = 900, o.height = 400;
  o.out = (dir / "labelled.svg").string();
  o.labels = {"narrow bed", "wide bed"};
  ASSERT_EQ(qs::cmd_plot(o), 0);
  std::vector<std::string> t = svg_texts(o.out);
  for (const char* s : {"narrow bed", "wide bed", "Depth", "Velocity", "depth (mm)", "t (s)"})
    EXPECT_TRUE(contains(t, s)) << s;
  // default labels: the runs share "quick, psi = 10", so the differing key names them
  o.labels.clear();
  o.out = (dir / "default.svg").string();
  ASSERT_EQ(qs::cmd_plot(o), 0);
  t = svg_texts(o.out);
  EXPECT_TRUE(contains(t, "bed.count = 800"));
  EXPECT_TRUE(contains(t, "bed.count = 1600"));
  o.depth_unit = "di";  // these files have no resolved.intruder_diameter
  o.out = (dir / "di.svg").string();
  EXPECT_THROW(qs::cmd_plot(o), qs::ParameterError);
  EXPECT_FALSE(fs::exists(o.out));
  o.labels = {"only one"};
  EXPECT_THROW(qs::cmd_plot(o), qs::ParameterError);
}

// kinematics.png of one run (run_cmd's plot_and_movie calls cmd_plot with the one file): the panel
// titles name the run with psi and zeta, and the velocity axis says that down is positive.
TEST(PlotCommand, OneRunIsTitledWithNamePsiZetaAndVelocityIsDownward) {
  const fs::path dir = fs::path(::testing::TempDir()) / "qs_plot_one";
  fs::remove_all(dir);
  qs::PlotCmdOptions o;
  o.files = {small_run(dir / "a" / "run.h5", {{"name", "quick"}, {"intruder.psi", "10"}, {"intruder.zeta", "2"}}, 0)};
  o.width = 900, o.height = 400;
  o.out = (dir / "kinematics.svg").string();
  ASSERT_EQ(qs::cmd_plot(o), 0);
  const std::vector<std::string> t = svg_texts(o.out);
  EXPECT_TRUE(contains(t, "Depth: quick, psi = 10, zeta = 2")) << "the title names the run";
  EXPECT_TRUE(contains(t, "Velocity: quick, psi = 10, zeta = 2"));
  EXPECT_TRUE(contains(t, "velocity, downward (m/s)"));
  EXPECT_TRUE(contains(t, "depth (mm)"));
}

TEST(PlotCommand, DefaultLabelsTellRunsApart) {
  using P = std::vector<std::pair<std::string, std::string>>;
  const std::vector<std::string> files{"x/a/run.h5", "x/b/run.h5"};
  EXPECT_EQ(qs::default_run_labels({P{{"name", "q"}, {"intruder.psi", "10"}}, P{{"name", "q"}, {"intruder.psi", "20"}}},
                                   files),
            (std::vector<std::string>{"q, psi = 10", "q, psi = 20"}));
  EXPECT_EQ(qs::default_run_labels({P{{"name", "q"}, {"intruder.zeta", "2"}, {"output.dir", "a"}},
                                    P{{"name", "q"}, {"intruder.zeta", "2"}, {"output.dir", "b"}, {"bed.count", "9"}}},
                                   files),
            (std::vector<std::string>{"bed.count = ", "bed.count = 9"}));
  EXPECT_EQ(qs::default_run_labels({P{{"name", "q"}}, P{{"name", "q"}}}, files),
            (std::vector<std::string>{"a", "b"}));  // nothing differs: the folders
}

TEST(PlotCommand, DepthInIntruderDiametersAndPdfOutput) {
  const fs::path dir = fs::path(::testing::TempDir()) / "qs_plot_pdf";
  fs::remove_all(dir);
  const std::vector<std::string> files{small_run(
      dir / "a" / "run.h5", {{"name", "quick"}, {"intruder.psi", "10"}, {"resolved.intruder_diameter", "0.01"}}, 0)};
  qs::PlotCmdOptions o;
  o.files = files, o.width = 900, o.height = 400, o.depth_unit = "di";
  o.out = (dir / "p.svg").string();
  ASSERT_EQ(qs::cmd_plot(o), 0);
  const auto t = svg_texts(o.out);
  EXPECT_TRUE(contains(t, "depth / d_i"));
  // z = 0.25 t^2 up to t = 0.1 s: 2.5 mm = 0.25 d_i, so the depth ticks end at 0.25
  EXPECT_TRUE(contains(t, "0.25")) << "a depth tick at 0.25 d_i";
  o.depth_unit = "cm";
  o.out = (dir / "bad.svg").string();
  EXPECT_THROW(qs::cmd_plot(o), qs::ParameterError);
  o.depth_unit = "mm";
  o.out = (dir / "p.tiff").string();
  EXPECT_THROW(qs::cmd_plot(o), qs::ParameterError);
  o.out = (dir / "p.pdf").string();
  ASSERT_EQ(qs::cmd_plot(o), 0);
  std::ifstream in(o.out, std::ios::binary);
  const std::string pdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(pdf.rfind("%PDF-1.4", 0), 0u);
  EXPECT_NE(pdf.find("/FontFile2"), std::string::npos);
  // every object the xref names starts where it says
  const std::size_t sx = pdf.rfind("startxref\n");
  ASSERT_NE(sx, std::string::npos);
  const std::size_t xref = std::stoul(pdf.substr(sx + 10));
  ASSERT_EQ(pdf.compare(xref, 4, "xref"), 0);
  const std::size_t n = std::stoul(pdf.substr(xref + 7));
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t off = std::stoul(pdf.substr(xref + 7 + std::to_string(n).size() + 1 + 20 * k, 10));
    EXPECT_EQ(pdf.compare(off, std::to_string(k).size() + 6, std::to_string(k) + " 0 obj"), 0) << "object " << k;
  }
  EXPECT_THROW(qs::cmd_plot(o), qs::ParameterError) << "an existing file is refused";
  o.overwrite = true;
  EXPECT_EQ(qs::cmd_plot(o), 0);
}

}  // namespace

namespace {

// QS_UPDATE_GOLDEN=1 under CI must not rewrite a golden (a run could pass by regenerating its
// own reference): the request is refused with a failure naming CI.
TEST(Golden, UpdateIsRefusedWhenCiIsSet) {
  const char* old_update = std::getenv("QS_UPDATE_GOLDEN");
  const char* old_ci = std::getenv("CI");
  const std::string keep_update = old_update ? old_update : "", keep_ci = old_ci ? old_ci : "";
  setenv("QS_UPDATE_GOLDEN", "1", 1);
  setenv("CI", "true", 1);
  EXPECT_NONFATAL_FAILURE(EXPECT_FALSE(qs::test::golden_update_requested()), "refused when CI is set");
  unsetenv("CI");
  EXPECT_TRUE(qs::test::golden_update_requested()) << "allowed on a developer machine";
  unsetenv("QS_UPDATE_GOLDEN");
  EXPECT_FALSE(qs::test::golden_update_requested());
  if (old_update) setenv("QS_UPDATE_GOLDEN", keep_update.c_str(), 1);
  if (old_ci) setenv("CI", keep_ci.c_str(), 1);
}

}  // namespace
