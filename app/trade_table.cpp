// `quicksand trade`'s table (app/trade_cmd.h, trade_table.h): the sweeps' CSV rows read back
// (read_trade_cases), the rows against the reference (trade_rows), and what is written from them:
// trade.md (trade_markdown), trade.csv (trade_csv) and the Pareto plot's panels (pareto_panels).
// Apart from trade_cmd.cpp, which runs the variants, because the table is a pure function of the
// finished cases and is tested as one.

#include "app/trade_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "app/binio.h"
#include "app/csv.h"
#include "app/sweep_folder.h"
#include "sim/core.h"

namespace qs {

namespace fs = std::filesystem;

namespace {

double num(const std::string& s, double fallback) {
  if (s.empty()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v) ? v : fallback;
}

std::string pct(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%+.1f %%", 100 * v);
  return b;
}

}  // namespace

std::string trade_g(double v, int digits) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::vector<std::string> trade_list_items(const std::string& list) {
  std::vector<std::string> out;
  std::string item;
  for (char ch : list + ",") {
    if (ch == ',' || ch == ']') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else if (ch != '[' && ch != ' ' && ch != '\t' && ch != '"') {
      item += ch;
    }
  }
  return out;
}

bool trade_same_value(const std::string& a, const std::string& b) {
  const double x = num(a, std::nan("")), y = num(b, std::nan(""));  // num: the table's number reader
  if (!std::isnan(x) && !std::isnan(y)) return x == y;
  return a == b;
}

bool trade_planned(const TradeVariant& v, const std::string& zeta, const std::string& psi) {
  const auto in_list = [](const std::string& list, const std::string& value) {
    const auto items = trade_list_items(list);
    return std::any_of(items.begin(), items.end(), [&](const std::string& i) { return trade_same_value(i, value); });
  };
  for (const auto& [key, list] : v.axes) {
    if (key == "intruder.zeta" && !in_list(list, zeta)) return false;
    if (key == "intruder.psi" && !in_list(list, psi)) return false;
  }
  return true;
}

namespace {

// the runs variant `name` plans: as the study set it, else the reference's finished runs at the
// cases it runs (all of them when the variant is not in `variants`)
int planned_runs(const std::string& name, const std::vector<TradeVariant>& variants,
                 const std::vector<TradeRow>& rows) {
  const auto v = std::find_if(variants.begin(), variants.end(), [&](const TradeVariant& x) { return x.name == name; });
  if (v != variants.end() && v->planned_runs > 0) return v->planned_runs;
  int n = 0;
  for (const TradeRow& r : rows)
    if (r.variant == kTradeReference && (v == variants.end() || trade_planned(*v, r.zeta, r.psi))) n += r.n;
  return n;
}

}  // namespace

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
  const auto ref = ensembles(kTradeReference);
  std::vector<TradeRow> rows;
  for (const TradeVariant& v : variants)
    for (const auto& [key, e] : ensembles(v.name)) {
      const auto it = std::find_if(ref.begin(), ref.end(), [&k = key](const auto& r) { return r.first == k; });
      if (it == ref.end()) continue;
      const auto& r_all = it->second;
      // the reference's members that the variant has (a variant still running has the first
      // release positions only): the errors compare the same positions; all of them if none match
      std::vector<const TradeCase*> r;
      for (const TradeCase* c : r_all)
        if (std::any_of(e.begin(), e.end(), [&](const TradeCase* x) { return x->member == c->member; })) r.push_back(c);
      if (r.empty()) r = r_all;
      TradeRow row;
      row.variant = v.name, row.lever = v.lever, row.label = v.label, row.zeta = key.first, row.psi = key.second;
      row.n = static_cast<int>(e.size()), row.n_ref = static_cast<int>(r_all.size());
      row.regime = majority(e), row.ref_regime = majority(r);
      row.same_regime = row.regime == row.ref_regime;
      for (const TradeCase* c : e) row.regime_agree += c->regime == row.ref_regime;
      row.exact = v.exact;
      if (v.exact)
        for (const TradeCase* c : e) {
          const auto same =
              std::find_if(r.begin(), r.end(), [&](const TradeCase* x) { return x->member == c->member; });
          if (same == r.end() || c->state_hash.empty() || (*same)->state_hash.empty()) continue;
          ++row.hash_checked;
          row.hash_equal += c->state_hash == (*same)->state_hash;
        }
      const auto cost = [](const TradeCase& c) { return c.steps * c.particles; };
      row.cost_steps = moments_of(e, cost).mean / std::max(1.0, moments_of(r, cost).mean);
      const auto wall = [](const TradeCase& c) { return c.wall; };
      row.cost_wall = moments_of(e, wall).mean / std::max(1e-9, moments_of(r, wall).mean);
      auto rel = [](double a, double b) { return b != 0 ? (a - b) / b : 0.0; };
      const Moments zv = moments_of(e, [](const TradeCase& c) { return c.z_max; });
      const Moments zr = moments_of(r, [](const TradeCase& c) { return c.z_max; });
      const Moments za = moments_of(r_all, [](const TradeCase& c) { return c.z_max; });
      row.err_zmax = rel(zv.mean, zr.mean);
      if (zr.mean != 0 && za.mean != 0) {
        // a side with one run takes the whole reference ensemble's sd as its single-run scatter
        const double sv = zv.n > 1 ? zv.sd : za.sd, sr = zr.n > 1 ? zr.sd : za.sd;
        if (v.name != kTradeReference)  // the reference against itself: no difference to have an error
          row.se_zmax = std::sqrt(sv * sv / zv.n + sr * sr / zr.n) / zr.mean;
        row.noise_zmax = za.sd / za.mean;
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

std::string trade_markdown(const std::vector<TradeRow>& rows, const std::vector<TradeVariant>& variants,
                           const std::vector<TradeCase>& cases) {
  std::ostringstream os;
  os << "| variant | zeta, psi | runs | cost: particle-steps | cost: wall | Z_max | +- SE | resolved | "
        "single-run scatter | peak speed | v_t | stop time | regime |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const TradeRow& r : rows) {
    const std::string resolved = r.variant == kTradeReference ? "-"
                                 : r.se_zmax > 0 ? (std::abs(r.err_zmax) > 2 * r.se_zmax ? "yes" : "no (< 2 SE)")
                                                 : "single runs";
    const std::string regime = r.same_regime ? "same (" + r.regime +
                                                   (r.regime_agree < r.n ? ", " + std::to_string(r.regime_agree) +
                                                                               " of " + std::to_string(r.n) + " members"
                                                                         : "") +
                                                   ")"
                                             : r.regime + " (ref " + r.ref_regime + ")";
    std::string exact;
    if (r.exact) {
      const std::string counts = std::to_string(r.hash_equal) + " of " + std::to_string(r.hash_checked) +
                                 " final state hashes equal" +
                                 (r.hash_checked < r.n ? "; " + std::to_string(r.n - r.hash_checked) + " of " +
                                                             std::to_string(r.n) + " runs had no hash to compare"
                                                       : "");
      exact = r.hash_checked == 0              ? "; exact: **not checked** (no state hashes to compare)"
              : r.hash_equal == r.hash_checked ? "; the reference's trajectory bit for bit (" + counts + ")"
                                               : "; **not** the reference's trajectory (" + counts + ")";
    }
    os << "| " << r.variant << " | " << r.zeta << ", " << r.psi << " | " << r.n << " / " << r.n_ref << " | "
       << trade_g(r.cost_steps, 3) << " | " << trade_g(r.cost_wall, 3) << " | " << pct(r.err_zmax) << " | "
       << (r.se_zmax > 0 ? pct(r.se_zmax).substr(1) : std::string("-")) << " | " << resolved << " | "
       << (r.noise_zmax > 0 ? pct(r.noise_zmax).substr(1) : std::string("-")) << " | " << pct(r.err_vpeak) << " | "
       << (r.has_vt ? pct(r.err_vt) : std::string("-")) << " | " << pct(r.err_stop) << " | " << regime << exact
       << " |\n";
  }
  // runs that ended failed, per variant and case in the order they come: in no row above
  struct Failed {
    std::string variant, zeta, psi, reason;
    int n = 0, of = 0;
  };
  std::vector<Failed> failed;
  for (const TradeCase& c : cases) {
    if (c.status != "failed") continue;
    auto it = std::find_if(failed.begin(), failed.end(), [&](const Failed& f) {
      return f.variant == c.variant && f.zeta == c.zeta && f.psi == c.psi;
    });
    if (it == failed.end()) it = failed.insert(failed.end(), {c.variant, c.zeta, c.psi, c.reason});
    ++it->n;
  }
  for (Failed& f : failed)
    f.of = static_cast<int>(std::count_if(cases.begin(), cases.end(), [&](const TradeCase& c) {
      return c.variant == f.variant && c.zeta == f.zeta && c.psi == f.psi;
    }));
  if (!failed.empty()) {
    os << "\nFailed runs (the lever's numerics broke there; they are in no row above):\n";
    for (const Failed& f : failed)
      os << "- " << f.variant << " at zeta " << f.zeta << ", psi " << f.psi << ": " << f.n << " of " << f.of
         << " runs failed; the first: " << f.reason.substr(0, f.reason.find(';')) << "\n";
  }
  // variants with fewer ended runs (finished or failed) than they plan: their rows cover only what has run
  std::vector<std::pair<std::string, int>> runs;  // variant, finished runs, in the table's order
  for (const TradeRow& r : rows) {
    auto it = std::find_if(runs.begin(), runs.end(), [&](const auto& p) { return p.first == r.variant; });
    if (it == runs.end()) it = runs.insert(runs.end(), {r.variant, 0});
    it->second += r.n;
  }
  for (const Failed& f : failed) {
    auto it = std::find_if(runs.begin(), runs.end(), [&](const auto& p) { return p.first == f.variant; });
    if (it == runs.end()) it = runs.insert(runs.end(), {f.variant, 0});
    it->second += f.n;
  }
  std::string partial, none;
  for (const auto& [variant, n] : runs)
    if (const int planned = planned_runs(variant, variants, rows); n < planned)
      partial += (partial.empty() ? "" : ", ") + variant + " (" + std::to_string(n) + " of " + std::to_string(planned) +
                 " runs)";
  for (const TradeVariant& v : variants)
    if (std::none_of(runs.begin(), runs.end(), [&](const auto& p) { return p.first == v.name; }))
      none += (none.empty() ? "" : ", ") + v.name;
  if (!partial.empty())
    os << "\nNot finished yet (their rows cover the runs that have finished; failed runs count as ended): " << partial
       << ".\n";
  if (!none.empty()) os << "\nNo finished run to compare yet: " << none << ".\n";
  return os.str();
}

std::vector<TradeCase> read_trade_cases(const fs::path& dir, const TradeVariant& v, double particles) {
  std::vector<TradeCase> out;
  std::ifstream in(dir / "sweep.csv");
  if (!in) return out;
  std::string line;
  if (!std::getline(in, line)) return out;
  const auto head = split_csv_line(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  auto need = [&](const char* name) {
    if (!col.count(name)) throw StateFileError((dir / "sweep.csv").string(), std::string("has no column ") + name);
    return col[name];
  };
  const std::size_t cz = col.count("intruder.zeta") ? col["intruder.zeta"] : head.size();
  const std::size_t cm = col.count("intruder.offset") ? col["intruder.offset"] : head.size();
  const std::size_t cc = col.count("case") ? col["case"] : head.size();
  const std::size_t cp = need("intruder.psi"), creg = need("regime"), czm = need("z_max_m"), cvp = need("v_peak_m_s"),
                    cvt = need("v_terminal_m_s"), cst = need("stop_time_s"), csteps = need("steps"),
                    cwall = need("wall_s"), cstat = need("status");
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = split_csv_line(line);
    if (f.size() < head.size()) throw StateFileError((dir / "sweep.csv").string(), "a row is short: " + line);
    TradeCase c;
    c.variant = v.name;
    c.zeta = cz < f.size() ? f[cz] : "-";
    c.member = cm < f.size() ? f[cm] : "";
    c.psi = f[cp];
    c.regime = f[creg];
    c.status = f[cstat];
    if (col.count("reason") && col["reason"] < f.size()) c.reason = f[col["reason"]];
    c.z_max = num(f[czm], 0);
    c.v_peak = num(f[cvp], 0);
    c.v_terminal = num(f[cvt], -1);
    c.stop_time = num(f[cst], 0);
    c.steps = num(f[csteps], 0);
    c.wall = num(f[cwall], 0);
    c.particles = particles;
    if (cc < f.size() && !f[cc].empty()) {  // the hash from the case's record (sweep_folder.h)
      const auto rec = read_record(dir / ".sweep" / (f[cc] + ".result"));
      if (const auto h = rec.find("state_hash"); h != rec.end()) c.state_hash = h->second;
    }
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
  // the cases a narrowed variant keeps, for its label: "zeta = 2, psi = 35"
  const auto cases_of = [](const TradeVariant& v) {
    std::string t;
    for (const auto& [key, list] : v.axes) {
      std::string items;
      for (const std::string& i : trade_list_items(list)) items += (items.empty() ? "" : ", ") + i;
      t += (t.empty() ? "" : "; ") + key.substr(key.rfind('.') + 1) + " = " + items;
    }
    return t;
  };
  // Per lever: the variants complete at every case; those complete at the fewer cases they keep
  // (their label says which); and those with fewer finished runs than they plan, still running or
  // failed in part, drawn hollow (the worst over the cases they have). A lever takes the next
  // palette colour only when it draws something, so levers without runs yet leave no gap and the
  // first 10 drawn (the scatter line included) are told apart.
  int color = 0;
  std::vector<Series> bars, marks;
  for (const std::string& lever : levers) {
    Series s, narrowed, partial;
    s.label = lever;
    s.markers = narrowed.markers = partial.markers = partial.hollow = true;
    s.color = narrowed.color = partial.color = color;
    int partial_runs = 0, partial_of = 0;
    for (const auto& v : variants) {
      if (v.lever != lever) continue;
      std::vector<double> cost;
      double worst = -1, se = 0;
      int runs = 0;
      for (const auto& r : rows)
        if (r.variant == v.name) {
          cost.push_back(r.cost_steps);
          runs += r.n;
          if (std::abs(r.err_zmax) > worst) worst = std::abs(r.err_zmax), se = r.se_zmax;
        }
      if (cost.empty()) continue;
      std::sort(cost.begin(), cost.end());
      const double x = std::log10(std::max(1e-6, cost[cost.size() / 2]));
      const int planned = planned_runs(v.name, variants, rows);
      Series& into = runs < planned ? partial : v.axes.empty() ? s : narrowed;
      if (runs < planned) partial_runs += runs, partial_of += planned;
      if (&into == &narrowed && narrowed.label.empty()) narrowed.label = lever + ", at " + cases_of(v) + " only";
      into.x.push_back(x);
      into.y.push_back(100 * worst);
      into.point_labels.push_back(v.label);  // which setting of the lever: "0.5", "balanced"
      if (se > 0) {
        Series b{"", {x, x}, {100 * std::max(0.0, worst - se), 100 * (worst + se)}};
        b.color = s.color;
        bars.push_back(std::move(b));
      }
    }
    if (!s.x.empty() || !narrowed.x.empty() || !partial.x.empty()) ++color;
    if (!s.x.empty()) marks.push_back(s);
    if (!narrowed.x.empty()) marks.push_back(narrowed);
    if (!partial.x.empty()) {
      partial.label =
          lever + ", partial: " + std::to_string(partial_runs) + " of " + std::to_string(partial_of) + " runs finished";
      marks.push_back(partial);
    }
  }
  // points at the same place (a preset and the lever value it is: fast, E x 0.01) share one
  // label on the first of them ("fast, 0.01": the presets come before the stiffness lever)
  for (std::size_t i = 0; i < marks.size(); ++i)
    for (std::size_t k = 0; k < marks[i].x.size(); ++k)
      for (std::size_t j = i; j < marks.size(); ++j)
        for (std::size_t l = j == i ? k + 1 : 0; l < marks[j].x.size(); ++l)
          if (marks[j].x[l] == marks[i].x[k] && marks[j].y[l] == marks[i].y[k] && !marks[j].point_labels[l].empty()) {
            marks[i].point_labels[k] += ", " + marks[j].point_labels[l];
            marks[j].point_labels[l].clear();
          }
  // the error bars first, so that the markers (hollow ones too) are drawn over them
  a.series = std::move(bars);
  for (auto& m : marks) a.series.push_back(std::move(m));
  double noise = 0;
  for (const auto& r : rows)
    if (r.variant == kTradeReference) noise = std::max(noise, r.noise_zmax);
  if (noise > 0 && a.series.size() > 0) {  // the noise floor across the plot
    double lo = 1e300, hi = -1e300;
    for (const auto& s : a.series)
      for (double x : s.x) lo = std::min(lo, x), hi = std::max(hi, x);
    Series f{"reference single-run scatter (largest over the cases)", {lo, hi}, {100 * noise, 100 * noise}};
    f.color = color;
    a.series.push_back(std::move(f));
  }
  return {a};
}

std::string trade_csv(const std::vector<TradeRow>& rows) {
  std::ostringstream csv;
  csv << "variant,lever,value,zeta,psi,cost_particle_steps,cost_wall,err_z_max,err_v_peak,err_v_terminal,"
         "err_stop_time,regime,reference_regime,same_regime,runs,reference_runs,se_z_max,reference_scatter_z_max,"
         "hashes_checked,hashes_equal\n";
  for (const auto& r : rows)
    csv << r.variant << ",\"" << r.lever << "\"," << r.label << "," << r.zeta << "," << r.psi << ","
        << trade_g(r.cost_steps, 6) << "," << trade_g(r.cost_wall, 6) << "," << trade_g(r.err_zmax, 6) << ","
        << trade_g(r.err_vpeak, 6) << "," << (r.has_vt ? trade_g(r.err_vt, 6) : "") << "," << trade_g(r.err_stop, 6)
        << "," << r.regime << "," << r.ref_regime << "," << (r.same_regime ? 1 : 0) << "," << r.n << "," << r.n_ref
        << "," << trade_g(r.se_zmax, 6) << "," << trade_g(r.noise_zmax, 6) << ","
        << (r.exact ? std::to_string(r.hash_checked) : "") << "," << (r.exact ? std::to_string(r.hash_equal) : "")
        << "\n";
  return csv.str();
}

}  // namespace qs
