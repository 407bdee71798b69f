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
#include "app/trade_table.h"
#include "render/gl_build.h"
#include "sim/core.h"

namespace qs {

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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
    for (int k = 1; k < members; ++k) list += ", " + trade_g((k % 2 ? -1 : 1) * ((k + 1) / 2) * spacing, 6);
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
  if (v.name == kTradeReference)
    t += quick ? "the reference (the accurate numerics), quick study"
               : "the reference (the accurate numerics) on the three cases (and zeta = 2, psi = 100)";
  else
    t += v.lever + " = " + v.label;
  if (!st.axes.empty() && st.axes.front().first == "intruder.offset") t += " x the release positions";
  t += "\n";
  if (!base.empty()) t += "base = \"" + base + "\"\n";
  t += "[vary]\n";
  for (const auto& [k, l] : st.axes) {  // the study's axes, as the variant narrows them
    const auto n = std::find_if(v.axes.begin(), v.axes.end(), [&k = k](const auto& a) { return a.first == k; });
    t += k + " = " + (n != v.axes.end() ? n->second : l) + "\n";
  }
  t += "\n[set]\n";
  for (const auto& [k, val] : st.sets) t += k + " = " + val + "\n";
  for (const auto& [k, val] : v.sets) t += k + " = " + val + "\n";
  return t;
}

}  // namespace

std::string trade_spec_text(const TradeVariant& v, const std::string& base, bool quick, int members, double spacing) {
  return spec_text(v, study(quick, members, spacing), base, quick);
}

bool trade_spec_resumes(const std::string& existing, const std::string& text) {
  if (existing == text) return true;
  const std::string head = "# quicksand trade: ";
  const auto a = existing.find('\n'), b = text.find('\n');
  return existing.rfind(head, 0) == 0 && text.rfind(head, 0) == 0 && a != std::string::npos && b != std::string::npos &&
         existing.compare(a, std::string::npos, text, b, std::string::npos) == 0;
}

std::vector<TradeVariant> trade_variants(bool quick, const Scene& base) {
  std::vector<TradeVariant> v;
  v.push_back({kTradeReference, "reference", "accurate", {}});
  auto add = [&](const std::string& name, const std::string& lever, const std::string& label,
                 std::vector<std::pair<std::string, std::string>> sets) {
    v.push_back({name, lever, label, std::move(sets)});
  };
  if (quick) {
    add("E=0.01", "stiffness E x", "0.01", {{"numerics.stiffness_scale", "0.01"}});
    add("dt=0.35", "time step (x t_R)", "0.35", {{"numerics.dt_fraction", "0.35"}});
    add("frozen=4", "frozen far field (awake within, d_i)", "4", {{"numerics.frozen_far_field", "true"}});
    const std::string f = trade_g(0.5 * base.output_frame_interval, 6);  // half the scene's: more output
    add("frames=" + f, "output frame interval (s)", f, {{"output.frame_interval", f}});
    v.back().exact = true;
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
  // Narrowed variants run at fewer cases (every member): the levers that trade work, not physics
  // (the skin, the output intervals), the bracketing settings of a lever measured in full at one
  // setting (frozen 2 and 8 around 4), and the expensive step 0.05 t_R (4x the reference), where
  // the cheapest case, zeta = 2, psi = 35 (an eighth of the reference's particle-steps), or psi = 35
  // at both sizes, tells what the lever does for a fraction of the cost (docs/trade.md).
  const std::vector<std::pair<std::string, std::string>> cheapest = {{"intruder.zeta", "[2]"},
                                                                     {"intruder.psi", "[35]"}};
  const std::vector<std::pair<std::string, std::string>> psi35 = {{"intruder.psi", "[35]"}};
  for (const char* f : {"2", "4", "8"}) {
    add(std::string("frozen=") + f, "frozen far field (awake within, d_i)", f,
        {{"numerics.frozen_far_field", "true"}, {"numerics.freeze_distance", f}});
    if (std::string(f) != "4") v.back().axes = cheapest;
  }
  add("law=linear", "linear spring-dashpot", "linear", {{"numerics.law", "\"linear\""}});
  for (const char* f : {"0.05", "0.1"})
    add(std::string("contact-rule=") + f, "contact-duration rule (x t_c)", f,
        {{"numerics.time_rule", "\"contact\""}, {"numerics.dt_fraction", f}});
  for (const char* s : {"0.0005", "0.002"}) {
    add(std::string("skin=") + s, "Verlet skin (m)", s, {{"numerics.skin", s}});
    v.back().axes = cheapest;
  }
  for (const char* s : {"1e-3", "1e-5"}) {
    add(std::string("settle=") + s, "settling criterion (m/s)", s, {{"settle.speed", s}});
    v.back().axes = psi35;
  }
  if (!given_bed) {  // half the width at the same depth; half and 1.5x the depth at the same width
    const std::string half = std::to_string(base.bed_count / 2), more = std::to_string(base.bed_count * 3 / 2);
    const std::string w = trade_g(0.5 * base.bed_width, 6);
    add("width=" + w, "bed width (m)", w, {{"bed.width", w}, {"bed.count", half}});
    add("depth=" + half, "bed depth (particles)", half, {{"bed.count", half}});
    add("depth=" + more, "bed depth (particles)", more, {{"bed.count", more}});
  }
  // the frame interval changes what is written, not the stepping (the table checks the final state
  // hashes), so it is measured at the cheapest case alone, with every member
  for (const char* f : {"0.05", "0.001"}) {
    add(std::string("frames=") + f, "output frame interval (s)", f, {{"output.frame_interval", f}});
    v.back().axes = cheapest;
    v.back().exact = true;
  }
  add("dt=0.05", "time step (x t_R)", "0.05", {{"numerics.dt_fraction", "0.05"}});
  v.back().axes = cheapest;
  // appended after the first 8k study had started, so that its variants keep their order: the
  // re-equilibration at the run's density (base 0.2 s on the 8k bed) and the kinematics interval
  // (the arrest rule is decided on the samples)
  for (const char* r : {"0.05", "0.5"}) {
    add(std::string("reequil=") + r, "re-equilibration time (s)", r, {{"settle.reequilibrate_time", r}});
    v.back().axes = psi35;
  }
  // the stepping is the reference's; the samples decide the arrest and the regime: an arrest and
  // the floor case
  add("kinematics=0.001", "output kinematics interval (s)", "0.001", {{"output.kinematics_interval", "0.001"}});
  v.back().axes = {{"intruder.zeta", "[3.5]"}};
  // appended when dt = 0.5 t_R at the real stiffness came out within the release scatter at 0.36-0.43
  // of the cost: softening on top of that step, the candidates for a balanced preset within its 1/5
  // (the cost goes about as E^1/2 at a fixed fraction of t_R)
  for (const char* e : {"0.25", "0.5"})
    add(std::string("E=") + e + "_dt=0.5", "stiffness E x (step 0.5 t_R)", e,
        {{"numerics.stiffness_scale", e}, {"numerics.dt_fraction", "0.5"}});
  return v;
}
int cmd_trade(const TradeOptions& o) {
  Scene base = o.scene.empty() ? quick_scene() : load_scene(o.scene);
  validate_scene(base, o.scene.empty() ? "built-in quick scene" : o.scene);
  const fs::path dir =
      o.outdir.empty() ? fs::path("trade") / (o.quick ? base.name + "-quick" : base.name) : fs::path(o.outdir);
  const std::string base_path = o.scene.empty() ? "" : fs::absolute(o.scene).lexically_normal().string();
  if (o.jobs < 1) throw ParameterError("-j " + std::to_string(o.jobs) + ": allowed 1 or more cases at a time");
  if (o.threads < 0)
    throw ParameterError("--threads " + std::to_string(o.threads) +
                         ": allowed 1 or more (0: SLURM_CPUS_PER_TASK, else cores / cases at a time)");
  if (o.members < 0 || o.members > 9)
    throw ParameterError("--members " + std::to_string(o.members) + ": allowed 1 to 9 (0: 3, 1 with --quick)");
  if (!(o.member_spacing >= 0) || !std::isfinite(o.member_spacing))
    throw ParameterError("--member-spacing " + trade_g(o.member_spacing) +
                         ": allowed a length >= 0 m (0: 2 bed diameters)");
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
  // every variant's scene is checked before anything runs (a bad key is refused, nothing written),
  // and the cases it keeps: each narrowed axis is one of the study's, each value one of its values
  std::map<std::string, double> particles;
  for (TradeVariant& v : variants) {
    int runs = 1;
    for (const auto& [key, list] : st.axes) {
      const auto all = trade_list_items(list);
      const auto n = std::find_if(v.axes.begin(), v.axes.end(), [&k = key](const auto& a) { return a.first == k; });
      const auto kept = n == v.axes.end() ? all : trade_list_items(n->second);
      for (const std::string& x : kept)
        if (std::none_of(all.begin(), all.end(), [&](const std::string& y) { return trade_same_value(x, y); }))
          throw ParameterError("trade variant " + v.name + ": " + key + " = " + x + " is not one of the study's " +
                               list);
      runs *= static_cast<int>(kept.size());
    }
    for (const auto& [key, list] : v.axes)
      if (std::none_of(st.axes.begin(), st.axes.end(), [&k = key](const auto& a) { return a.first == k; }))
        throw ParameterError("trade variant " + v.name + ": narrows " + key + ", which the study does not vary");
    v.planned_runs = runs;
    Scene s = base;
    for (const auto& [k, val] : st.sets) apply_setting(s, k + "=" + set_text(val));
    for (const auto& [k, val] : v.sets) apply_setting(s, k + "=" + set_text(val));
    if (members > 1)  // the outermost release position must fit the narrowest case's bed
      apply_setting(s, "intruder.offset=" + trade_g((members / 2) * spacing, 6));
    validate_scene(s, "trade variant " + v.name);
    particles[v.name] = s.bed_count + 1.0;
  }
  fs::create_directories(dir / "specs");
  auto selected = [&](const TradeVariant& v) {
    return o.only.empty() || v.name == kTradeReference ||
           std::find(o.only.begin(), o.only.end(), v.name) != o.only.end();
  };

  auto rebuild = [&]() {
    std::vector<TradeCase> cases;
    for (const TradeVariant& v : variants) {
      auto c = read_trade_cases(dir / v.name, v, particles[v.name]);
      cases.insert(cases.end(), c.begin(), c.end());
    }
    const auto rows = trade_rows(variants, cases);
    write_text_file((dir / "trade.csv").string(), trade_csv(rows));
    write_text_file((dir / "trade.md").string(), trade_markdown(rows, variants, cases));
    return rows;
  };

  int status = 0;
  for (const TradeVariant& v : variants) {
    if (!selected(v)) continue;
    const fs::path spec = dir / "specs" / (v.name + ".toml");
    const std::string text = trade_spec_text(v, base_path, o.quick, members, spacing);
    if (fs::exists(spec) && !trade_spec_resumes(slurp(spec), text))  // an existing spec is kept as it is
      throw ParameterError(spec.string() + " differs from this study's variant '" + v.name +
                           "' (another quicksand, another scene or another --members made it, or this quicksand "
                           "runs the variant at other cases: docs/trade.md); use another -o folder");
    if (!fs::exists(spec)) write_text_file(spec.string(), text);
    if (!o.quiet) std::printf("trade: variant %s (%s = %s)\n", v.name.c_str(), v.lever.c_str(), v.label.c_str());
    std::fflush(stdout);
    SweepOptions so;
    so.file = spec.string();
    so.outdir = (dir / v.name).string();
    so.jobs = o.jobs;
    so.threads = o.threads;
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
    const fs::path png = dir / "pareto.png";  // written whole (a temporary of its own, renamed)
    write_plot_png(pareto_panels(variants, rows), png.string(), o.gl, 1400, 800, "quicksand trade");
    std::printf("wrote %s\n", png.string().c_str());
  }
  return status;
}

}  // namespace qs
