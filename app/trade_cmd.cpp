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

Study study(bool quick) {
  if (quick) return {{{"intruder.psi", "[20]"}}, {{"render.enabled", "false"}}};
  return {{{"intruder.zeta", "[2, 3.5]"}, {"intruder.psi", "[35, 100]"}},
          {{"run.max_time", "1.0"}, {"render.enabled", "false"}}};
}

std::string spec_text(const TradeVariant& v, const Study& st, const std::string& base, bool quick) {
  std::string t = "# quicksand trade: ";
  if (v.name == kReference)
    t += quick ? "the reference (the accurate numerics), quick study"
               : "the reference (the accurate numerics) on the three cases (and zeta = 2, psi = 100)";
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

std::vector<TradeVariant> trade_variants(bool quick) {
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
  // in order of priority: the presets and the levers they use first, the expensive ones last
  add("preset=fast", "presets", "fast", {{"preset", "\"fast\""}});
  add("preset=balanced", "presets", "balanced", {{"preset", "\"balanced\""}});
  // the noise floors: the same packing with a perturbation far below any lever (the step 0.1 %
  // longer: the outcome's chaotic scatter), and other packings of the same protocol
  add("chaos", "noise floor: step x 1.001", "0.2002", {{"numerics.dt_fraction", "0.2002"}});
  for (const char* b : {"2", "3"}) add(std::string("seed=") + b, "packing (bed seed)", b, {{"bed.seed", b}});
  for (const char* e : {"0.1", "0.01", "0.001"})
    add(std::string("E=") + e, "stiffness E x", e, {{"numerics.stiffness_scale", e}});
  for (const char* d : {"0.35", "0.5", "0.1"})
    add(std::string("dt=") + d, "time step (x t_R)", d, {{"numerics.dt_fraction", d}});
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
  add("width=0.06", "bed width (m)", "0.06", {{"bed.width", "0.06"}, {"bed.count", "600"}});
  add("width=0.12", "bed width (m)", "0.12", {{"bed.width", "0.12"}, {"bed.count", "1200"}});
  add("depth=600", "bed depth (particles)", "600", {{"bed.count", "600"}});
  add("depth=1200", "bed depth (particles)", "1200", {{"bed.count", "1200"}});
  add("frames=0.05", "output frame interval (s)", "0.05", {{"output.frame_interval", "0.05"}});
  add("frames=0.001", "output frame interval (s)", "0.001", {{"output.frame_interval", "0.001"}});
  add("dt=0.05", "time step (x t_R)", "0.05", {{"numerics.dt_fraction", "0.05"}});
  return v;
}

std::vector<TradeRow> trade_rows(const std::vector<TradeVariant>& variants, const std::vector<TradeCase>& cases) {
  std::map<std::pair<std::string, std::string>, const TradeCase*> ref;
  for (const TradeCase& c : cases)
    if (c.variant == kReference && c.status == "finished") ref[{c.zeta, c.psi}] = &c;
  std::vector<TradeRow> rows;
  for (const TradeVariant& v : variants)
    for (const TradeCase& c : cases) {
      if (c.variant != v.name || c.status != "finished") continue;
      const auto it = ref.find({c.zeta, c.psi});
      if (it == ref.end()) continue;
      const TradeCase& r = *it->second;
      TradeRow row;
      row.variant = v.name, row.lever = v.lever, row.label = v.label, row.zeta = c.zeta, row.psi = c.psi;
      row.regime = c.regime, row.ref_regime = r.regime;
      row.same_regime = c.regime == r.regime;
      row.cost_steps = (c.steps * c.particles) / std::max(1.0, r.steps * r.particles);
      row.cost_wall = c.wall / std::max(1e-9, r.wall);
      auto rel = [](double a, double b) { return b != 0 ? (a - b) / b : 0.0; };
      row.err_zmax = rel(c.z_max, r.z_max);
      row.err_vpeak = rel(c.v_peak, r.v_peak);
      row.err_stop = rel(c.stop_time, r.stop_time);
      row.has_vt = c.v_terminal > 0 && r.v_terminal > 0;
      if (row.has_vt) row.err_vt = rel(c.v_terminal, r.v_terminal);
      rows.push_back(row);
    }
  return rows;
}

std::string trade_markdown(const std::vector<TradeRow>& rows) {
  std::ostringstream os;
  os << "| variant | zeta, psi | cost: particle-steps | cost: wall | Z_max | peak speed | v_t | stop time | regime |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const TradeRow& r : rows)
    os << "| " << r.variant << " | " << r.zeta << ", " << r.psi << " | " << g(r.cost_steps, 3) << " | "
       << g(r.cost_wall, 3) << " | " << pct(r.err_zmax) << " | " << pct(r.err_vpeak) << " | "
       << (r.has_vt ? pct(r.err_vt) : std::string("-")) << " | " << pct(r.err_stop) << " | "
       << (r.same_regime ? "same (" + r.regime + ")" : r.regime + " (ref " + r.ref_regime + ")") << " |\n";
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

// per lever: one point per variant, x = median particle-step cost, y = worst |Z_max error| (%)
std::vector<Axes> pareto_panels(const std::vector<TradeVariant>& variants, const std::vector<TradeRow>& rows) {
  Axes a;
  a.title = "speed/accuracy trade: cost vs the worst Z_max error over the cases";
  a.xlabel = "cost relative to the reference (particle-steps, log)";
  a.ylabel = "worst |Z_max error| (%)";
  a.x_log10 = true;
  std::vector<std::string> levers;
  for (const auto& v : variants)
    if (std::find(levers.begin(), levers.end(), v.lever) == levers.end()) levers.push_back(v.lever);
  int color = 0;
  for (const std::string& lever : levers) {
    Series s;
    s.label = lever;
    s.markers = true;
    s.color = color++;
    for (const auto& v : variants) {
      if (v.lever != lever) continue;
      std::vector<double> cost;
      double worst = 0;
      for (const auto& r : rows)
        if (r.variant == v.name) {
          cost.push_back(r.cost_steps);
          worst = std::max(worst, std::abs(r.err_zmax));
        }
      if (cost.empty()) continue;
      std::sort(cost.begin(), cost.end());
      s.x.push_back(std::log10(std::max(1e-6, cost[cost.size() / 2])));
      s.y.push_back(100 * worst);
    }
    if (!s.x.empty()) a.series.push_back(s);
  }
  return {a};
}

}  // namespace

int cmd_trade(const TradeOptions& o) {
  Scene base = o.scene.empty() ? quick_scene() : load_scene(o.scene);
  validate_scene(base, o.scene.empty() ? "built-in quick scene" : o.scene);
  const fs::path dir =
      o.outdir.empty() ? fs::path("trade") / (o.quick ? base.name + "-quick" : base.name) : fs::path(o.outdir);
  const std::string base_path = o.scene.empty() ? "" : fs::absolute(o.scene).lexically_normal().string();
  const Study st = study(o.quick);
  std::vector<TradeVariant> variants = trade_variants(o.quick);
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
           "err_stop_time,regime,reference_regime,same_regime\n";
    for (const auto& r : rows)
      csv << r.variant << ",\"" << r.lever << "\"," << r.label << "," << r.zeta << "," << r.psi << ","
          << g(r.cost_steps, 6) << "," << g(r.cost_wall, 6) << "," << g(r.err_zmax, 6) << "," << g(r.err_vpeak, 6)
          << "," << (r.has_vt ? g(r.err_vt, 6) : "") << "," << g(r.err_stop, 6) << "," << r.regime << ","
          << r.ref_regime << "," << (r.same_regime ? 1 : 0) << "\n";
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
