#include "app/trade_cmd.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "app/binio.h"
#include "app/commands.h"
#include "app/faults.h"
#include "app/plot_cmd.h"
#include "app/scene.h"
#include "app/sweep.h"
#include "render/gl_build.h"
#include "sim/core.h"

namespace qs {

namespace fs = std::filesystem;

namespace {

const char* kReference = "reference";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_atomic(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw IoError(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, p);
}

// one CSV line, fields as csv_field (app/sweep_run.cpp) writes them: quoted when they hold , or "
std::vector<std::string> csv_line(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  bool q = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        q = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      f.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

double num(const std::string& s, double fallback) {
  if (s.empty()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v) ? v : fallback;
}

std::string g(double v, int digits = 4) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::string pct(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%+.1f %%", 100 * v);
  return b;
}

// a TOML value of a variant's sets as `--set` text (strings unquoted)
std::string set_text(const std::string& toml) {
  if (toml.size() >= 2 && toml.front() == '"' && toml.back() == '"') return toml.substr(1, toml.size() - 2);
  return toml;
}

struct Study {
  std::vector<std::pair<std::string, std::string>> axes;  // key, TOML list
  std::vector<std::pair<std::string, std::string>> sets;  // common to every variant
};

// The cases, and the members as the outermost axis (the centre first, so a study cut short has
// every case once): release offsets 0, -s, +s, -2s, +2s, ... (m) along the surface.
Study study(bool quick, int members, double spacing) {
  Study st;
  if (members > 1) {
    std::string list = "[0";
    for (int k = 1; k < members; ++k) list += ", " + g((k % 2 ? -1 : 1) * ((k + 1) / 2) * spacing, 6);
    st.axes.push_back({"intruder.offset", list + "]"});
  }
  if (quick) {
    st.axes.push_back({"intruder.psi", "[20]"});
    st.sets = {{"render.enabled", "false"}};
    return st;
  }
  st.axes.push_back({"intruder.zeta", "[2, 3.5]"});
  st.axes.push_back({"intruder.psi", "[35, 100]"});
  st.sets = {{"run.max_time", "1.0"}, {"render.enabled", "false"}};
  return st;
}

std::string spec_text(const TradeVariant& v, const Study& st, const std::string& base, bool quick) {
  std::string t = "# quicksand trade: ";
  if (v.name == kReference)
    t += quick ? "the reference (the accurate numerics), quick study"
               : "the reference (the accurate numerics) on the three cases (and zeta = 2, psi = 100)";
  if (!st.axes.empty() && st.axes.front().first == "intruder.offset")
    t += " x the release positions";
  else
    t += v.lever + " = " + v.label;
  t += "\n";
  if (!base.empty()) t += "base = \"" + base + "\"\n";
  t += "[vary]\n";
  for (const auto& [k, l] : st.axes) t += k + " = " + l + "\n";
  t += "\n[set]\n";
  for (const auto& [k, val] : st.sets) t += k + " = " + val + "\n";
  for (const auto& [k, val] : v.sets) t += k + " = " + val + "\n";
  return t;
}

}  // namespace

std::vector<TradeVariant> trade_variants(bool quick, const Scene& base) {
  std::vector<TradeVariant> v;
  v.push_back({kReference, "reference", "accurate", {}});
  auto add = [&](const std::string& name, const std::string& lever, const std::string& label,
                 std::vector<std::pair<std::string, std::string>> sets) {
    v.push_back({name, lever, label, std::move(sets)});
  };
  if (quick) {
    add("E=0.01", "stiffness E x", "0.01", {{"numerics.stiffness_scale", "0.01"}});
    add("dt=0.35", "time step (x t_R)", "0.35", {{"numerics.dt_fraction", "0.35"}});
    add("frozen=4", "frozen far field (awake within, d_i)", "4", {{"numerics.frozen_far_field", "true"}});
    return v;
  }
  // in order of priority: the presets and the levers they use first, then the step halved (the
  // reference's convergence), the expensive ones last
  add("preset=balanced", "presets", "balanced", {{"preset", "\"balanced\""}});
  add("preset=fast", "presets", "fast", {{"preset", "\"fast\""}});
  for (const char* e : {"0.1", "0.01"})
    add(std::string("E=") + e, "stiffness E x", e, {{"numerics.stiffness_scale", e}});
  add("dt=0.1", "time step (x t_R)", "0.1", {{"numerics.dt_fraction", "0.1"}});
  for (const char* d : {"0.35", "0.5"})
    add(std::string("dt=") + d, "time step (x t_R)", d, {{"numerics.dt_fraction", d}});
  add("E=0.001", "stiffness E x", "0.001", {{"numerics.stiffness_scale", "0.001"}});
  const bool given_bed = !base.bed_file.empty();
  if (!given_bed)  // other packings of the same protocol: the noise floor beyond release positions
    for (const char* b : {"2", "3"}) add(std::string("seed=") + b, "packing (bed seed)", b, {{"bed.seed", b}});
  for (const char* f : {"2", "4", "8"})
    add(std::string("frozen=") + f, "frozen far field (awake within, d_i)", f,
        {{"numerics.frozen_far_field", "true"}, {"numerics.freeze_distance", f}});
  add("law=linear", "linear spring-dashpot", "linear", {{"numerics.law", "\"linear\""}});
  for (const char* f : {"0.05", "0.1"})
    add(std::string("contact-rule=") + f, "contact-duration rule (x t_c)", f,
        {{"numerics.time_rule", "\"contact\""}, {"numerics.dt_fraction", f}});
  for (const char* s : {"0.0005", "0.002"}) add(std::string("skin=") + s, "Verlet skin (m)", s, {{"numerics.skin", s}});
  for (const char* s : {"1e-3", "1e-5"})
    add(std::string("settle=") + s, "settling criterion (m/s)", s, {{"settle.speed", s}});
  if (!given_bed) {  // half the width at the same depth; half and 1.5x the depth at the same width
    const std::string half = std::to_string(base.bed_count / 2), more = std::to_string(base.bed_count * 3 / 2);
    const std::string w = g(0.5 * base.bed_width, 6);
    add("width=" + w, "bed width (m)", w, {{"bed.width", w}, {"bed.count", half}});
    add("depth=" + half, "bed depth (particles)", half, {{"bed.count", half}});
    add("depth=" + more, "bed depth (particles)", more, {{"bed.count", more}});
  }
  add("frames=0.05", "output frame interval (s)", "0.05", {{"output.frame_interval", "0.05"}});
  add("frames=0.001", "output frame interval (s)", "0.001", {{"output.frame_interval", "0.001"}});
  add("dt=0.05", "time step (x t_R)", "0.05", {{"numerics.dt_fraction", "0.05"}});
  return v;
}

namespace {

struct Moments {
  double mean = 0, sd = 0;  // sd: the sample standard deviation (n - 1); 0 for one value
  int n = 0;
};

Moments moments(const std::vector<double>& v) {
  Moments m;
  m.n = static_cast<int>(v.size());
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= m.n;
  if (m.n > 1) {
    double var = 0;
    for (double x : v) var += (x - m.mean) * (x - m.mean);
    m.sd = std::sqrt(var / (m.n - 1));
  }
  return m;
}

template <class F>
Moments moments_of(const std::vector<const TradeCase*>& e, F f) {
  std::vector<double> v;
  for (const TradeCase* c : e) v.push_back(f(*c));
  return moments(v);
}

// the most common regime among the members (ties: the first met), and how many members have it
std::string majority(const std::vector<const TradeCase*>& e) {
  std::map<std::string, int> n;
  std::string best;
  for (const TradeCase* c : e)
    if (++n[c->regime] > (best.empty() ? 0 : n[best])) best = c->regime;
  return best;
}

}  // namespace

std::vector<TradeRow> trade_rows(const std::vector<TradeVariant>& variants, const std::vector<TradeCase>& cases) {
  using Key = std::pair<std::string, std::string>;  // zeta, psi
  auto ensembles = [&](const std::string& variant) {
    std::vector<std::pair<Key, std::vector<const TradeCase*>>> out;  // in the order the cases appear
    for (const TradeCase& c : cases) {
      if (c.variant != variant || c.status != "finished") continue;
      const Key k{c.zeta, c.psi};
      auto it = std::find_if(out.begin(), out.end(), [&](const auto& e) { return e.first == k; });
      if (it == out.end()) it = out.insert(out.end(), {k, {}});
      it->second.push_back(&c);
    }
    return out;
  };
  const auto ref = ensembles(kReference);
  std::vector<TradeRow> rows;
  for (const TradeVariant& v : variants)
    for (const auto& [key, e] : ensembles(v.name)) {
      const auto it = std::find_if(ref.begin(), ref.end(), [&k = key](const auto& r) { return r.first == k; });
      if (it == ref.end()) continue;
      const auto& r = it->second;
      TradeRow row;
      row.variant = v.name, row.lever = v.lever, row.label = v.label, row.zeta = key.first, row.psi = key.second;
      row.n = static_cast<int>(e.size()), row.n_ref = static_cast<int>(r.size());
      row.regime = majority(e), row.ref_regime = majority(r);
      row.same_regime = row.regime == row.ref_regime;
      for (const TradeCase* c : e) row.regime_agree += c->regime == row.ref_regime;
      const auto cost = [](const TradeCase& c) { return c.steps * c.particles; };
      row.cost_steps = moments_of(e, cost).mean / std::max(1.0, moments_of(r, cost).mean);
      const auto wall = [](const TradeCase& c) { return c.wall; };
      row.cost_wall = moments_of(e, wall).mean / std::max(1e-9, moments_of(r, wall).mean);
      auto rel = [](double a, double b) { return b != 0 ? (a - b) / b : 0.0; };
      const Moments zv = moments_of(e, [](const TradeCase& c) { return c.z_max; });
      const Moments zr = moments_of(r, [](const TradeCase& c) { return c.z_max; });
      row.err_zmax = rel(zv.mean, zr.mean);
      if (zr.mean != 0) {
        row.se_zmax = std::sqrt(zv.sd * zv.sd / zv.n + zr.sd * zr.sd / zr.n) / zr.mean;
        row.noise_zmax = zr.sd / zr.mean;
      }
      row.err_vpeak = rel(moments_of(e, [](const TradeCase& c) { return c.v_peak; }).mean,
                          moments_of(r, [](const TradeCase& c) { return c.v_peak; }).mean);
      row.err_stop = rel(moments_of(e, [](const TradeCase& c) { return c.stop_time; }).mean,
                         moments_of(r, [](const TradeCase& c) { return c.stop_time; }).mean);
      std::vector<double> vtv, vtr;  // v_t over the members that have one
      for (const TradeCase* c : e)
        if (c->v_terminal > 0) vtv.push_back(c->v_terminal);
      for (const TradeCase* c : r)
        if (c->v_terminal > 0) vtr.push_back(c->v_terminal);
      row.has_vt = !vtv.empty() && !vtr.empty();
      if (row.has_vt) row.err_vt = rel(moments(vtv).mean, moments(vtr).mean);
      rows.push_back(row);
    }
  return rows;
}

std::string trade_markdown(const std::vector<TradeRow>& rows) {
  std::ostringstream os;
  os << "| variant | zeta, psi | runs | cost: particle-steps | cost: wall | Z_max | +- SE | resolved | "
        "single-run scatter | peak speed | v_t | stop time | regime |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const TradeRow& r : rows) {
    const std::string resolved = r.variant == kReference ? "-"
                                 : r.se_zmax > 0 ? (std::abs(r.err_zmax) > 2 * r.se_zmax ? "yes" : "no (< 2 SE)")
                                                 : "single runs";
    const std::string regime = r.same_regime ? "same (" + r.regime +
                                                   (r.regime_agree < r.n ? ", " + std::to_string(r.regime_agree) +
                                                                               " of " + std::to_string(r.n) + " members"
                                                                         : "") +
                                                   ")"
                                             : r.regime + " (ref " + r.ref_regime + ")";
    os << "| " << r.variant << " | " << r.zeta << ", " << r.psi << " | " << r.n << " / " << r.n_ref << " | "
       << g(r.cost_steps, 3) << " | " << g(r.cost_wall, 3) << " | " << pct(r.err_zmax) << " | "
       << (r.se_zmax > 0 ? pct(r.se_zmax).substr(1) : std::string("-")) << " | " << resolved << " | "
       << (r.noise_zmax > 0 ? pct(r.noise_zmax).substr(1) : std::string("-")) << " | " << pct(r.err_vpeak) << " | "
       << (r.has_vt ? pct(r.err_vt) : std::string("-")) << " | " << pct(r.err_stop) << " | " << regime << " |\n";
  }
  return os.str();
}

namespace {

std::vector<TradeCase> read_cases(const fs::path& dir, const TradeVariant& v, double particles) {
  std::vector<TradeCase> out;
  std::ifstream in(dir / "sweep.csv");
  if (!in) return out;
  std::string line;
  if (!std::getline(in, line)) return out;
  const auto head = csv_line(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  auto need = [&](const char* name) {
    if (!col.count(name)) throw StateFileError((dir / "sweep.csv").string(), std::string("has no column ") + name);
    return col[name];
  };
  const std::size_t cz = col.count("intruder.zeta") ? col["intruder.zeta"] : head.size();
  const std::size_t cm = col.count("intruder.offset") ? col["intruder.offset"] : head.size();
  const std::size_t cp = need("intruder.psi"), creg = need("regime"), czm = need("z_max_m"), cvp = need("v_peak_m_s"),
                    cvt = need("v_terminal_m_s"), cst = need("stop_time_s"), csteps = need("steps"),
                    cwall = need("wall_s"), cstat = need("status");
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = csv_line(line);
    if (f.size() < head.size()) throw StateFileError((dir / "sweep.csv").string(), "a row is short: " + line);
    TradeCase c;
    c.variant = v.name;
    c.zeta = cz < f.size() ? f[cz] : "-";
    c.member = cm < f.size() ? f[cm] : "";
    c.psi = f[cp];
    c.regime = f[creg];
    c.status = f[cstat];
    c.z_max = num(f[czm], 0);
    c.v_peak = num(f[cvp], 0);
    c.v_terminal = num(f[cvt], -1);
    c.stop_time = num(f[cst], 0);
    c.steps = num(f[csteps], 0);
    c.wall = num(f[cwall], 0);
    c.particles = particles;
    out.push_back(c);
  }
  return out;
}

// per lever: one point per variant, x = median particle-step cost, y = worst |Z_max error| (%), with
// a bar of +-1 standard error at that case (ensembles), and the reference's largest single-run scatter
std::vector<Axes> pareto_panels(const std::vector<TradeVariant>& variants, const std::vector<TradeRow>& rows) {
  Axes a;
  a.title = "speed/accuracy trade: cost vs the worst Z_max error over the cases (bars: +-1 standard error)";
  a.xlabel = "cost relative to the reference (particle-steps, log)";
  a.ylabel = "worst |Z_max error| (%)";
  a.x_log10 = true;
  std::vector<std::string> levers;
  for (const auto& v : variants)
    if (std::find(levers.begin(), levers.end(), v.lever) == levers.end()) levers.push_back(v.lever);
  int color = 0;
  std::vector<Series> bars;
  for (const std::string& lever : levers) {
    Series s;
    s.label = lever;
    s.markers = true;
    s.color = color++;
    for (const auto& v : variants) {
      if (v.lever != lever) continue;
      std::vector<double> cost;
      double worst = -1, se = 0;
      for (const auto& r : rows)
        if (r.variant == v.name) {
          cost.push_back(r.cost_steps);
          if (std::abs(r.err_zmax) > worst) worst = std::abs(r.err_zmax), se = r.se_zmax;
        }
      if (cost.empty()) continue;
      std::sort(cost.begin(), cost.end());
      const double x = std::log10(std::max(1e-6, cost[cost.size() / 2]));
      s.x.push_back(x);
      s.y.push_back(100 * worst);
      if (se > 0) {
        Series b{"", {x, x}, {100 * std::max(0.0, worst - se), 100 * (worst + se)}};
        b.color = s.color;
        bars.push_back(std::move(b));
      }
    }
    if (!s.x.empty()) a.series.push_back(s);
  }
  double noise = 0;
  for (const auto& r : rows)
    if (r.variant == kReference) noise = std::max(noise, r.noise_zmax);
  if (noise > 0 && !a.series.empty()) {  // the noise floor across the plot
    double lo = 1e300, hi = -1e300;
    for (const auto& s : a.series)
      for (double x : s.x) lo = std::min(lo, x), hi = std::max(hi, x);
    Series f{"reference single-run scatter (largest over the cases)", {lo, hi}, {100 * noise, 100 * noise}};
    f.color = color;
    a.series.push_back(std::move(f));
  }
  for (auto& b : bars) a.series.push_back(std::move(b));
  return {a};
}

}  // namespace

int cmd_trade(const TradeOptions& o) {
  Scene base = o.scene.empty() ? quick_scene() : load_scene(o.scene);
  validate_scene(base, o.scene.empty() ? "built-in quick scene" : o.scene);
  const fs::path dir =
      o.outdir.empty() ? fs::path("trade") / (o.quick ? base.name + "-quick" : base.name) : fs::path(o.outdir);
  const std::string base_path = o.scene.empty() ? "" : fs::absolute(o.scene).lexically_normal().string();
  if (o.members < 0 || o.members > 9)
    throw ParameterError("--members " + std::to_string(o.members) + ": allowed 1 to 9 (0: 3, 1 with --quick)");
  if (!(o.member_spacing >= 0) || !std::isfinite(o.member_spacing))
    throw ParameterError("--member-spacing " + g(o.member_spacing) + ": allowed a length >= 0 m (0: 2 bed diameters)");
  const int members = o.members > 0 ? o.members : o.quick ? 1 : 3;
  const double spacing = o.member_spacing > 0 ? o.member_spacing : 2 * base.bed_diameter;
  const Study st = study(o.quick, members, spacing);
  std::vector<TradeVariant> variants = trade_variants(o.quick, base);
  for (const std::string& name : o.only)
    if (std::none_of(variants.begin(), variants.end(), [&](const TradeVariant& v) { return v.name == name; })) {
      std::string list;
      for (const auto& v : variants) list += (list.empty() ? "" : ", ") + v.name;
      throw ParameterError("--only: no variant '" + name + "'; the variants are: " + list);
    }
  // every variant's scene is checked before anything runs (a bad key is refused, nothing written)
  std::map<std::string, double> particles;
  for (const TradeVariant& v : variants) {
    Scene s = base;
    for (const auto& [k, val] : st.sets) apply_setting(s, k + "=" + set_text(val));
    for (const auto& [k, val] : v.sets) apply_setting(s, k + "=" + set_text(val));
    if (members > 1)  // the outermost release position must fit the narrowest case's bed
      apply_setting(s, "intruder.offset=" + g((members / 2) * spacing, 6));
    validate_scene(s, "trade variant " + v.name);
    particles[v.name] = s.bed_count + 1.0;
  }
  fs::create_directories(dir / "specs");
  auto selected = [&](const TradeVariant& v) {
    return o.only.empty() || v.name == kReference || std::find(o.only.begin(), o.only.end(), v.name) != o.only.end();
  };

  auto rebuild = [&]() {
    std::vector<TradeCase> cases;
    for (const TradeVariant& v : variants) {
      auto c = read_cases(dir / v.name, v, particles[v.name]);
      cases.insert(cases.end(), c.begin(), c.end());
    }
    const auto rows = trade_rows(variants, cases);
    std::ostringstream csv;
    csv << "variant,lever,value,zeta,psi,cost_particle_steps,cost_wall,err_z_max,err_v_peak,err_v_terminal,"
           "err_stop_time,regime,reference_regime,same_regime,runs,reference_runs,se_z_max,reference_scatter_z_max\n";
    for (const auto& r : rows)
      csv << r.variant << ",\"" << r.lever << "\"," << r.label << "," << r.zeta << "," << r.psi << ","
          << g(r.cost_steps, 6) << "," << g(r.cost_wall, 6) << "," << g(r.err_zmax, 6) << "," << g(r.err_vpeak, 6)
          << "," << (r.has_vt ? g(r.err_vt, 6) : "") << "," << g(r.err_stop, 6) << "," << r.regime << ","
          << r.ref_regime << "," << (r.same_regime ? 1 : 0) << "," << r.n << "," << r.n_ref << "," << g(r.se_zmax, 6)
          << "," << g(r.noise_zmax, 6) << "\n";
    write_atomic(dir / "trade.csv", csv.str());
    write_atomic(dir / "trade.md", trade_markdown(rows));
    return rows;
  };

  int status = 0;
  for (const TradeVariant& v : variants) {
    if (!selected(v)) continue;
    const fs::path spec = dir / "specs" / (v.name + ".toml");
    const std::string text = spec_text(v, st, base_path, o.quick);
    if (fs::exists(spec) && slurp(spec) != text)
      throw ParameterError(spec.string() + " differs from this study's variant '" + v.name +
                           "' (another quicksand or another scene made it); use another -o folder");
    if (!fs::exists(spec)) write_atomic(spec, text);
    if (!o.quiet) std::printf("trade: variant %s (%s = %s)\n", v.name.c_str(), v.lever.c_str(), v.label.c_str());
    std::fflush(stdout);
    SweepOptions so;
    so.file = spec.string();
    so.outdir = (dir / v.name).string();
    so.jobs = o.jobs;
    so.retry_failed = o.retry_failed;
    so.quiet = o.quiet;
    const int rc = cmd_sweep(so);
    rebuild();
    if (rc == 130 || rc == 143 || rc == 2) return rc;
    if (rc != 0) status = 1;
  }
  const auto rows = rebuild();
  std::printf("trade: %zu rows in %s and %s\n", rows.size(), (dir / "trade.csv").string().c_str(),
              (dir / "trade.md").string().c_str());
  if (!o.no_plot && !rows.empty()) {
    if (!kWithGl) throw ParameterError("the Pareto plot needs GL (-DQS_WITH_GL=OFF build): pass --no-plot");
    const fs::path png = dir / "pareto.png";
    const fs::path tmp = dir / "pareto.tmp.png";
    write_plot_png(pareto_panels(variants, rows), tmp.string(), o.gl, 1400, 800, "quicksand trade");
    fs::rename(tmp, png);
    std::printf("wrote %s\n", png.string().c_str());
  }
  return status;
}

}  // namespace qs
