// `quicksand figures`: the panels built from plain case records (no GL), the located regime
// boundaries, and a golden image of the regime map. The command end to end on a tiny sweep is in
// test_sweep.cpp.
//
// Regenerate the golden on purpose (refused under CI): QS_UPDATE_GOLDEN=1 build/bin/qs_tests
// --gtest_filter='FiguresGolden*', then look at tests/golden/regime_map_small.png and commit it
// with a note of what changed and why (tests/README.md). Compared by tests/golden.h.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "app/figures_cmd.h"
#include "app/fit_cmd.h"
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

TEST(Figures, CasesLeftOutAreCountedByStatusWithTheirNamesAndEachFaultIsNamed) {
  std::vector<NotDrawn> c;
  for (int k = 0; k < 12; ++k) c.push_back({"psi=" + std::to_string(k), "not started"});
  c.push_back({"psi=99", "interrupted"});
  c.push_back({"psi=7b", "psi=7b.result: no z_max or d_i (a damaged record)", true});
  const std::string s = describe_not_drawn(c, 3);
  EXPECT_EQ(s,
            "  not started (12): psi=0, psi=1, psi=2 and 9 more (sweep.csv lists them)\n"
            "  interrupted (1): psi=99\n"
            "  not drawn: psi=7b (psi=7b.result: no z_max or d_i (a damaged record))\n");
  EXPECT_EQ(describe_not_drawn({}), "");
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
  const auto panels = zmax_panels(synthetic_cases(), fits);
  ASSERT_EQ(panels.size(), 4u);  // Eq. 8 per zeta, Eq. 8 shared, the drag model, the slab area: the same data
  const Axes& a = panels[0];
  EXPECT_TRUE(a.x_log10);
  const Series* dem2 = nullptr;
  int bars = 0;
  for (const auto& s : a.series) {
    if (s.label == "zeta = 2") dem2 = &s;
    if (s.label.empty()) ++bars;  // no model curves here: every unlabelled series is a bar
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

TEST(Figures, ZmaxPanelsDrawEachZetasModelInItsColourAndPsiCAtTheSharedFit) {
  SweepFits fits;
  fits.have_shared = true, fits.C_D_shared = 2.0, fits.C_D_zeta = {{2.0, 2.0}, {3.5, 3.0}};
  const auto panels = zmax_panels(synthetic_cases(), fits);
  // panel 1: a curve per zeta in the colour of that zeta's markers, the fitted C_D in the legend
  int curves = 0;
  for (const auto& s : panels[0].series) {
    if (s.label == "zeta = 3.5: C_D = 3") {
      EXPECT_EQ(s.color, 1);
    }
    if (s.label.empty() && s.x.size() > 2) {
      ++curves;
      EXPECT_TRUE(s.color == 0 || s.color == 1);
    }
  }
  EXPECT_EQ(curves, 2);
  // panel 2: psi_c = C_D delta_b eta / xi_b at each zeta, as a vertical line at log10 psi_c
  for (double zeta : {2.0, 3.5}) {
    model::Params p = synthetic_cases().front().p;
    p.d_i = zeta * 0.005, p.C_D = 2.0;
    const double x = std::log10(model::psi_c(p));
    const bool drawn = std::any_of(panels[1].series.begin(), panels[1].series.end(), [&](const Series& s) {
      return s.x.size() == 2 && s.x[0] == x && s.x[1] == x && s.color == (zeta == 2.0 ? 0 : 1);
    });
    if (model::psi_c(p) < 300) {
      EXPECT_TRUE(drawn) << "psi_c at zeta = " << zeta;
    }
  }
  // the cases that did not arrest: one grey series of their deepest points
  const auto grey = std::find_if(panels[2].series.begin(), panels[2].series.end(),
                                 [](const Series& s) { return s.label == "not arrested (deepest point)"; });
  ASSERT_NE(grey, panels[2].series.end());
  EXPECT_EQ(grey->color, 7);
  EXPECT_EQ(grey->x.size(), 4u);  // zeta = 3.5, psi = 60 and 150, two seeds each
}

// What a sweep keeps of a finished case for the figures reads back exactly, and a damaged record is
// refused naming the file and the field.
TEST(Figures, ACaseRecordReadsBackExactlyAndAMissingFieldIsNamed) {
  RunForModel r;
  r.p.d_i = 0.0175, r.p.rho_i = 4900, r.p.rho_p = 4900.0 / 35, r.p.eps = 0.1834567891234567, r.p.D = 0.24;
  r.p.mu_w = 0.5, r.H = 0.8246, r.z_max = 0.3585123456789, r.zeta = 3.5, r.grain_max = 0.0055;
  r.regime = "arrested", r.name = "offset=0_zeta=3.5_psi=35";
  std::map<std::string, std::string> f;
  for (const auto& [k, v] : record_fields(r)) f[k] = v;
  const RunForModel b = run_for_model_from_record(f, "x.result");
  EXPECT_EQ(b.p.d_i, r.p.d_i);
  EXPECT_EQ(b.p.rho_p, r.p.rho_p);
  EXPECT_EQ(b.p.eps, r.p.eps);
  EXPECT_EQ(b.p.D, r.p.D);
  EXPECT_EQ(b.p.mu_w, r.p.mu_w);
  EXPECT_EQ(b.p.K, r.p.K);
  EXPECT_EQ(b.H, r.H);
  EXPECT_EQ(b.z_max, r.z_max);
  EXPECT_EQ(b.zeta, r.zeta);
  EXPECT_EQ(b.grain_max, r.grain_max);
  EXPECT_EQ(b.regime, r.regime);
  EXPECT_EQ(b.name, r.name);
  EXPECT_TRUE(b.samples.empty());
  f.erase("figures.eps");
  try {
    run_for_model_from_record(f, "x.result");
    ADD_FAILURE() << "a record without eps was read";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("x.result: no field 'figures.eps'"), std::string::npos) << e.what();
  }
  f["figures.eps"] = "0.18x";
  EXPECT_THROW(run_for_model_from_record(f, "x.result"), ParameterError);
}

TEST(Figures, FinalPlateausMeasureTheConstantSpeedStretchBeforeTheFloorAtEachBand) {
  // a case that reached the floor: 0.3 m/s down to 0.4 H, then 1 m/s +-7 % (a sawtooth) to the
  // floor: the +-5 % band sees no plateau, +-10 % and +-20 % see the last 60 % of H less the floor
  // zone (R + 3 of the largest grains: made 5 + 150 mm here so that it shows, 0.155 H)
  FigureCase c;
  c.name = "synthetic";
  c.zeta = 2, c.p.d_i = 0.01, c.H = 1.0, c.regime = "accelerating";
  c.grain_max = 0.05;
  double t = 0, z = 0;
  for (int i = 0; i <= 4000; ++i) {
    const double v = z < 0.4 ? 0.3 : 1.0 + 0.07 * ((i % 2) ? 1 : -1);
    KinematicsSample k;
    k.step = i, k.time = t, k.depth = z, k.velocity = v;
    c.samples.push_back(k);
    t += 1e-3, z += v * 1e-3;
    if (z > c.H) break;
  }
  const auto q = final_plateaus({c});
  ASSERT_EQ(q.size(), 1u);
  EXPECT_LT(q[0].span[0], 0.01);
  EXPECT_NEAR(q[0].span[1], 0.445, 0.003);  // from 0.4 to H - the floor zone (0.845)
  EXPECT_NEAR(q[0].span[2], 0.445, 0.003);
  EXPECT_NEAR(q[0].v10, 1.0, 0.01);
}

TEST(Figures, TheSlabAreaModelIsFittedBackFromItsOwnZmaxWithOneCForBothZetas) {
  // Z_max made by Eq. 8 with the area d_i d_p and C = 30 at both zetas: the slab fit recovers C
  // with no residual, and the paper's Eq. 8 fitted per zeta gives C_D = C / (pi zeta)
  auto cases = synthetic_cases();
  for (auto& c : cases) {
    if (c.regime != "arrested") continue;
    const auto a = model::z_max_eq8(slab_params(c.p, c.zeta, 30));
    ASSERT_TRUE(a.arrests) << c.name;
    c.z_max = a.z_max;
  }
  const SweepFits f = fit_sweep(cases);
  ASSERT_TRUE(f.have_slab);
  EXPECT_NEAR(f.C_slab, 30, 4e-5);
  EXPECT_LT(f.rms_slab, 1e-6);
  EXPECT_NEAR(f.C_D_zeta.at(2.0), 30 / (M_PI * 2.0), 2e-6);
  EXPECT_NEAR(f.C_D_zeta.at(3.5), 30 / (M_PI * 3.5), 2e-6);
  EXPECT_GT(f.rms_shared, 0.05) << "one paper C_D cannot fit both zetas here";
  const auto panels = zmax_panels(cases, f);
  ASSERT_EQ(panels.size(), 4u);
  EXPECT_EQ(panels[3].title.rfind("slab area A = d_i d_p: one C = 30 (rms ", 0), 0u) << panels[3].title;
  // the shallow limit of the slab model: Z_max = (pi / 3) psi d_i^2 / (C d_p (1 - eps)) (Eq. 10 with A = d_i d_p)
  model::Params p = cases.front().p;
  p.rho_p = p.rho_i / 0.01;  // psi = 0.01: far below psi_c
  const double zeta = p.d_i / 0.005;
  const auto a = model::z_max_eq8(slab_params(p, zeta, 30));
  EXPECT_NEAR(a.z_max, M_PI / 3 * 0.01 * p.d_i * p.d_i / (30 * 0.005 * (1 - p.eps)), 1e-3 * a.z_max);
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
