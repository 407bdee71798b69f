// The model's commands; see model_cmd.h. Over 500 lines: it holds three commands (model, fit,
// compare-experiments) and the model's key registry; one file per command is still to do (issue 15).
#include "app/model_cmd.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>

#include "app/h5md.h"
#include "app/plot_cmd.h"
#include "app/scene.h"
#include "render/bundled.h"
#include "render/gl_build.h"
#include "sim/core.h"
#include "sim/material.h"
#include "sim/model/fit.h"
#include "sim/regime.h"

namespace qs {
namespace fs = std::filesystem;
using model::Params;

namespace {

std::string g(double v, int digits = 4) { return format_number(v, digits); }

/// A model key: named as the scene names the same quantity (issue 16: one name per quantity), the
/// model's older short name still accepted; model-only quantities keep their symbol.
struct KeyDef {
  const char* key;
  const char* alias;  // "" for none
  const char* help;
  std::function<void(ModelInput&, double)> set;
  std::function<double(const ModelInput&)> get;
};

const std::vector<KeyDef>& key_defs() {
  static const std::vector<KeyDef> defs = {
      {"intruder.diameter", "d_i", "intruder diameter d_i, m", [](ModelInput& m, double v) { m.p.d_i = v; },
       [](const ModelInput& m) { return m.p.d_i; }},
      {"intruder.zeta", "zeta", "d_i / d_p (instead of intruder.diameter)", [](ModelInput& m, double v) { m.zeta = v; },
       [](const ModelInput& m) { return m.zeta; }},
      {"bed.diameter", "d_p", "grain diameter d_p, m (for intruder.zeta)", [](ModelInput& m, double v) { m.d_p = v; },
       [](const ModelInput& m) { return m.d_p; }},
      {"intruder.material.rho", "rho_i", "intruder density rho_i, kg/m^3",
       [](ModelInput& m, double v) { m.p.rho_i = v; }, [](const ModelInput& m) { return m.p.rho_i; }},
      {"bed.material.rho", "rho_p", "grain density rho_p, kg/m^3", [](ModelInput& m, double v) { m.p.rho_p = v; },
       [](const ModelInput& m) { return m.p.rho_p; }},
      {"intruder.psi", "psi", "rho_i / rho_p (instead of bed.material.rho)", [](ModelInput& m, double v) { m.psi = v; },
       [](const ModelInput& m) { return m.psi; }},
      {"bed.width", "D", "container size D, m", [](ModelInput& m, double v) { m.p.D = v; },
       [](const ModelInput& m) { return m.p.D; }},
      {"eps", "", "porosity of the bed, in (0, 1)", [](ModelInput& m, double v) { m.p.eps = v; },
       [](const ModelInput& m) { return m.p.eps; }},
      {"mu_w", "", "wall friction coefficient", [](ModelInput& m, double v) { m.p.mu_w = v; },
       [](const ModelInput& m) { return m.p.mu_w; }},
      {"K", "", "Janssen stress-transmission ratio", [](ModelInput& m, double v) { m.p.K = v; },
       [](const ModelInput& m) { return m.p.K; }},
      {"C_D", "", "resistance coefficient of Eq. 2", [](ModelInput& m, double v) { m.p.C_D = v; },
       [](const ModelInput& m) { return m.p.C_D; }},
      {"k", "", "inertial drag coefficient k of k v^2, kg/m", [](ModelInput& m, double v) { m.p.k = v; },
       [](const ModelInput& m) { return m.p.k; }},
      {"g", "", "gravity, m/s^2", [](ModelInput& m, double v) { m.p.g = v; },
       [](const ModelInput& m) { return m.p.g; }},
      {"H", "", "bed depth, m (the floor, for the regime)", [](ModelInput& m, double v) { m.H = v; },
       [](const ModelInput& m) { return m.H; }},
  };
  return defs;
}

const KeyDef& find_key(const std::string& key) {
  for (const KeyDef& d : key_defs())
    if (key == d.key || (*d.alias && key == d.alias)) return d;
  std::string allowed;
  for (const KeyDef& d : key_defs()) allowed += (allowed.empty() ? "" : ", ") + std::string(d.key);
  throw ParameterError("model: unknown key '" + key + "'; allowed: " + allowed);
}

double parse_number(const std::string& what, const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw ParameterError(what + ": '" + text + "' is not a finite number");
  return v;
}

void set_key(ModelInput& in, const std::string& key, double v) {
  const KeyDef& d = find_key(key);
  d.set(in, v);
  in.given.push_back(d.key);  // by its scene name, whichever name was given
}

bool given(const ModelInput& in, const char* key) {
  return std::find(in.given.begin(), in.given.end(), key) != in.given.end();
}

/// Refuses an existing file unless overwrite; creates the parent folder.
void prepare_output(const std::string& path, bool overwrite) {
  if (fs::exists(path) && !overwrite)
    throw ParameterError("output file " + path + " exists; refusing to overwrite it (pass --overwrite)");
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
}

/// Samples of a trajectory at n + 1 evenly spaced times up to its stop, as KinematicsSample.
std::vector<KinematicsSample> as_samples(const Params& p, double H, double t_end, int n) {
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

/// In a build without GL a plot is refused before anything is computed or written.
void check_plot(bool plot) {
  if (plot && !kWithGl) no_gl("pass --no-plot for the numbers alone, or rebuild with GL");
}

std::string column(bool ok, double v) { return ok ? g(v, 10) : ""; }

}  // namespace

const std::vector<std::pair<std::string, std::string>>& model_keys() {
  static const std::vector<std::pair<std::string, std::string>> keys = [] {
    std::vector<std::pair<std::string, std::string>> k;
    const ModelInput def;
    for (const KeyDef& d : key_defs())
      k.emplace_back(d.key, std::string(d.help) + (*d.alias ? std::string(" (also ") + d.alias + ")" : std::string()) +
                                " (default " + (d.get(def) == 0 ? std::string("unset") : g(d.get(def))) + ")");
    return k;
  }();
  return keys;
}

void apply_model_setting(ModelInput& in, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ParameterError("model: --set '" + assignment + "' is not key=value (see `quicksand model --help`)");
  const std::string key = assignment.substr(0, eq);
  find_key(key);
  set_key(in, key, parse_number("model: --set " + key, assignment.substr(eq + 1)));
}

Params resolve(const ModelInput& in) {
  Params p = in.p;
  if (given(in, "intruder.zeta") && given(in, "intruder.diameter"))
    throw ParameterError("model: intruder.zeta and intruder.diameter: give zeta or d_i, not both");
  if (given(in, "intruder.psi") && given(in, "bed.material.rho"))
    throw ParameterError("model: intruder.psi and bed.material.rho: give psi or rho_p, not both");
  if (given(in, "intruder.zeta")) {
    if (!(in.zeta > 0)) refuse_range("intruder.zeta", in.zeta, "> 0");
    if (!(in.d_p > 0)) refuse_range("bed.diameter", in.d_p, "> 0 (m)");
    p.d_i = in.zeta * in.d_p;
  }
  if (given(in, "intruder.psi")) {
    if (!(in.psi > 0)) refuse_range("intruder.psi", in.psi, "> 0");
    p.rho_p = p.rho_i / in.psi;
  }
  if (!std::isfinite(in.H) || !(in.H > 0)) refuse_range("H", in.H, "> 0 (m)");
  model::validate(p);
  return p;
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
    c.bottom_exclusion = std::min(d_p, 0.5 * H);
    r.regime = regime_name(classify(as_samples(p, H, tr.t_stop, 2000), H, false, true, c).regime);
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
  find_key(key);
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
    set_key(ii, key, v);
    reps.push_back(evaluate(resolve(ii), ii.H, ii.d_p));
    xs.push_back(v);
  }
  {
    const std::string tmp = csv + ".tmp";
    std::ofstream f(tmp);
    // the swept key by its scene name first (sweeping intruder.psi gives "intruder.psi,psi,...": the
    // columns are the same for every sweep, each named once)
    f << find_key(key).key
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
  const std::string swept = find_key(key).key;  // its scene name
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
    const auto smp = as_samples(reps[i].p, in.H, 1.1 * tmax, 400);
    Series s{key + " = " + g(xs[i], 3), {}, {}};
    for (const auto& k : smp) s.x.push_back(k.time), s.y.push_back(k.depth);
    ta.series.push_back(std::move(s));
  }
  write_plot_png({za, ta}, png, o.gl, o.width, o.height, "quicksand model --sweep " + o.sweep);
  std::printf("wrote %s: Z_max vs %s (Eq. 8, Eq. 10%s) and five trajectories\n", png.c_str(), key.c_str(),
              p.k > 0 ? ", with drag" : "");
  return 0;
}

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
  if (given(over, "eps")) p.eps = over.p.eps;
  if (given(over, "mu_w")) p.mu_w = over.p.mu_w;
  if (given(over, "K")) p.K = over.p.K;
  if (given(over, "g")) p.g = over.p.g;
  model::validate(p);
  // the run's folder names it (out/<scene name> by default, or what -o said); else the scene name
  r.name = fs::path(file).parent_path().filename().string();
  if (r.name.empty()) r.name = s.name;
  r.zeta = p.d_i / s.bed_diameter;
  for (const auto& s : r.samples) r.z_max = std::max(r.z_max, s.depth);
  return r;
}

int cmd_fit(const FitCmdOptions& o) {
  if (o.files.empty()) throw ParameterError("fit: no result files given");
  ModelInput over;
  for (const std::string& s : o.sets) {
    apply_model_setting(over, s);
    const std::string& k = over.given.back();
    if (k != "eps" && k != "mu_w" && k != "K" && k != "g")
      throw ParameterError("fit: --set " + k + " is taken from the runs; only eps, mu_w, K and g can be set");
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

int cmd_compare_experiments(const CompareOptions& o) {
  const std::string dir = o.data.empty() ? bundled_path("assets/experiments") : o.data;
  if (!fs::is_directory(dir)) throw ParameterError("compare-experiments: no data folder " + dir);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw ParameterError("compare-experiments: no *.toml data sets in " + dir);
  check_plot(o.plot);
  const std::string out = o.out.empty() ? "experiments.png" : o.out;
  if (o.plot) prepare_output(out, o.overwrite);

  Axes za, ca;
  za.title = "Final depth vs intruder mass";
  za.xlabel = "intruder mass (g)";
  za.ylabel = "depth (m)";
  ca.title = "Measured / model (Eq. 8, C_D from each set's force law)";
  ca.xlabel = "intruder mass (g)";
  ca.ylabel = "depth / model";
  std::printf("quicksand compare-experiments: %zu data set%s from %s\n", files.size(), files.size() == 1 ? "" : "s",
              dir.c_str());
  int set_index = 0;
  for (const fs::path& file : files) {
    toml::table t;
    try {
      t = toml::parse_file(file.string());
    } catch (const toml::parse_error& e) {
      throw ParameterError(file.string() + ": " + std::string(e.description()));
    }
    auto num = [&](const char* key) {
      const auto v = t.at_path(key).value<double>();
      if (!v) throw ParameterError(file.string() + ": missing number '" + key + "'");
      return *v;
    };
    auto text = [&](const char* key) { return t.at_path(key).value_or<std::string>(""); };
    Params base;
    base.d_i = num("intruder.diameter");
    const double rho_b = num("bed.bulk_density");
    base.eps = 1 - num("bed.packing_fraction");
    base.rho_p = rho_b / (1 - base.eps);
    base.D = num("bed.container_size");
    base.mu_w = t.at_path("bed.wall_friction").value_or(base.mu_w);
    base.K = t.at_path("bed.janssen_K").value_or(base.K);
    const double k_lin = num("force_law.k");  // N/m, F = k z at shallow depth
    const double k_sig = t.at_path("force_law.k_sigma").value_or(0.0);
    base.k = t.at_path("force_law.drag").value_or(0.0);  // kg/m
    // Eq. 10's linear law F = C_D pi d_i^2 rho_b g z  ->  C_D = k / (pi d_i^2 rho_b g)
    const double A = std::numbers::pi * base.d_i * base.d_i;
    base.C_D = k_lin / (A * rho_b * base.g);
    const double cd_sig = k_sig / (A * rho_b * base.g);
    std::printf("\n%s\n  %s\n  %s\n", text("name").c_str(), text("reference").c_str(), text("what").c_str());
    std::printf("  d_i = %s m, rho_b = %s kg/m^3, eps = %s, D = %s m, mu_w K = %s (%s)\n", g(base.d_i).c_str(),
                g(rho_b).c_str(), g(base.eps, 3).c_str(), g(base.D).c_str(), g(base.mu_w * base.K).c_str(),
                text("bed.janssen_note").empty() ? "project defaults" : text("bed.janssen_note").c_str());
    std::printf("  force law k = %s N/m -> C_D = k / (pi d_i^2 rho_b g) = %s +- %s%s\n", g(k_lin).c_str(),
                g(base.C_D).c_str(), g(cd_sig, 2).c_str(), base.k > 0 ? (", drag " + g(base.k) + " kg/m").c_str() : "");
    const toml::array* pts = t["point"].as_array();
    if (!pts || pts->empty()) throw ParameterError(file.string() + ": no [[point]] entries (mass, depth)");
    std::vector<model::ZmaxPoint> zp;
    Series meas{text("short"), {}, {}}, m8{text("short") + " Eq. 8", {}, {}}, ratio{text("short"), {}, {}};
    meas.markers = true, ratio.markers = true;
    meas.color = m8.color = ratio.color = set_index;
    std::printf("  %10s %10s %12s %12s %12s %s\n", "mass (g)", "depth (m)", "Eq. 10 (m)", "Eq. 8 (m)", "with drag (m)",
                "note");
    for (const auto& node : *pts) {
      const toml::table* pt = node.as_table();
      if (!pt) throw ParameterError(file.string() + ": a [[point]] is not a table");
      const auto mass = (*pt)["mass"].value<double>();
      const auto depth = (*pt)["depth"].value<double>();
      if (!mass || !depth || !(*mass > 0) || !(*depth > 0))
        throw ParameterError(file.string() + ": every [[point]] needs mass > 0 (kg) and depth > 0 (m)");
      Params p = base;
      p.rho_i = *mass / (std::numbers::pi * p.d_i * p.d_i * p.d_i / 6);
      Params p0 = p;
      p0.k = 0;
      const model::Arrest a = model::z_max_eq8(p0);
      const auto zd = model::z_max_drag(p);
      std::printf("  %10s %10s %12s %12s %12s %s\n", g(1000 * *mass).c_str(), g(*depth).c_str(),
                  g(model::z_max_eq10(p0)).c_str(), a.arrests ? g(a.z_max).c_str() : "no arrest",
                  zd ? g(*zd).c_str() : "no arrest", (*pt)["note"].value_or<std::string>("").c_str());
      meas.x.push_back(1000 * *mass), meas.y.push_back(*depth);
      if (a.arrests) ratio.x.push_back(1000 * *mass), ratio.y.push_back(*depth / a.z_max);
      zp.push_back({p0, *depth, text("short")});
    }
    const model::FitResult f = model::fit_zmax(zp);
    std::printf("  C_D fitted to the depths (Eq. 8): %s +- %s (rms %s %%)\n", g(f.C_D).c_str(),
                std::isnan(f.sigma_C_D) ? "n/a" : g(f.sigma_C_D, 2).c_str(), g(100 * f.rms, 3).c_str());
    const double mlo = *std::min_element(meas.x.begin(), meas.x.end()),
                 mhi = *std::max_element(meas.x.begin(), meas.x.end());
    for (int i = 0; i <= 100; ++i) {
      const double mg = 0.5 * mlo + (1.2 * mhi - 0.5 * mlo) * i / 100;
      Params p = base;
      p.k = 0;
      p.rho_i = mg / 1000 / (std::numbers::pi * p.d_i * p.d_i * p.d_i / 6);
      const model::Arrest a = model::z_max_eq8(p);
      if (a.arrests) m8.x.push_back(mg), m8.y.push_back(a.z_max);
    }
    Series m10{text("short") + " Eq. 10", {}, {}};
    m10.color = set_index + 4;
    for (int i = 0; i <= 1; ++i) {  // a straight line: Z = 2 m g / k
      const double mg = i == 0 ? 0.5 * mlo : 1.2 * mhi;
      Params p = base;
      p.rho_i = mg / 1000 / (std::numbers::pi * p.d_i * p.d_i * p.d_i / 6);
      m10.x.push_back(mg), m10.y.push_back(model::z_max_eq10(p));
    }
    za.series.push_back(meas);
    if (!m8.x.empty()) za.series.push_back(m8);
    za.series.push_back(m10);
    if (!ratio.x.empty()) ca.series.push_back(ratio);
    ++set_index;
  }
  if (!o.plot) return 0;
  double xmax = 0;
  for (const auto& s : ca.series) xmax = std::max(xmax, *std::max_element(s.x.begin(), s.x.end()));
  ca.series.push_back({"1", {0, 1.2 * xmax}, {1, 1}});
  ca.series.back().color = 7;
  write_plot_png({za, ca}, out, o.gl, o.width, o.height, "quicksand compare-experiments");
  std::printf("\nwrote %s\n", out.c_str());
  return 0;
}

}  // namespace qs
