// `quicksand figures DIR`; see figures_cmd.h.
#include "app/figures_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "app/csv.h"
#include "app/fit_cmd.h"
#include "app/model_cmd.h"
#include "app/plot_cmd.h"
#include "app/sweep_folder.h"
#include "render/gl_build.h"
#include "sim/core.h"
#include "sim/model/fit.h"
#include "sim/regime.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

std::string g(double v, int digits = 4) { return format_number(v, digits); }

// regime colours (plot_color indices): arrested blue, terminal velocity green, accelerating red,
// decelerating (at the floor, slowing from an earlier peak) brown (orange is the model's psi_c line)
int regime_color(const std::string& name) {
  switch (parse_regime(name).value_or(Regime::undetermined)) {
    case Regime::arrested:
      return 0;
    case Regime::terminal_velocity:
      return 2;
    case Regime::accelerating:
      return 3;
    case Regime::decelerating:
      return 5;
    case Regime::undetermined:
      break;
  }
  return 7;  // grey: undetermined
}

// The distinct values of a field, in increasing order.
template <class F>
std::vector<double> distinct(const std::vector<FigureCase>& cases, F f) {
  std::set<double> s;
  for (const auto& c : cases) s.insert(f(c));
  return {s.begin(), s.end()};
}

// The most frequent regime among the cases at (zeta, psi) (ties: the first in the order seen).
std::string majority(const std::vector<FigureCase>& cases, double zeta, double psi) {
  std::map<std::string, int> n;
  std::string best;
  for (const auto& c : cases)
    if (c.zeta == zeta && c.psi == psi && ++n[c.regime] > n[best]) best = c.regime;
  return best;
}

}  // namespace

model::Params slab_params(model::Params p, double zeta, double C) {
  p.slab = p.d_i / zeta;  // one layer of grains, t = d_p
  p.C_D = C;
  p.k = 0;
  return p;
}

SweepFits fit_sweep(const std::vector<FigureCase>& cases) {
  SweepFits f;
  std::vector<model::ZmaxPoint> all, slab;
  for (double zeta : distinct(cases, [](const FigureCase& c) { return c.zeta; })) {
    std::vector<model::ZmaxPoint> pts;
    for (const auto& c : cases)
      if (c.zeta == zeta && c.regime == "arrested" && c.z_max > 0) {
        pts.push_back({c.p, c.z_max, c.name});
        slab.push_back({slab_params(c.p, c.zeta, 1.0), c.z_max, c.name});
      }
    if (pts.empty()) continue;
    const model::FitResult r = model::fit_zmax(pts);
    f.C_D_zeta[zeta] = r.C_D;
    f.sigma_zeta[zeta] = r.sigma_C_D;
    all.insert(all.end(), pts.begin(), pts.end());
  }
  if (!all.empty()) {
    const model::FitResult r = model::fit_zmax(all);
    f.C_D_shared = r.C_D, f.sigma_shared = r.sigma_C_D, f.rms_shared = r.rms, f.have_shared = true;
    const model::FitResult q = model::fit_zmax(slab);
    f.C_slab = q.C_D, f.sigma_slab = q.sigma_C_D, f.rms_slab = q.rms, f.have_slab = true;
    if (slab.size() >= 3) {
      const model::FitResult qk = model::fit_zmax_with_K(slab);
      f.C_slab_K = qk.C_D, f.K_slab = qk.K, f.sigma_K_slab = qk.sigma_K, f.rms_slab_K = qk.rms;
      f.have_slab_K = true;
      const model::FitResult rk = model::fit_zmax_with_K(all);
      f.C_D_shared_K = rk.C_D, f.K_shared = rk.K, f.rms_shared_K = rk.rms;
    }
  }
  std::vector<model::Curve> curves;
  for (const auto& c : cases) {
    if (c.samples.size() < 3) continue;
    model::Curve cv;
    cv.p = c.p;
    cv.p.C_D = 0;
    cv.depth_limit = c.H;
    cv.label = c.name;
    std::size_t last = 0;  // up to the deepest point (the model does not bounce), at most ~300 samples
    for (std::size_t i = 0; i < c.samples.size(); ++i)
      if (c.samples[i].depth >= c.samples[last].depth) last = i;
    const std::size_t stride = std::max<std::size_t>(1, (last + 1) / 300);
    for (std::size_t i = 0; i <= last; i += stride)
      cv.t.push_back(c.samples[i].time), cv.z.push_back(std::max(0.0, c.samples[i].depth));
    if (cv.t.size() >= 3) curves.push_back(std::move(cv));
  }
  if (!curves.empty()) {
    const model::FitResult r = model::fit_curves(curves, true);
    f.C_D_drag = r.C_D, f.k_drag = r.k, f.have_drag = true;
  }
  return f;
}

std::vector<FinalPlateau> final_plateaus(const std::vector<FigureCase>& cases) {
  std::vector<FinalPlateau> out;
  for (const auto& c : cases) {
    if (c.regime != "accelerating" && c.regime != "terminal-velocity" && c.regime != "decelerating") continue;
    if (c.samples.empty() || !(c.H > 0)) continue;
    FinalPlateau q;
    q.name = c.name;
    const double tols[3] = {0.05, 0.1, 0.2};
    for (int k = 0; k < 3; ++k) {
      RegimeCriteria rc;
      rc.plateau_tolerance = tols[k];
      rc.plateau_fraction = 1e-9;                                    // any span: we want its length
      rc.bottom_exclusion = floor_zone(c.grain_max, 0.5 * c.p.d_i);  // as the run's classifier
      if (!(rc.bottom_exclusion < c.H)) continue;
      const RegimeResult r = classify(c.samples, c.H, false, true, rc);
      if (r.regime != Regime::terminal_velocity) continue;
      q.span[k] = (r.plateau_end - r.plateau_start) / c.H;
      if (k == 1) q.v10 = r.v_terminal;
    }
    out.push_back(q);
  }
  return out;
}

std::vector<Boundary> regime_boundaries(const std::vector<FigureCase>& cases) {
  std::vector<Boundary> out;
  for (double zeta : distinct(cases, [](const FigureCase& c) { return c.zeta; })) {
    std::vector<FigureCase> at;
    for (const auto& c : cases)
      if (c.zeta == zeta) at.push_back(c);
    const auto psis = distinct(at, [](const FigureCase& c) { return c.psi; });
    for (std::size_t i = 0; i + 1 < psis.size(); ++i) {
      const std::string a = majority(at, zeta, psis[i]), b = majority(at, zeta, psis[i + 1]);
      if (a != b && a != "undetermined" && b != "undetermined") out.push_back({zeta, psis[i], psis[i + 1], a, b});
    }
  }
  return out;
}

std::vector<Axes> fig2_panels(const std::vector<FigureCase>& cases, double zeta) {
  Axes depth, vel;
  depth.title = "Depth, zeta = " + g(zeta);
  depth.xlabel = "t (s)";
  depth.ylabel = "depth (mm)";
  depth.y_down = true;
  vel.title = "Velocity (downward), zeta = " + g(zeta);
  vel.xlabel = "t (s)";
  vel.ylabel = "downward velocity (m/s)";
  std::set<double> seen;
  std::vector<const FigureCase*> pick;
  for (const auto& c : cases)
    if (c.zeta == zeta && !c.samples.empty() && seen.insert(c.psi).second) pick.push_back(&c);  // curves only
  std::sort(pick.begin(), pick.end(), [](const FigureCase* a, const FigureCase* b) { return a->psi < b->psi; });
  for (std::size_t k = 0; k < pick.size(); ++k) {
    const FigureCase& c = *pick[k];
    Series d{"psi = " + g(c.psi), {}, {}}, v{"psi = " + g(c.psi), {}, {}};
    d.color = v.color = static_cast<int>(k);
    const std::size_t stride = std::max<std::size_t>(1, c.samples.size() / 1500);
    for (std::size_t i = 0; i < c.samples.size(); i += stride) {
      d.x.push_back(c.samples[i].time), d.y.push_back(1e3 * c.samples[i].depth);
      v.x.push_back(c.samples[i].time), v.y.push_back(c.samples[i].velocity);
    }
    if (d.x.empty()) continue;
    depth.series.push_back(std::move(d));
    vel.series.push_back(std::move(v));
  }
  return {depth, vel};
}

std::vector<Axes> zmax_panels(const std::vector<FigureCase>& cases, const SweepFits& fits) {
  enum Model { per_zeta, shared, drag, slab };
  const auto zetas = distinct(cases, [](const FigureCase& c) { return c.zeta; });
  const auto psis = distinct(cases, [](const FigureCase& c) { return c.psi; });
  double psi_lo = 1e300, psi_hi = 0, ymax = 0;
  for (const auto& c : cases) {
    psi_lo = std::min(psi_lo, c.psi), psi_hi = std::max(psi_hi, c.psi);
    ymax = std::max(ymax, c.z_max / c.p.d_i);
  }
  auto panel = [&](Model which) {
    Axes a;
    switch (which) {
      case per_zeta:
        a.title = "Eq. 8, C_D fitted per zeta";
        break;
      case shared:
        a.title = fits.have_shared ? "Eq. 8, one C_D = " + g(fits.C_D_shared, 3) + " for every zeta (rms " +
                                         g(100 * fits.rms_shared, 2) + " %); psi_c"
                                   : std::string("Eq. 8, one C_D for every zeta");
        break;
      case drag:
        a.title = fits.have_drag
                      ? "drag-extended model: C_D = " + g(fits.C_D_drag, 3) + ", k = " + g(fits.k_drag, 2) + " kg/m"
                      : std::string("drag-extended model");
        break;
      case slab:
        a.title = fits.have_slab ? "slab area A = d_i d_p: one C = " + g(fits.C_slab, 3) + " (rms " +
                                       g(100 * fits.rms_slab, 2) + " %); psi_c"
                                 : std::string("slab area A = d_i d_p");
        break;
    }
    a.xlabel = "psi = rho_i / rho_p (log scale)";
    a.ylabel = "Z_max / d_i";
    a.x_log10 = true;
    std::vector<Series> lines;  // model curves and bars, after the labelled markers
    Series deeper{"not arrested (deepest point)", {}, {}};
    deeper.markers = true;
    deeper.color = 7;
    for (std::size_t j = 0; j < zetas.size(); ++j) {
      const double zeta = zetas[j];
      const int color = static_cast<int>(j == 7 ? 9 : j);  // grey (7) is the not-arrested points
      std::string label = "zeta = " + g(zeta);
      if (which == per_zeta && fits.C_D_zeta.count(zeta)) label += ": C_D = " + g(fits.C_D_zeta.at(zeta), 3);
      Series m{label, {}, {}};
      m.markers = true;
      m.color = color;
      const FigureCase* any = nullptr;
      for (double psi : psis) {
        std::vector<double> v;
        for (const auto& c : cases) {
          if (c.zeta != zeta || c.psi != psi) continue;
          any = &c;
          if (c.regime == "arrested")
            v.push_back(c.z_max / c.p.d_i);
          else
            deeper.x.push_back(std::log10(psi)), deeper.y.push_back(c.z_max / c.p.d_i);
        }
        if (v.empty()) continue;
        double mean = 0, var = 0;
        for (double x : v) mean += x / static_cast<double>(v.size());
        for (double x : v) var += (x - mean) * (x - mean);
        const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0;
        m.x.push_back(std::log10(psi)), m.y.push_back(mean);
        if (sd > 0) {
          Series bar{"", {std::log10(psi), std::log10(psi)}, {mean - sd, mean + sd}};
          bar.color = color;
          lines.push_back(std::move(bar));
        }
      }
      if (!m.x.empty()) a.series.push_back(std::move(m));
      if (!any) continue;
      // the model at this zeta, in the zeta's colour
      auto curve = [&](double C_D, double k) {
        Series c{"", {}, {}};
        c.color = color;
        model::Params p = any->p;
        p.C_D = C_D, p.k = k;
        const double a0 = std::log10(std::max(0.5, 0.8 * psi_lo)), a1 = std::log10(1.25 * psi_hi);
        for (int i = 0; i <= 200; ++i) {
          const double psi = std::pow(10.0, a0 + (a1 - a0) * i / 200);
          p.rho_p = p.rho_i / psi;
          const auto z = model::z_max_drag(p);
          if (z && *z / p.d_i <= 1.5 * ymax + 1) c.x.push_back(std::log10(psi)), c.y.push_back(*z / p.d_i);
        }
        if (!c.x.empty()) lines.push_back(std::move(c));
      };
      if (which == per_zeta && fits.C_D_zeta.count(zeta)) curve(fits.C_D_zeta.at(zeta), 0);
      if (which == shared && fits.have_shared) {
        curve(fits.C_D_shared, 0);
        model::Params p = any->p;  // psi_c at this zeta: no arrest beyond it
        p.C_D = fits.C_D_shared;
        const double pc = model::psi_c(p);
        if (pc > 0.5 * psi_lo && pc < 2 * psi_hi) {
          Series v{"", {std::log10(pc), std::log10(pc)}, {0, ymax}};
          v.color = color;
          lines.push_back(std::move(v));
        }
      }
      if (which == drag && fits.have_drag) curve(fits.C_D_drag, fits.k_drag);
      if (which == slab && fits.have_slab) {
        Series c{"", {}, {}};
        c.color = color;
        const double a0 = std::log10(std::max(0.5, 0.8 * psi_lo)), a1 = std::log10(1.25 * psi_hi);
        for (int i = 0; i <= 200; ++i) {
          const double psi = std::pow(10.0, a0 + (a1 - a0) * i / 200);
          model::Params p = any->p;
          p.rho_p = p.rho_i / psi;
          p = slab_params(p, zeta, fits.C_slab);
          const auto z = model::z_max_drag(p);
          if (z && *z / p.d_i <= 1.5 * ymax + 1) c.x.push_back(std::log10(psi)), c.y.push_back(*z / p.d_i);
        }
        if (!c.x.empty()) lines.push_back(std::move(c));
        // psi_c under the slab area (C a delta_b eta / xi_b, a = 1 / (pi zeta))
        const double pc = model::psi_c(slab_params(any->p, zeta, fits.C_slab));
        if (pc > 0.5 * psi_lo && pc < 2 * psi_hi) {
          Series v{"", {std::log10(pc), std::log10(pc)}, {0, ymax}};
          v.color = color;
          lines.push_back(std::move(v));
        }
      }
    }
    if (!deeper.x.empty()) a.series.push_back(std::move(deeper));
    for (auto& l : lines) a.series.push_back(std::move(l));
    a.ymin = 0;
    return a;
  };
  return {panel(per_zeta), panel(shared), panel(drag), panel(slab)};
}

Axes regime_map_panel(const std::vector<FigureCase>& cases, const SweepFits& fits) {
  Axes a;
  a.title = "Regime map (markers: cases and located boundaries; line: the model's psi_c(zeta), shared C_D)";
  a.xlabel = "psi = rho_i / rho_p (log scale)";
  a.ylabel = "zeta = d_i / d_p";
  a.x_log10 = true;
  for (const char* r : {"arrested", "terminal-velocity", "accelerating", "decelerating", "undetermined"}) {
    Series s{r, {}, {}};
    s.markers = true;
    s.color = regime_color(r);
    for (const auto& c : cases)
      if (c.regime == r) s.x.push_back(std::log10(c.psi)), s.y.push_back(c.zeta);
    if (!s.x.empty()) a.series.push_back(std::move(s));
  }
  const auto bounds = regime_boundaries(cases);
  if (!bounds.empty()) {
    Series b{"boundary (bracket midpoint)", {}, {}};
    b.markers = true;
    b.color = 7;
    for (const auto& x : bounds)
      b.x.push_back(0.5 * (std::log10(x.psi_lo) + std::log10(x.psi_hi))), b.y.push_back(x.zeta);
    a.series.push_back(std::move(b));
  }
  const auto zetas = distinct(cases, [](const FigureCase& c) { return c.zeta; });
  double psi_lo = 1e300, psi_hi = 0;
  for (const auto& c : cases) psi_lo = std::min(psi_lo, c.psi), psi_hi = std::max(psi_hi, c.psi);
  if (fits.have_shared && !cases.empty()) {
    Series s{"model psi_c(zeta), C_D = " + g(fits.C_D_shared, 3), {}, {}};
    s.color = 1;
    model::Params p = cases.front().p;
    p.C_D = fits.C_D_shared;
    const double d_p = cases.front().p.d_i / cases.front().zeta;
    const double z0 = zetas.front() * 0.9, z1 = zetas.back() * 1.1;
    for (int i = 0; i <= 100; ++i) {
      const double zeta = z0 + (z1 - z0) * i / 100;
      p.d_i = zeta * d_p;
      const double pc = model::psi_c(p);
      if (pc >= 0.5 * psi_lo && pc <= 2 * psi_hi) s.x.push_back(std::log10(pc)), s.y.push_back(zeta);
    }
    if (s.x.size() > 1) a.series.push_back(std::move(s));
  }
  if (fits.have_slab && !cases.empty()) {  // the slab area: psi_c(zeta) = C delta_b eta / (pi zeta xi_b)
    Series s{"slab-area model psi_c(zeta), C = " + g(fits.C_slab, 3), {}, {}};
    s.color = 4;
    model::Params p = cases.front().p;
    const double d_p = cases.front().p.d_i / cases.front().zeta;
    const double z0 = zetas.front() * 0.9, z1 = zetas.back() * 1.1;
    for (int i = 0; i <= 100; ++i) {
      const double zeta = z0 + (z1 - z0) * i / 100;
      p.d_i = zeta * d_p;
      const double pc = model::psi_c(slab_params(p, zeta, fits.C_slab));
      if (pc >= 0.5 * psi_lo && pc <= 2 * psi_hi) s.x.push_back(std::log10(pc)), s.y.push_back(zeta);
    }
    if (s.x.size() > 1) a.series.push_back(std::move(s));
  }
  if (!zetas.empty()) {  // room above the cases for the legend
    const double span = zetas.back() - zetas.front() + 1;
    a.ymin = zetas.front() - 0.15 * span, a.ymax = zetas.back() + 0.6 * span;
  }
  return a;
}

std::string describe_not_drawn(const std::vector<NotDrawn>& cases, std::size_t names) {
  std::vector<std::pair<std::string, std::vector<std::string>>> by_why;  // in the order first met
  std::string out;
  for (const NotDrawn& c : cases) {
    if (c.fault) continue;
    auto it = std::find_if(by_why.begin(), by_why.end(), [&](const auto& p) { return p.first == c.why; });
    if (it == by_why.end()) it = by_why.insert(by_why.end(), {c.why, {}});
    it->second.push_back(c.name);
  }
  for (const auto& [why, list] : by_why) {
    out += "  " + why + " (" + std::to_string(list.size()) + "): ";
    for (std::size_t k = 0; k < list.size() && k < names; ++k) out += (k ? ", " : "") + list[k];
    if (list.size() > names) out += " and " + std::to_string(list.size() - names) + " more (sweep.csv lists them)";
    out += "\n";
  }
  for (const NotDrawn& c : cases)
    if (c.fault) out += "  not drawn: " + c.name + " (" + c.why + ")\n";
  return out;
}

int cmd_figures(const FiguresOptions& o) {
  if (o.dirs.empty()) throw ParameterError("figures: no sweep folder given");
  const fs::path out = o.outdir.empty() ? fs::path(o.dirs.front()) / "figures" : fs::path(o.outdir);
  std::vector<FigureCase> cases;
  std::vector<NotDrawn> missing;
  int from_records = 0;  // cases read from their sweep record (no run file, no curve)
  for (const std::string& d : o.dirs) {
    const fs::path dir = d;
    const fs::path csv = dir / "sweep.csv";
    if (!fs::is_regular_file(csv))
      throw ParameterError(d + ": no sweep.csv (not a sweep folder? `quicksand sweep` writes it)");
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    const auto head = split_csv_line(line);
    auto col = [&](const std::string& name) {
      const auto it = std::find(head.begin(), head.end(), name);
      if (it == head.end()) throw ParameterError(csv.string() + ": no column '" + name + "'");
      return static_cast<std::size_t>(it - head.begin());
    };
    const std::size_t c_status = col("status"), c_file = col("run_file");
    // the case's folder name: its own column, or (a summary written before it had one) the run file's folder
    const bool have_case = std::find(head.begin(), head.end(), "case") != head.end();
    const std::size_t c_case = have_case ? col("case") : 0;
    while (std::getline(in, line)) {
      const auto f = split_csv_line(line);
      if (f.size() != head.size())
        throw ParameterError(csv.string() + ": a row with " + std::to_string(f.size()) + " fields; the header has " +
                             std::to_string(head.size()));
      const std::string name = have_case ? f[c_case] : fs::path(f[c_file]).parent_path().string();
      // a finished case whose run file is gone: what its record kept (no curve for the Fig. 2 panels)
      const bool have_run = !f[c_file].empty() && fs::is_regular_file(dir / f[c_file]);
      const fs::path record = dir / ".sweep" / (name + ".result");
      const std::string shown = (o.dirs.size() > 1 ? dir.filename().string() + "/" : std::string()) +
                                (name.empty() ? line.substr(0, line.find(",regime")) : name);
      if (f[c_status] != "finished") {
        missing.push_back({shown, f[c_status].empty() ? std::string("no status") : f[c_status]});
        continue;
      }
      if (!have_run && (name.empty() || !fs::is_regular_file(record))) {
        missing.push_back({shown, "finished, but no run file or record", true});
        continue;
      }
      RunForModel r;
      if (have_run) {
        r = read_run_for_model((dir / f[c_file]).string());
      } else {
        try {
          r = run_for_model_from_record(read_record(record), record.string());
        } catch (const ParameterError& e) {  // named with the others not drawn; the rest are drawn
          missing.push_back({shown, e.what(), true});
          continue;
        }
        ++from_records;
      }
      FigureCase c;
      c.name = (o.dirs.size() > 1 ? dir.filename().string() + "/" : std::string()) + name;
      c.p = r.p;
      c.zeta = std::round(r.zeta * 1e6) / 1e6;  // d_i / d_p as the run resolved it, to 6 decimals
      c.psi = std::round(r.p.rho_i / r.p.rho_p * 1e6) / 1e6;
      c.H = r.H, c.grain_max = r.grain_max, c.z_max = r.z_max, c.regime = r.regime, c.samples = r.samples;
      cases.push_back(std::move(c));
    }
  }
  std::string where;
  for (const std::string& d : o.dirs) where += (where.empty() ? "" : ", ") + d;
  if (cases.empty()) throw ParameterError(where + ": no finished case to draw");
  const auto zetas = distinct(cases, [](const FigureCase& c) { return c.zeta; });
  std::vector<std::string> files;
  for (double z : zetas) files.push_back((out / ("fig2-zeta" + g(z) + ".png")).string());
  files.push_back((out / "zmax.png").string());
  files.push_back((out / "regime-map.png").string());
  for (const auto& f : files)
    if (fs::exists(f) && !o.overwrite) throw ParameterError("output file " + f + " exists (pass --overwrite)");
  if (!kWithGl) throw ParameterError("figures need GL; this quicksand was built without it (-DQS_WITH_GL=OFF)");

  const SweepFits fits = fit_sweep(cases);
  std::printf("quicksand figures %s: %zu finished cases%s\n", where.c_str(), cases.size(),
              missing.empty() ? "" : (", " + std::to_string(missing.size()) + " not drawn").c_str());
  std::fputs(describe_not_drawn(missing).c_str(), stdout);
  if (from_records > 0)
    std::printf(
        "  %d of them from their sweep records (the run files are gone): in Z_max(psi), the fits and the "
        "regime map, not in the Fig. 2 panels\n",
        from_records);
  std::printf("%8s %8s %5s  %-40s %14s\n", "zeta", "psi", "runs", "regimes", "Z_max/d_i");
  for (double zeta : zetas)
    for (double psi : distinct(cases, [](const FigureCase& c) { return c.psi; })) {
      std::map<std::string, int> regimes;
      std::vector<double> z, vt;
      for (const auto& c : cases) {
        if (c.zeta != zeta || c.psi != psi) continue;
        ++regimes[c.regime];
        z.push_back(c.z_max / c.p.d_i);
      }
      if (z.empty()) continue;
      std::string rs;
      for (const auto& [r, n] : regimes) rs += (rs.empty() ? "" : ", ") + r + " x" + std::to_string(n);
      double mean = 0, var = 0;
      for (double x : z) mean += x / static_cast<double>(z.size());
      for (double x : z) var += (x - mean) * (x - mean);
      const double sd = z.size() > 1 ? std::sqrt(var / static_cast<double>(z.size() - 1)) : 0;
      std::printf("%8s %8s %5zu  %-40s %8s +- %-4s\n", g(zeta).c_str(), g(psi).c_str(), z.size(), rs.c_str(),
                  g(mean, 3).c_str(), g(sd, 2).c_str());
    }
  for (const auto& [zeta, cd] : fits.C_D_zeta)
    std::printf("Eq. 8 fitted at zeta = %s: C_D = %s +- %s\n", g(zeta).c_str(), g(cd).c_str(),
                g(fits.sigma_zeta.at(zeta), 2).c_str());
  if (fits.have_shared)
    std::printf("Eq. 8, one C_D for every zeta: C_D = %s +- %s (rms %s %%)\n", g(fits.C_D_shared).c_str(),
                g(fits.sigma_shared, 2).c_str(), g(100 * fits.rms_shared, 3).c_str());
  if (fits.have_slab)
    std::printf("quasi-2D slab area (A = d_i d_p), one C for every zeta: C = %s +- %s (rms %s %%)\n",
                g(fits.C_slab).c_str(), g(fits.sigma_slab, 2).c_str(), g(100 * fits.rms_slab, 3).c_str());
  if (fits.have_slab_K)
    std::printf("the paper's area with the Janssen ratio K fitted too: C_D = %s, K = %s (rms %s %%)\n",
                g(fits.C_D_shared_K).c_str(), g(fits.K_shared, 3).c_str(), g(100 * fits.rms_shared_K, 3).c_str());
  if (fits.have_slab_K)
    std::printf("quasi-2D slab area with the Janssen ratio K fitted too: C = %s, K = %s +- %s (rms %s %%)\n",
                g(fits.C_slab_K).c_str(), g(fits.K_slab, 3).c_str(), g(fits.sigma_K_slab, 2).c_str(),
                g(100 * fits.rms_slab_K, 3).c_str());
  if (fits.have_drag)
    std::printf("drag-extended model from the curves: C_D = %s, k = %s kg/m\n", g(fits.C_D_drag).c_str(),
                g(fits.k_drag, 3).c_str());
  const auto plateaus = final_plateaus(cases);
  if (!plateaus.empty()) {
    std::printf(
        "cases that reached the floor: the final speed plateau's depth span / H at a band of +-5, 10, 20 %% "
        "(terminal velocity needs %s within +-%s %%)\n",
        g(RegimeCriteria{}.plateau_fraction).c_str(), g(100 * RegimeCriteria{}.plateau_tolerance).c_str());
    for (const auto& q : plateaus)
      std::printf("  %-40s %6.3f %6.3f %6.3f   (v over the +-10 %% plateau %s m/s)\n", q.name.c_str(), q.span[0],
                  q.span[1], q.span[2], g(q.v10, 3).c_str());
  }
  for (const auto& b : regime_boundaries(cases))
    std::printf("boundary at zeta = %s: %s below psi = %s, %s from psi = %s\n", g(b.zeta).c_str(), b.below.c_str(),
                g(b.psi_lo).c_str(), b.above.c_str(), g(b.psi_hi).c_str());

  fs::create_directories(out);
  std::size_t k = 0;
  for (double z : zetas)
    write_plot_png(fig2_panels(cases, z), files[k++], o.gl, o.width, o.height, "quicksand figures");
  write_plot_png(zmax_panels(cases, fits), files[k++], o.gl, std::max(o.width, 3200), o.height, "quicksand figures");
  write_plot_png({regime_map_panel(cases, fits)}, files[k++], o.gl, o.width, o.height, "quicksand figures");
  for (const auto& f : files) std::printf("wrote %s\n", f.c_str());
  return 0;
}

}  // namespace qs
