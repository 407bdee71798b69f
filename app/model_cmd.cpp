// `quicksand model`; see model_cmd.h.
#include "app/model_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "app/cmd_util.h"
#include "app/plot_cmd.h"
#include "sim/core.h"
#include "sim/model/fit.h"
#include "sim/regime.h"

namespace qs {
namespace fs = std::filesystem;
using model::Params;

namespace {

std::string g(double v, int digits = 4) { return format_number(v, digits); }

std::string column(bool ok, double v) { return ok ? g(v, 10) : ""; }

}  // namespace

std::vector<KinematicsSample> model_samples(const Params& p, double H, double t_end, int n) {
  model::TrajectoryOptions o;
  o.depth_limit = H;
  o.t_max = t_end * (1 + 1e-12) + 1e-12;
  for (int i = 0; i <= n; ++i) o.times.push_back(t_end * i / n);
  const model::Trajectory tr = model::integrate(p, o);
  std::vector<KinematicsSample> out;
  for (const auto& q : tr.points) {
    KinematicsSample k;
    k.time = q.t, k.depth = q.z, k.velocity = q.v, k.acceleration = q.a;
    out.push_back(k);
  }
  return out;
}

ModelReport evaluate(const Params& p, double H, double d_p) {
  ModelReport r;
  r.p = p;
  r.H = H;
  const model::Groups gr = model::groups(p);
  r.psi = gr.psi;
  r.psi_c = model::psi_c(p);
  const model::Arrest a = model::z_max_eq8(p);
  r.arrests = a.arrests;
  r.z_eq8 = a.z_max;
  r.z_eq10 = model::z_max_eq10(p);
  if (const auto zd = model::z_max_drag(p)) r.z_drag = *zd;
  if (const auto vt = model::terminal_velocity(p)) r.has_vt = true, r.v_t = *vt;
  model::TrajectoryOptions o;
  o.depth_limit = H;
  o.t_max = 600;
  const model::Trajectory tr = model::integrate(p, o);
  r.t_stop = tr.t_stop, r.z_stop = tr.z_stop, r.v_stop = tr.v_stop, r.v_peak = tr.v_peak;
  if (tr.stop == model::Stop::arrested) {
    r.regime = "arrested";
  } else if (tr.stop == model::Stop::bottom) {
    // the DEM's classifier on the model's curve: the same criteria decide terminal velocity
    RegimeCriteria c;
    // the runs' floor zone, R + 3 grains, of the mean grain (the model has no size spread: 3 x 0.1 d_p less than a
    // run's at spread 0.1)
    c.bottom_exclusion = std::min(floor_zone(d_p, 0.5 * p.d_i), 0.5 * H);
    r.regime = regime_name(classify(model_samples(p, H, tr.t_stop, 2000), H, false, true, c).regime);
  } else {
    r.regime = "undetermined";
  }
  return r;
}

int cmd_model(const ModelCmdOptions& o) {
  ModelInput in;
  for (const std::string& s : o.sets) apply_model_setting(in, s);
  const Params p = resolve(in);

  if (o.sweep.empty()) {
    const ModelReport r = evaluate(p, in.H, in.d_p);
    const model::Groups gr = model::groups(p);
    std::printf("quicksand model: the penetration model of the paper's section 3, with drag k v^2\n");
    std::printf(
        "parameters: d_i = %s m, rho_i = %s kg/m^3, rho_p = %s kg/m^3, eps = %s, D = %s m, mu_w = %s, K = %s,\n",
        g(p.d_i).c_str(), g(p.rho_i).c_str(), g(p.rho_p).c_str(), g(p.eps).c_str(), g(p.D).c_str(), g(p.mu_w).c_str(),
        g(p.K).c_str());
    std::printf("            C_D = %s, k = %s kg/m, g = %s m/s^2, bed depth H = %s m\n", g(p.C_D).c_str(),
                g(p.k).c_str(), g(p.g).c_str(), g(in.H).c_str());
    std::printf("groups:     psi = %s, eta = D/d_i = %s, delta_b = %s, xi_b = 4 mu_w K = %s, rho_b = %s kg/m^3\n",
                g(gr.psi).c_str(), g(gr.eta).c_str(), g(gr.delta_b).c_str(), g(gr.xi_b).c_str(), g(gr.rho_b).c_str());
    std::printf("            m_i = %s kg, F_sat = %s N, m_i g = %s N, L = D/xi_b = %s m\n", g(gr.mass).c_str(),
                g(gr.F_sat).c_str(), g(gr.mass * p.g).c_str(), g(gr.L).c_str());
    std::printf("            area A = %s m^2 (%s), C_D a = %s\n", g(gr.area).c_str(),
                p.slab > 0 ? ("slab: d_i x " + g(p.slab) + " m").c_str() : "the paper's pi d_i^2",
                g(p.C_D * gr.a).c_str());
    std::printf("%-26s %s\n", "quantity", "value");
    std::printf("%-26s %s\n", "Z_max, Eq. 8 (m)", r.arrests ? g(r.z_eq8, 6).c_str() : "none: psi >= psi_c, no arrest");
    std::printf("%-26s %s\n", "Z_max, Eq. 10 (m)", g(r.z_eq10, 6).c_str());
    if (p.k > 0)
      std::printf("%-26s %s\n", "Z_max with drag (m)", r.arrests ? g(r.z_drag, 6).c_str() : "none: no arrest");
    std::printf("%-26s %s\n", "psi_c", g(r.psi_c, 6).c_str());
    std::printf("%-26s %s\n", "psi / psi_c", g(r.psi / r.psi_c, 6).c_str());
    std::printf("%-26s %s\n", "v_t (m/s)",
                r.has_vt ? g(r.v_t, 6).c_str()
                         : (r.arrests ? "none: it arrests" : "none: k = 0, the model keeps accelerating"));
    std::printf("%-26s %s\n", "regime (floor at H)", r.regime.c_str());
    std::printf("%-26s stops at t = %s s, z = %s m, v = %s m/s; peak speed %s m/s\n", "trajectory", g(r.t_stop).c_str(),
                g(r.z_stop).c_str(), g(r.v_stop).c_str(), g(r.v_peak).c_str());
    return 0;
  }

  // --sweep key=lo:hi[:n]
  const auto eq = o.sweep.find('=');
  if (eq == std::string::npos) throw ParameterError("model: --sweep '" + o.sweep + "' is not key=lo:hi[:n]");
  const std::string key = o.sweep.substr(0, eq);
  model_key_name(key);
  std::vector<std::string> parts;
  {
    std::string rest = o.sweep.substr(eq + 1);
    std::size_t pos;
    while ((pos = rest.find(':')) != std::string::npos)
      parts.push_back(rest.substr(0, pos)), rest = rest.substr(pos + 1);
    parts.push_back(rest);
  }
  if (parts.size() < 2 || parts.size() > 3)
    throw ParameterError("model: --sweep '" + o.sweep + "' is not key=lo:hi[:n]");
  const double lo = parse_number("model: --sweep lower end", parts[0]);
  const double hi = parse_number("model: --sweep upper end", parts[1]);
  const double nf = parts.size() == 3 ? parse_number("model: --sweep n", parts[2]) : 200;
  if (!(hi > lo)) throw ParameterError("model: --sweep " + key + ": the upper end must exceed the lower end");
  if (!(nf >= 2 && nf <= 100000 && nf == std::floor(nf)))
    throw ParameterError("model: --sweep n = " + parts.back() + " is out of range; allowed: an integer 2 .. 100000");
  const int n = static_cast<int>(nf);
  check_plot(o.plot);
  const std::string prefix = o.out.empty() ? "model-sweep-" + key : o.out;
  const std::string csv = prefix + ".csv", png = prefix + ".png";
  prepare_output(csv, o.overwrite);
  if (o.plot) prepare_output(png, o.overwrite);

  std::vector<ModelReport> reps;
  std::vector<double> xs;
  for (int i = 0; i < n; ++i) {
    const double v = lo + (hi - lo) * i / (n - 1);
    ModelInput ii = in;
    set_model_key(ii, key, v);
    reps.push_back(evaluate(resolve(ii), ii.H, ii.d_p));
    xs.push_back(v);
  }
  {
    const std::string tmp = csv + ".tmp";
    std::ofstream f(tmp);
    // the swept key by its scene name first (sweeping intruder.psi gives "intruder.psi,psi,...": the
    // columns are the same for every sweep, each named once)
    f << model_key_name(key)
      << ",psi,psi_c,z_max_eq8_m,z_max_eq10_m,z_max_drag_m,regime,v_t_m_s,t_stop_s,z_stop_m,v_peak_m_s\n";
    for (std::size_t i = 0; i < reps.size(); ++i) {
      const ModelReport& r = reps[i];
      f << g(xs[i], 10) << ',' << g(r.psi, 10) << ',' << g(r.psi_c, 10) << ',' << column(r.arrests, r.z_eq8) << ','
        << g(r.z_eq10, 10) << ',' << column(r.arrests, r.z_drag) << ',' << r.regime << ',' << column(r.has_vt, r.v_t)
        << ',' << g(r.t_stop, 10) << ',' << g(r.z_stop, 10) << ',' << g(r.v_peak, 10) << '\n';
    }
    f.close();
    if (!f) throw std::runtime_error("could not write " + tmp);
    fs::rename(tmp, csv);
  }
  int arrested = 0;
  for (const auto& r : reps) arrested += r.arrests;
  std::printf("wrote %s: %d values of %s from %s to %s; Eq. 8 has a root (arrest) for %d of them\n", csv.c_str(), n,
              key.c_str(), g(lo).c_str(), g(hi).c_str(), arrested);
  const std::string swept = model_key_name(key);  // its scene name
  if (swept != "intruder.psi" && swept != "bed.material.rho" && swept != "intruder.material.rho")
    std::printf("psi_c = %s at %s = %s, %s at %s = %s\n", g(reps.front().psi_c).c_str(), key.c_str(), g(lo).c_str(),
                g(reps.back().psi_c).c_str(), key.c_str(), g(hi).c_str());
  else
    std::printf("psi_c = %s\n", g(reps.front().psi_c).c_str());
  if (!o.plot) return 0;

  // panel 1: Z_max vs the swept key; panel 2: z(t) for five values
  Axes za, ta;
  // the model's parameters on the figure: the fixed ones in the panel titles, the swept one on the
  // x axis (a part the sweep changes is left out of the titles)
  auto part = [&](std::initializer_list<const char*> keys, const std::string& text) {
    for (const char* k : keys)
      if (swept == k) return std::string();
    return text;
  };
  auto join = [](std::initializer_list<std::string> parts) {
    std::string t;
    for (const std::string& x : parts)
      if (!x.empty()) t += (t.empty() ? "" : ", ") + x;
    return t;
  };
  za.title = "Z_max: " +
             join({part({"intruder.diameter", "intruder.zeta", "bed.diameter"}, "d_i = " + g(1000 * p.d_i, 3) + " mm"),
                   part({"intruder.material.rho", "intruder.psi"}, "rho_i = " + g(p.rho_i) + " kg/m^3"),
                   part({"bed.material.rho", "intruder.psi"}, "rho_p = " + g(p.rho_p) + " kg/m^3"),
                   part({"eps"}, "eps = " + g(p.eps, 3))});
  za.xlabel = swept + " (swept)";
  za.ylabel = "Z_max (m)";
  Series s8{"Eq. 8", {}, {}}, s10{"Eq. 10 (shallow)", {}, {}}, sd{"Eq. 8 with drag", {}, {}};
  double zcap = 1.5 * in.H;
  for (std::size_t i = 0; i < reps.size(); ++i) {
    if (reps[i].arrests && reps[i].z_eq8 <= zcap) s8.x.push_back(xs[i]), s8.y.push_back(reps[i].z_eq8);
    if (reps[i].z_eq10 <= zcap) s10.x.push_back(xs[i]), s10.y.push_back(reps[i].z_eq10);
    if (reps[i].arrests && p.k > 0 && reps[i].z_drag <= zcap) sd.x.push_back(xs[i]), sd.y.push_back(reps[i].z_drag);
  }
  for (Series* s : {&s8, &s10, &sd})
    if (!s->x.empty()) za.series.push_back(*s);
  za.series.push_back({"bed depth H", {lo, hi}, {in.H, in.H}});
  if (swept == "intruder.psi" && reps.front().psi_c > lo && reps.front().psi_c < hi)
    za.series.push_back({"psi_c", {reps.front().psi_c, reps.front().psi_c}, {0, zcap}});
  za.xmin = lo, za.xmax = hi, za.ymin = 0, za.ymax = zcap;
  ta.title =
      "Trajectories: " + join({part({"bed.width"}, "D = " + g(p.D, 3) + " m"), part({"mu_w"}, "mu_w = " + g(p.mu_w, 3)),
                               part({"K"}, "K = " + g(p.K, 3)), part({"C_D"}, "C_D = " + g(p.C_D, 3)),
                               part({"k"}, "k = " + g(p.k, 3) + " kg/m"), part({"H"}, "H = " + g(in.H, 3) + " m")});
  ta.xlabel = "t (s)";
  ta.ylabel = "depth (m)";
  ta.y_down = true;
  double tmax = 0;
  for (int j = 0; j < 5; ++j) tmax = std::max(tmax, reps[static_cast<std::size_t>(j * (n - 1) / 4)].t_stop);
  for (int j = 0; j < 5; ++j) {
    const std::size_t i = static_cast<std::size_t>(j * (n - 1) / 4);
    const auto smp = model_samples(reps[i].p, in.H, 1.1 * tmax, 400);
    Series s{key + " = " + g(xs[i], 3), {}, {}};
    for (const auto& k : smp) s.x.push_back(k.time), s.y.push_back(k.depth);
    ta.series.push_back(std::move(s));
  }
  write_plot_png({za, ta}, png, o.gl, o.width, o.height, "quicksand model --sweep " + o.sweep);
  std::printf("wrote %s: Z_max vs %s (Eq. 8, Eq. 10%s) and five trajectories\n", png.c_str(), key.c_str(),
              p.k > 0 ? ", with drag" : "");
  return 0;
}

}  // namespace qs
