// `quicksand figures`: the panels built from plain case records (no GL), the located regime
// boundaries, and a golden image of the regime map. The command end to end on a tiny sweep is in
// test_sweep.cpp.
//
// Regenerate the golden on purpose (refused under CI): QS_UPDATE_GOLDEN=1 build/bin/qs_tests
// --gtest_filter='FiguresGolden*', then look at tests/golden/regime_map_small.png and commit it
// with a note of what changed and why (tests/README.md). Compared by tests/golden.h.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>

#include "app/figures_cmd.h"
#include "render/gl_build.h"
#include "sim/core.h"
#if QS_WITH_GL
#include "render/gl_context.h"
#include "render/imgdiff.h"
#include "render/png.h"
#include "tests/golden.h"
#endif

namespace qs {
namespace {

// Two zetas x four psi x two seeds; regimes chosen so that zeta = 2 arrests everywhere and
// zeta = 3.5 has all three regimes.
std::vector<FigureCase> synthetic_cases() {
  std::vector<FigureCase> out;
  const double d_p = 0.005;
  for (double zeta : {2.0, 3.5})
    for (double psi : {5.0, 20.0, 60.0, 150.0})
      for (int seed : {1, 2}) {
        FigureCase c;
        c.name = "zeta=" + format_number(zeta) + "_psi=" + format_number(psi) + "_seed=" + std::to_string(seed);
        c.zeta = zeta, c.psi = psi;
        c.p.d_i = zeta * d_p;
        c.p.rho_i = 4900, c.p.rho_p = 4900 / psi;
        c.p.D = 0.24, c.p.eps = 0.2, c.p.mu_w = 0.5, c.p.K = 0.5;
        c.H = 0.24;
        if (zeta == 2.0 || psi <= 20) {
          c.regime = "arrested";
          c.z_max = c.p.d_i * (0.2 * psi + (seed == 1 ? 0.1 : -0.1));  // two seeds, 0.2 d_i apart
        } else {
          c.regime = psi == 60 ? "terminal-velocity" : "accelerating";
          c.z_max = c.H;
        }
        for (int i = 0; i <= 20; ++i) {  // a smooth descent to z_max
          KinematicsSample k;
          k.step = i, k.time = 0.01 * i, k.depth = c.z_max * (1 - std::cos(M_PI * i / 20)) / 2, k.velocity = 0.1;
          c.samples.push_back(k);
        }
        out.push_back(std::move(c));
      }
  return out;
}

TEST(Figures, BoundariesAreBracketedBetweenNeighbouringRegimes) {
  const auto b = regime_boundaries(synthetic_cases());
  ASSERT_EQ(b.size(), 2u);  // zeta = 2: none; zeta = 3.5: arrested | terminal, terminal | accelerating
  EXPECT_EQ(b[0].zeta, 3.5);
  EXPECT_EQ(b[0].psi_lo, 20);
  EXPECT_EQ(b[0].psi_hi, 60);
  EXPECT_EQ(b[0].below, "arrested");
  EXPECT_EQ(b[0].above, "terminal-velocity");
  EXPECT_EQ(b[1].psi_lo, 60);
  EXPECT_EQ(b[1].psi_hi, 150);
  EXPECT_EQ(b[1].above, "accelerating");
}

TEST(Figures, ZmaxPanelHoldsSeedMeansAndSpread) {
  SweepFits fits;  // no model curves: only the data series
  const Axes a = zmax_panel(synthetic_cases(), fits);
  EXPECT_TRUE(a.x_log10);
  const Series* dem2 = nullptr;
  int bars = 0;
  for (const auto& s : a.series) {
    if (s.label == "DEM, zeta = 2") dem2 = &s;
    if (s.label.empty()) ++bars;
  }
  ASSERT_NE(dem2, nullptr);
  ASSERT_EQ(dem2->x.size(), 4u);
  // the mean of the two seeds is 0.2 psi (d_i units); x is log10 psi
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(dem2->y[i], 0.2 * std::pow(10.0, dem2->x[i]), 1e-12);
  // one bar per arrested (zeta, psi): 4 at zeta = 2, 2 at zeta = 3.5; each spans mean -+ sd with
  // sd = sqrt(2) * 0.1 (two values 0.2 apart)
  EXPECT_EQ(bars, 6);
  for (const auto& s : a.series)
    if (s.label.empty()) {
      EXPECT_NEAR(s.y[1] - s.y[0], 2 * std::sqrt(2.0) * 0.1, 1e-12);
    }
}

TEST(Figures, Fig2HasOneSeriesPerPsiInOrder) {
  const auto panels = fig2_panels(synthetic_cases(), 3.5);
  ASSERT_EQ(panels.size(), 2u);
  ASSERT_EQ(panels[0].series.size(), 4u);
  EXPECT_EQ(panels[0].series[0].label, "psi = 5");
  EXPECT_EQ(panels[0].series[3].label, "psi = 150");
  EXPECT_TRUE(panels[0].y_down);
  EXPECT_NEAR(panels[0].series[3].y.back(), 1e3 * 0.24, 1e-9);  // depth in mm
}

TEST(Figures, FitRecoversTheModelsOwnZmax) {
  // cases whose Z_max is Eq. 8's with C_D = 2 are fitted back to C_D = 2
  auto cases = synthetic_cases();
  for (auto& c : cases) {
    if (c.regime != "arrested") continue;
    model::Params p = c.p;
    p.C_D = 2.0;
    const auto a = model::z_max_eq8(p);
    ASSERT_TRUE(a.arrests);
    c.z_max = a.z_max;
  }
  const SweepFits f = fit_sweep(cases);
  ASSERT_TRUE(f.have_shared);
  EXPECT_NEAR(f.C_D_shared, 2.0, 2e-6);
  EXPECT_NEAR(f.C_D_zeta.at(2.0), 2.0, 2e-6);
  EXPECT_NEAR(f.C_D_zeta.at(3.5), 2.0, 2e-6);
}

#if QS_WITH_GL
TEST(FiguresGolden, RegimeMapMatchesGoldenExactly) {
  const std::string golden = std::string(QS_SOURCE_DIR) + "/tests/golden/regime_map_small.png";
  const auto backends = available_gl_backends();
  if (backends.empty()) GTEST_SKIP() << "no GL backend";
  SweepFits fits;
  fits.have_shared = true, fits.C_D_shared = 2.0;
  const Axes panel = regime_map_panel(synthetic_cases(), fits);
  PlotOptions o;
  o.width = 640, o.height = 320;
  if (test::golden_update_requested()) {
    auto ctx = make_gl_context(backends.front(), o.width, o.height);
    write_png(golden, plot_panels(*ctx, {panel}, o), 9);
    std::cout << "  QS_UPDATE_GOLDEN=1: wrote " << golden << "\n";
    return;
  }
  for (const std::string& b : backends) {
    SCOPED_TRACE("backend " + b);
    auto ctx = make_gl_context(b, o.width, o.height);
    test::golden_check(plot_panels(*ctx, {panel}, o), golden, "regime_map_small_" + b);
  }
}
#endif

}  // namespace
}  // namespace qs
