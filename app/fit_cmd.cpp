// `quicksand fit`; see fit_cmd.h.
#include "app/fit_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "app/cmd_util.h"
#include "app/h5md.h"
#include "app/model_keys.h"
#include "app/plot_cmd.h"
#include "app/scene.h"
#include "app/scene_text.h"
#include "sim/core.h"
#include "sim/material.h"
#include "sim/model/fit.h"

namespace qs {
namespace fs = std::filesystem;
using model::Params;

namespace {

std::string g(double v, int digits = 4) { return format_number(v, digits); }

}  // namespace

RunForModel read_run_for_model(const std::string& file, const ModelInput& over) {
  const H5mdReader rd(file);
  const RunMeta m = rd.meta();
  RunForModel r;
  r.samples = rd.samples();
  r.regime = "unfinished";
  r.H = m.z_surface;
  for (const auto& [k, v] : rd.result()) {
    if (k == "regime") r.regime = v;
    if (k == "bed_depth") r.H = parse_number(file + ": result bed_depth", v);
  }
  // the run's parameters, typed by the scene's key table
  const Scene s = scene_from_parameters(m.parameters, file);
  Params& p = r.p;
  p.d_i = s.intruder_d();
  p.rho_i = s.intruder_material.rho;
  p.rho_p = s.bed_density();
  p.D = s.bed_width;
  // wall friction: mixed from particle and wall friction as the simulator mixes them
  p.mu_w = mixed_friction(s.bed_material.friction, s.wall_material.friction);
  // porosity: 1 - the bed's area fraction below the free surface in the first frame
  if (rd.counts().frames < 1) throw ParameterError(file + ": holds no frame to measure the bed's porosity from");
  const Frame f0 = rd.frame(0);
  double area = 0;
  for (std::size_t i = 0; i < f0.id.size(); ++i)
    if (f0.id[i] != m.intruder_id && f0.y[i] < m.z_surface) area += std::numbers::pi * f0.radius[i] * f0.radius[i];
  p.eps = 1 - area / (m.box_width * m.z_surface);
  if (model_key_given(over, "eps")) p.eps = over.p.eps;
  if (model_key_given(over, "mu_w")) p.mu_w = over.p.mu_w;
  if (model_key_given(over, "K")) p.K = over.p.K;
  if (model_key_given(over, "g")) p.g = over.p.g;
  if (model_key_given(over, "slab")) {
    if (!(over.slab >= 0)) refuse_range("slab", over.slab, ">= 0 grain layers (0: the paper's area pi d_i^2)");
    p.slab = over.slab * s.bed_diameter;
  }
  model::validate(p);
  // the run's folder names it (out/<scene name> by default, or what -o said); else the scene name
  r.name = fs::path(file).parent_path().filename().string();
  if (r.name.empty()) r.name = s.name;
  r.zeta = p.d_i / s.bed_diameter;
  r.grain_max = s.bed_d_max();
  for (const auto& s : r.samples) r.z_max = std::max(r.z_max, s.depth);
  return r;
}

namespace {

// the fields of a record, one list for both directions
template <class R, class F>
void visit_record(R& r, F&& f) {
  f("d_i", r.p.d_i), f("rho_i", r.p.rho_i), f("rho_p", r.p.rho_p), f("eps", r.p.eps), f("D", r.p.D);
  f("mu_w", r.p.mu_w), f("K", r.p.K), f("g", r.p.g), f("slab", r.p.slab);
  f("H", r.H), f("z_max", r.z_max), f("zeta", r.zeta), f("grain_max", r.grain_max);
}

}  // namespace

std::vector<std::pair<std::string, std::string>> record_fields(const RunForModel& r) {
  std::vector<std::pair<std::string, std::string>> out;
  visit_record(r,
               [&](const char* k, double v) { out.emplace_back(std::string("figures.") + k, scene_text::exact(v)); });
  out.emplace_back("figures.regime", r.regime);
  out.emplace_back("figures.name", r.name);
  return out;
}

RunForModel run_for_model_from_record(const std::map<std::string, std::string>& fields, const std::string& file) {
  RunForModel r;
  auto field = [&](const std::string& k) -> const std::string& {
    const auto it = fields.find("figures." + k);
    if (it == fields.end()) throw ParameterError(file + ": no field 'figures." + k + "' (a damaged record?)");
    return it->second;
  };
  visit_record(r, [&](const char* k, double& v) { v = parse_number(file + ": field 'figures." + k + "'", field(k)); });
  r.regime = field("regime");
  r.name = field("name");
  model::validate(r.p);
  return r;
}

int cmd_fit(const FitCmdOptions& o) {
  if (o.files.empty()) throw ParameterError("fit: no result files given");
  ModelInput over;
  for (const std::string& s : o.sets) {
    apply_model_setting(over, s);
    const std::string& k = over.given.back();
    if (k != "eps" && k != "mu_w" && k != "K" && k != "g" && k != "slab")
      throw ParameterError("fit: --set " + k + " is taken from the runs; only eps, mu_w, K, g and slab can be set");
  }
  check_plot(o.plot);
  const std::string out = o.out.empty() ? "fit.png" : o.out;
  if (o.plot) prepare_output(out, o.overwrite);

  std::vector<model::ZmaxPoint> pts;
  std::vector<model::Curve> curves;
  struct RunInfo {
    std::string file, label, regime;
    double psi, z_max, H;
  };
  std::vector<RunInfo> runs;
  for (const std::string& file : o.files) {
    const RunForModel rm = read_run_for_model(file, over);
    const Params& p = rm.p;
    const std::vector<KinematicsSample>& smp = rm.samples;
    const std::string& regime = rm.regime;
    const double H = rm.H;
    if (smp.size() < 3)
      throw ParameterError(file + ": holds " + std::to_string(smp.size()) +
                           " kinematics samples; a fit needs at least 3");
    const std::string name = rm.name;
    const double psi = p.rho_i / p.rho_p;
    const double zmax = rm.z_max;
    runs.push_back({file, name + ", psi = " + g(psi, 4), regime, psi, zmax, H});
    if (regime == "arrested") pts.push_back({p, zmax, runs.back().label});
    model::Curve c;
    c.p = p;
    c.p.C_D = 0;
    c.depth_limit = H;
    c.label = name;
    // at most 2000 samples per run, evenly picked, up to the deepest point (the model does not bounce)
    std::size_t last = 0;
    for (std::size_t i = 0; i < smp.size(); ++i)
      if (smp[i].depth >= smp[last].depth) last = i;
    const std::size_t stride = std::max<std::size_t>(1, (last + 1) / 2000);
    for (std::size_t i = 0; i <= last; i += stride)
      c.t.push_back(smp[i].time), c.z.push_back(std::max(0.0, smp[i].depth));
    curves.push_back(std::move(c));
  }

  std::printf("quicksand fit: %zu run%s (eps from each run's first frame, mu_w = sqrt(mu_bed mu_wall), K = %s)\n",
              runs.size(), runs.size() == 1 ? "" : "s", g(curves[0].p.K).c_str());
  std::printf("%-40s %8s %8s %12s %10s %7s\n", "run", "psi", "eps", "regime", "Z_max (m)", "H (m)");
  for (std::size_t i = 0; i < runs.size(); ++i)
    std::printf("%-40s %8s %8s %12s %10s %7s\n", runs[i].label.c_str(), g(runs[i].psi).c_str(),
                g(curves[i].p.eps, 3).c_str(), runs[i].regime.c_str(), g(runs[i].z_max).c_str(), g(runs[i].H).c_str());

  model::FitResult fz;
  if (!pts.empty()) {
    fz = model::fit_zmax(pts);
    std::printf("\nfit 1, Z_max of the %zu arrested run%s (Eq. 8, relative residuals): C_D = %s +- %s, rms %s %%\n",
                pts.size(), pts.size() == 1 ? "" : "s", g(fz.C_D).c_str(),
                std::isnan(fz.sigma_C_D) ? "n/a (one point)" : g(fz.sigma_C_D, 2).c_str(), g(100 * fz.rms, 3).c_str());
    for (std::size_t i = 0; i < pts.size(); ++i)
      std::printf("  %-38s Z_max %s m, model %s m, residual %+.2f %%\n", pts[i].label.c_str(), g(pts[i].z_max).c_str(),
                  g(fz.predicted[i]).c_str(), 100 * fz.residuals[i]);
    Params pc = pts[0].p;
    pc.C_D = fz.C_D;
    std::printf("  psi_c at this C_D (first run's zeta and box): %s\n", g(model::psi_c(pc)).c_str());
  } else {
    std::printf("\nfit 1 (Z_max): no arrested run, skipped\n");
  }
  const model::FitResult fc = model::fit_curves(curves, o.drag);
  std::printf("\nfit 2, whole depth-time curves (%zu samples, absolute residuals): C_D = %s +- %s", fc.n,
              g(fc.C_D).c_str(), g(fc.sigma_C_D, 2).c_str());
  if (o.drag) std::printf(", k = %s +- %s kg/m", g(fc.k).c_str(), g(fc.sigma_k, 2).c_str());
  std::printf(
      ", rms %s mm%s%s\n", g(1000 * fc.rms, 3).c_str(), fc.converged ? "" : " (not converged)",
      fc.at_bound ? " (C_D at its bound: these curves are not the model's kind, e.g. no arrest and no floor)" : "");
  for (std::size_t i = 0; i < curves.size(); ++i)
    std::printf("  %-38s rms residual %s mm, final depth %s m (model %s m)\n", runs[i].label.c_str(),
                g(1000 * fc.residuals[i], 3).c_str(), g(curves[i].z.back()).c_str(), g(fc.predicted[i]).c_str());

  if (!o.plot) return 0;
  // the plot: Z_max vs psi (runs and the fitted Eq. 8), and z(t) of runs and model
  Axes za, ta;
  za.title = "Z_max vs psi";
  za.xlabel = "psi";
  za.ylabel = "Z_max (m)";
  ta.title = "Depth vs time: runs and fitted model";
  ta.xlabel = "t (s)";
  ta.ylabel = "depth (m)";
  ta.y_down = true;
  Series runs_s{"runs, arrested", {}, {}}, open_s{"runs, not arrested (deepest)", {}, {}};
  runs_s.markers = open_s.markers = true;
  runs_s.color = 0, open_s.color = 3;
  double psi_lo = 1e300, psi_hi = 0;
  for (const RunInfo& r : runs) {
    Series& s = r.regime == "arrested" ? runs_s : open_s;
    s.x.push_back(r.psi), s.y.push_back(r.z_max);
    psi_lo = std::min(psi_lo, r.psi), psi_hi = std::max(psi_hi, r.psi);
  }
  if (!runs_s.x.empty()) za.series.push_back(runs_s);
  if (!open_s.x.empty()) za.series.push_back(open_s);
  const double C_plot = pts.empty() ? fc.C_D : fz.C_D;
  std::vector<double> sizes;  // one Eq. 8 curve per intruder diameter among the runs
  for (const model::Curve& c : curves)
    if (std::find(sizes.begin(), sizes.end(), c.p.d_i) == sizes.end()) sizes.push_back(c.p.d_i);
  for (std::size_t j = 0; j < sizes.size(); ++j) {
    std::size_t i0 = 0;
    while (curves[i0].p.d_i != sizes[j]) ++i0;
    Series ms{"Eq. 8, C_D = " + g(C_plot, 3) + ", d_i = " + g(1000 * sizes[j], 3) + " mm", {}, {}};
    ms.color = static_cast<int>(4 + j);
    Params p = curves[i0].p;
    p.C_D = C_plot;
    const double a = std::max(1.0, 0.5 * psi_lo), b = 1.2 * psi_hi;
    for (int i = 0; i <= 200; ++i) {
      const double psi = a + (b - a) * i / 200;
      p.rho_p = p.rho_i / psi;
      const model::Arrest ar = model::z_max_eq8(p);
      if (ar.arrests && ar.z_max < 2 * runs[i0].H) ms.x.push_back(psi), ms.y.push_back(ar.z_max);
    }
    if (!ms.x.empty()) za.series.push_back(ms);
  }
  for (std::size_t i = 0; i < curves.size(); ++i) {
    Series rs{runs[i].label, {}, {}};  // the run as markers, about 60 of them
    const std::size_t every = std::max<std::size_t>(1, curves[i].t.size() / 60);
    for (std::size_t j = 0; j < curves[i].t.size(); j += every)
      rs.x.push_back(curves[i].t[j]), rs.y.push_back(curves[i].z[j]);
    rs.markers = true;
    rs.color = static_cast<int>(i);
    Params p = curves[i].p;
    p.C_D = fc.C_D;
    p.k = fc.k;
    model::TrajectoryOptions to;
    to.depth_limit = curves[i].depth_limit;
    to.times = curves[i].t;
    to.t_max = curves[i].t.back() + 1e-9;
    Series ms{"", curves[i].t, {}};
    for (const auto& q : model::integrate(p, to).points) ms.y.push_back(q.z);
    ms.color = static_cast<int>(i);
    ms.label = "model, psi = " + g(runs[i].psi, 4);
    ta.series.push_back(std::move(rs));
    ta.series.push_back(std::move(ms));
  }
  write_plot_png({za, ta}, out, o.gl, o.width, o.height, "quicksand fit");
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

}  // namespace qs
