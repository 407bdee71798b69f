#include "app/scene.h"

#include <toml++/toml.h>

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "render/render_options.h"
#include "sim/core.h"

namespace qs {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

/// render.color_range: "auto", or "[lo, hi]" / "lo,hi" with finite lo < hi.
std::array<double, 2> parse_color_range(const std::string& text) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (text == "auto") return {nan, nan};
  std::string t = text;
  for (char& c : t)
    if (c == '[' || c == ']' || c == ',') c = ' ';
  std::istringstream in(t);
  double lo = nan, hi = nan;
  std::string rest;
  if (!(in >> lo >> hi) || (in >> rest) || !std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    throw ParameterError("key 'render.color_range' = '" + text +
                         "': expected [lo, hi] with lo < hi (numbers in color_by's unit), or \"auto\"");
  return {lo, hi};
}

/// A key's value as text: the shortest form that reads back as the same double (full precision
/// in /parameters and in the scene.toml of --resume).
std::string exact(double v) {
  char b[32];
  auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw ParameterError(where.empty() ? what : where + ": " + what);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> d(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t prev = d[0];
    d[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cur = d[j];
      d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
      prev = cur;
    }
  }
  return d[b.size()];
}

const SceneKey* find_key(const std::string& key) {
  for (const SceneKey& k : scene_keys())
    if (k.key == key) return &k;
  return nullptr;
}

[[noreturn]] void unknown_key(const std::string& where, const std::string& key) {
  std::string best;
  std::size_t bd = 1000;
  for (const SceneKey& k : scene_keys()) {
    const std::size_t d = edit_distance(key, k.key);
    if (d < bd) {
      bd = d;
      best = k.key;
    }
  }
  bad(where, "unknown key '" + key + "'" + (bd <= 3 ? "; did you mean '" + best + "'?" : "") +
                 " (`quicksand keys` lists every key)");
}

// typed views of a KeyValue; the key is named in any error
double as_real(const std::string& key, const KeyValue& v) {
  if (auto* d = std::get_if<double>(&v)) return *d;
  if (auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  throw ParameterError("key '" + key + "': expected a number");
}
std::int64_t as_int(const std::string& key, const KeyValue& v) {
  if (auto* i = std::get_if<std::int64_t>(&v)) return *i;
  throw ParameterError("key '" + key + "': expected an integer");
}
bool as_bool(const std::string& key, const KeyValue& v) {
  if (auto* b = std::get_if<bool>(&v)) return *b;
  throw ParameterError("key '" + key + "': expected true or false");
}
std::string as_text(const std::string& key, const KeyValue& v) {
  if (auto* s = std::get_if<std::string>(&v)) return *s;
  throw ParameterError("key '" + key + "': expected a string");
}

/// What `keys` prints for a row: the description, the allowed range (with its unit), notes.
std::string compose_help(const std::string& what, const std::optional<Range>& r, const std::string& unit,
                         const std::string& note) {
  std::string h = what;
  if (r)
    h += " [" + r->text() + "]";
  else if (!unit.empty())
    h += " [" + unit + "]";
  if (!note.empty()) h += "; " + note;
  return h;
}

/// The optional parts of a row.
struct Extra {
  std::string note = {};   // e.g. "paper: 0.005"
  std::string unset = {};  // see SceneKey::unset
  std::function<std::string(const Scene&)> rule = nullptr;
  bool checked_by_sim = false;
};

std::string range_complaint(const std::string& key, double v, const std::string& allowed) {
  return "key '" + key + "' = " + num(v) + " is out of range; allowed: " + allowed;
}

std::vector<SceneKey> build_keys() {
  std::vector<SceneKey> k;
  auto row = [&](const std::string& key, SceneKey::Type type, const std::string& what, std::optional<Range> r,
                 const std::string& unit, std::function<void(Scene&, const KeyValue&)> set,
                 std::function<std::string(const Scene&)> get, std::function<double(const Scene&)> number, Extra x) {
    std::string note = x.note;
    if (!x.unset.empty()) note += (note.empty() ? "" : "; ") + std::string("unset: ") + x.unset;
    SceneKey s{key,
               type,
               compose_help(what, r, unit, note),
               std::move(set),
               std::move(get),
               r,
               std::move(number),
               x.checked_by_sim,
               x.unset,
               x.rule};
    k.push_back(std::move(s));
  };
  auto real = [&](const std::string& key, double Scene::*f, const std::string& what, std::optional<Range> r,
                  Extra x = {}) {
    row(
        key, SceneKey::real, what, r, r ? r->unit : "",
        [f, key](Scene& s, const KeyValue& v) { s.*f = as_real(key, v); }, [f](const Scene& s) { return exact(s.*f); },
        [f](const Scene& s) { return s.*f; }, std::move(x));
  };
  auto real_unit = [&](const std::string& key, double Scene::*f, const std::string& what, const std::string& unit,
                       Extra x) {
    row(
        key, SceneKey::real, what, std::nullopt, unit,
        [f, key](Scene& s, const KeyValue& v) { s.*f = as_real(key, v); }, [f](const Scene& s) { return exact(s.*f); },
        [f](const Scene& s) { return s.*f; }, std::move(x));
  };
  auto boolean = [&](const std::string& key, bool Scene::*f, const std::string& what, Extra x = {}) {
    row(
        key, SceneKey::boolean, what, std::nullopt, "",
        [f, key](Scene& s, const KeyValue& v) { s.*f = as_bool(key, v); },
        [f](const Scene& s) { return std::string(s.*f ? "true" : "false"); }, nullptr, std::move(x));
  };
  auto choice = [&](const std::string& key, std::string Scene::*f, std::vector<std::string> allowed,
                    const std::string& what, Extra x = {}) {
    row(
        key, SceneKey::text, what, std::nullopt, "",
        [f, key, allowed](Scene& s, const KeyValue& v) {
          const std::string t = as_text(key, v);
          std::string list;
          for (const auto& a : allowed) {
            if (t == a) {
              s.*f = t;
              return;
            }
            list += (list.empty() ? "" : ", ") + a;
          }
          throw ParameterError("key '" + key + "' = '" + t + "' is not allowed; allowed: " + list);
        },
        [f](const Scene& s) { return s.*f; }, nullptr, std::move(x));
  };
  auto text = [&](const std::string& key, std::string Scene::*f, const std::string& what, Extra x = {}) {
    row(
        key, SceneKey::text, what, std::nullopt, "", [f, key](Scene& s, const KeyValue& v) { s.*f = as_text(key, v); },
        [f](const Scene& s) { return s.*f; }, nullptr, std::move(x));
  };
  // integers: the range is checked when the key is set
  auto integer = [&](const std::string& key, auto field, std::int64_t lo, std::int64_t hi, const std::string& what,
                     Extra x = {}) {
    const std::string allowed = hi == std::numeric_limits<std::int64_t>::max()
                                    ? ">= " + std::to_string(lo)
                                    : std::to_string(lo) + " .. " + std::to_string(hi);
    const Range r = between(static_cast<double>(lo), true, static_cast<double>(hi), true);
    SceneKey s{
        key,
        SceneKey::integer,
        what + " [" + allowed + "]" + (x.note.empty() ? "" : "; " + x.note),
        [field, key, lo, hi, allowed](Scene& sc, const KeyValue& v) {
          const auto n = as_int(key, v);
          if (n < lo || n > hi)
            throw ParameterError("key '" + key + "' = " + std::to_string(n) + " is out of range; allowed: " + allowed);
          using V = std::remove_reference_t<decltype(sc.*field)>;
          sc.*field = static_cast<V>(n);
        },
        [field](const Scene& sc) { return std::to_string(sc.*field); },
        r,
        nullptr,
        false,
        {},
        x.rule};
    k.push_back(std::move(s));
  };
  auto material = [&](const std::string& prefix, Material Scene::*m, bool density) {
    auto field = [&](const char* name, double Material::*f, const std::string& what, const Range& r,
                     std::function<std::string(const Scene&)> rule = nullptr) {
      const std::string key = prefix + "." + name;
      row(
          key, SceneKey::real, what, r, r.unit,
          [m, f, key](Scene& s, const KeyValue& v) { (s.*m).*f = as_real(key, v); },
          [m, f](const Scene& s) { return exact((s.*m).*f); }, [m, f](const Scene& s) { return (s.*m).*f; },
          Extra{"", "", std::move(rule), true});
    };
    field("E", &Material::E, "Young's modulus", ranges::E);
    field("nu", &Material::nu, "Poisson ratio", ranges::nu);
    if (density) field("rho", &Material::rho, "density", ranges::rho);
    field("restitution", &Material::restitution, "coefficient of restitution", ranges::restitution);
    field("friction", &Material::friction, "sliding friction coefficient", ranges::friction);
    field("rolling_friction", &Material::rolling_friction, "rolling resistance coefficient (needs contact.rolling)",
          ranges::rolling_friction, [m](const Scene& s) {
            return !s.rolling && (s.*m).rolling_friction > 0
                       ? std::string("a rolling_friction > 0 needs contact.rolling = true")
                       : std::string();
          });
  };
  auto both = [](const std::string& a, const std::string& b, const std::string& why) {
    return [a, b, why](const Scene& s) {
      return s.explicitly_set.count(a) && s.explicitly_set.count(b)
                 ? "keys '" + a + "' and '" + b + "' are both given; " + why
                 : std::string();
    };
  };
  const Range positive_m = above(0, "", "m"), positive_s = above(0, "", "s"), positive_mps = above(0, "", "m/s");

  text("name", &Scene::name, "scene name (used for the output folder)",
       Extra{"", "", [](const Scene& s) {
               return s.name.empty() || s.name.find('/') != std::string::npos
                          ? "key 'name' = '" + s.name + "': a non-empty name without '/'"
                          : std::string();
             }});
  integer("bed.count", &Scene::bed_count, 1, 10000000, "number of bed particles",
          Extra{"paper: 24,000", "", [](const Scene& s) {
                  // the bed must be deeper than the floor zone the regime rule excludes (one d_p): its
                  // depth at the densest packing of discs (0.9) is a lower bound
                  const double depth_min = s.bed_count * std::numbers::pi * 0.25 * s.bed_diameter * s.bed_diameter *
                                           (1 + s.bed_spread * s.bed_spread / 3) / (0.9 * s.bed_width);
                  if (!(depth_min < 2 * s.bed_diameter)) return std::string();
                  return "keys 'bed.count' = " + std::to_string(s.bed_count) +
                         " and 'bed.width' = " + num(s.bed_width) + " make a bed about " + num(depth_min) +
                         " m deep; allowed: at least 2 bed.diameter (" + num(2 * s.bed_diameter) +
                         " m; the regime rule excludes the last d_p above the floor)";
                }});
  real("bed.diameter", &Scene::bed_diameter, "mean particle diameter d_p", positive_m, Extra{"paper: 0.005"});
  real("bed.spread", &Scene::bed_spread, "relative half-width of the uniform size distribution",
       between(0, true, 0.5, false, "spread"), Extra{"project choice 0.1"});
  real_unit("bed.width", &Scene::bed_width, "inner box width", "m",
            Extra{"at least 4 largest particle diameters; project choice 0.72 (a 0.8 m bed of 24,000 discs)", "",
                  [](const Scene& s) {
                    const double dmax = s.bed_diameter * (1 + s.bed_spread);
                    return s.bed_width >= 4 * dmax && std::isfinite(s.bed_width)
                               ? std::string()
                               : range_complaint("bed.width", s.bed_width,
                                                 ">= 4 largest particle diameters (" + num(4 * dmax) + " m)");
                  }});
  integer("bed.seed", &Scene::seed, 0, std::numeric_limits<std::int64_t>::max(), "random seed of the bed generation");
  material("bed.material", &Scene::bed_material, true);
  material("wall.material", &Scene::wall_material, false);
  real("intruder.zeta", &Scene::zeta, "size ratio d_i / d_p", above(0), Extra{"paper: 2 and 3.5"});
  real("intruder.diameter", &Scene::intruder_diameter, "intruder diameter d_i, instead of intruder.zeta", positive_m,
       Extra{"", "intruder.zeta * bed.diameter", [both](const Scene& s) {
               const std::string b =
                   both("intruder.zeta", "intruder.diameter", "give the size ratio or the diameter, not both")(s);
               if (!b.empty()) return b;
               const double dmax = s.bed_diameter * (1 + s.bed_spread);
               return s.intruder_d() < s.bed_width - dmax
                          ? std::string()
                          : range_complaint(
                                "intruder diameter", s.intruder_d(),
                                "smaller than the box width minus one particle (" + num(s.bed_width - dmax) + " m)");
             }});
  real("intruder.psi", &Scene::psi, "density ratio rho_i / rho_p, sets the bed density", above(0),
       Extra{"paper: 1 .. 350", "",
             both("intruder.psi", "bed.material.rho", "give the density ratio or the bed density, not both")});
  material("intruder.material", &Scene::intruder_material, true);
  choice("contact.law", &Scene::law, {"hertz", "linear"},
         "normal contact law: hertz (Hertz-Mindlin) | linear (Cundall-Strack)");
  boolean("contact.rolling", &Scene::rolling, "rolling resistance piece on/off (default off)");
  real("contact.skin", &Scene::skin, "Verlet skin", ranges::skin);
  real("contact.tangential_damping_ratio", &Scene::tangential_damping_ratio, "eta_t / eta_n",
       ranges::tangential_damping_ratio);
  choice("time.rule", &Scene::dt_rule, {"rayleigh", "contact", "fixed"},
         "time-step rule: rayleigh (fraction of t_R) | contact (fraction of the Hertz contact duration) | fixed",
         Extra{"", "", [](const Scene& s) {
                 return s.dt_rule == "fixed" && !(s.dt > 0) ? std::string("time.rule = \"fixed\" needs time.dt > 0 (s)")
                                                            : std::string();
               }});
  real("time.dt_fraction", &Scene::dt_fraction, "fraction for the rayleigh and contact rules", ranges::dt_fraction);
  real("time.dt", &Scene::dt, "time step, for time.rule = fixed", ranges::dt,
       Extra{"", "the rule's step (time.rule)", [](const Scene& s) {
               return s.explicitly_set.count("time.dt") && s.dt_rule != "fixed"
                          ? "key 'time.dt' needs time.rule = \"fixed\" (time.rule is '" + s.dt_rule + "')"
                          : std::string();
             }});
  real("time.impact_speed", &Scene::impact_speed, "impact speed of the contact rule", ranges::impact_speed);
  boolean("time.allow_unstable", &Scene::allow_unstable,
          "accept a step above the stability limit (default false; for testing: the run then stops with exit "
          "3 when it fails)");
  real("settle.speed", &Scene::settle_speed, "settled when every particle is slower", positive_mps,
       Extra{"paper: 1e-5"});
  real("settle.damping", &Scene::settle_damping, "background viscous damping while settling",
       ranges::background_damping);
  real("settle.max_time", &Scene::settle_max_time, "simulated-time limit of the sedimentation", positive_s);
  real("settle.reequilibrate_time", &Scene::settle_reequilibrate_time,
       "simulated-time limit of the damped re-equilibration of a cached bed at another rho_p", positive_s);
  real("settle.check_interval", &Scene::settle_check_interval, "simulated time between speed checks", positive_s);
  text("settle.cache", &Scene::bed_cache,
       "folder of settled beds; default: the per-user cache ~/.cache/quicksand/beds ($XDG_CACHE_HOME); "
       "relative: to the scene file's folder");
  real("settle.lattice_gap", &Scene::settle_lattice_gap,
       "initial lattice spacing beyond the largest diameter, as a fraction of it; smaller = denser start",
       at_least(0.001));
  real("settle.density", &Scene::settle_density,
       "bed density at which beds are sedimented; runs at another density re-equilibrate it", ranges::rho);
  real("run.max_time", &Scene::max_time, "simulated-time limit after release", positive_s);
  real("run.arrest_speed", &Scene::arrest_speed, "arrested below this speed", positive_mps);
  real("run.arrest_time", &Scene::arrest_time, "... for this long", positive_s);
  boolean("run.stop_at_bottom", &Scene::stop_at_bottom, "stop when the intruder reaches the floor");
  real("run.bounce_time", &Scene::bounce_time, "keep going this long after reaching the floor", at_least(0, "", "s"),
       Extra{"", "", [](const Scene& s) {
               return !s.stop_at_bottom && s.explicitly_set.count("run.bounce_time")
                          ? std::string("key 'run.bounce_time' needs run.stop_at_bottom = true")
                          : std::string();
             }});
  real("output.kinematics_interval", &Scene::kinematics_interval, "intruder kinematics sampling interval", positive_s);
  real("output.frame_interval", &Scene::frame_interval, "full-state frame interval", positive_s);
  boolean("output.contacts", &Scene::write_contacts, "write the contacts (pairs, forces) of every frame");
  real("output.flush_interval", &Scene::flush_interval, "wall-clock seconds between flushes of the HDF5 file",
       positive_s);
  real("output.checkpoint_interval", &Scene::checkpoint_interval, "simulated time between checkpoints",
       at_least(0, "", "s"), Extra{"0 = off"});
  boolean("render.enabled", &Scene::render, "draw every output frame to OUTDIR/frames/frame_NNNNNN.png while running");
  integer("render.width", &Scene::render_width, 16, 16384, "image width, pixels");
  integer("render.height", &Scene::render_height, 16, 16384, "image height, pixels");
  integer("run.threads", &Scene::threads, 0, 1024,
          "stepping threads (0 = all cores); the results are bitwise the same for any number");
  integer("run.parallel_grain", &Scene::parallel_grain, 1, 1000000000,
          "particles per stepping thread at least (a smaller world runs fewer threads); results do not depend on it");
  choice("render.gl", &Scene::render_gl, {"osmesa", "egl"}, "off-screen GL backend: osmesa | egl");
  choice("render.color_by", &Scene::render_color_by, {"speed", "vy", "contacts", "layer", "flat"},
         "bed particle colour: speed | vy | contacts | layer (depth of origin, striped) | flat");
  choice("render.camera", &Scene::render_camera, {"bed", "follow"}, "bed (whole box) | follow (the intruder)");
  real("render.zoom", &Scene::render_zoom, "follow camera: the view spans box width / zoom (> 0)", std::nullopt,
       Extra{"checked by the renderer's options"});
  real("render.chain_threshold", &Scene::render_chain_threshold,
       "draw contacts with |Fn| / F_ref at least this (>= 0); F_ref = <Fn> of the frame, or render.chain_force",
       std::nullopt, Extra{"checked by the renderer's options"});
  row(
      "render.color_range", SceneKey::text,
      "[lo, hi] in color_by's unit (m/s for speed and vy), or \"auto\": speed 0 .. the intruder's peak "
      "speed, vy -peak .. peak, fixed for the whole run; contacts and layer: each frame's range",
      std::nullopt, "",
      [](Scene& s, const KeyValue& v) {
        const auto r = parse_color_range(as_text("render.color_range", v));
        s.render_color_lo = r[0], s.render_color_hi = r[1];
      },
      [](const Scene& s) {
        return std::isnan(s.render_color_lo) ? std::string("auto")
                                             : "[" + exact(s.render_color_lo) + ", " + exact(s.render_color_hi) + "]";
      },
      nullptr, {});
  real("render.chain_force", &Scene::render_chain_force,
       "fixed chain force scale F_ref: width and colour from |Fn| / F_ref, comparable across frames",
       at_least(0, "", "N"), Extra{"0 = <Fn> of each frame"});
  integer("render.fps", &Scene::render_fps, 1, 240, "frame rate of the MP4 made from the frames");
  boolean("render.mp4", &Scene::render_mp4, "make OUTDIR/run.mp4 with ffmpeg at the end, when ffmpeg is installed");
  auto rc = [&](const std::string& key, double RegimeCriteria::*f, const std::string& what, const Range& r) {
    row(
        key, SceneKey::real, what, r, r.unit, [f, key](Scene& s, const KeyValue& v) { s.regime.*f = as_real(key, v); },
        [f](const Scene& s) { return exact(s.regime.*f); }, [f](const Scene& s) { return s.regime.*f; },
        Extra{"", "", nullptr, true});
  };
  rc("regime.plateau_tolerance", &RegimeCriteria::plateau_tolerance, "relative velocity band of a plateau",
     ranges::plateau_tolerance);
  rc("regime.plateau_fraction", &RegimeCriteria::plateau_fraction, "fraction of the bed depth a plateau must span",
     ranges::plateau_fraction);
  rc("regime.min_speed", &RegimeCriteria::min_speed, "slowest terminal velocity", ranges::min_speed);
  return k;
}

KeyValue from_toml(const toml::node& n, const std::string& where, const std::string& key) {
  if (auto a = n.as_array(); a && key == "render.color_range") {  // the one array key: [lo, hi], as text
    std::string t = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      const auto x = (*a)[i].value<double>();
      if (!x) bad(where, "key 'render.color_range': expected [lo, hi], two numbers");
      t += (i ? ", " : "") + exact(*x);
    }
    return t + "]";
  }
  if (auto v = n.as_integer()) return static_cast<std::int64_t>(v->get());
  if (auto v = n.as_floating_point()) return v->get();
  if (auto v = n.as_boolean()) return v->get();
  if (auto v = n.as_string()) return v->get();
  bad(where, "key '" + key + "': arrays, dates and inline tables are not used by quicksand scenes");
}

void check_type(const SceneKey& k, const KeyValue& v, const std::string& where) {
  const bool ok =
      (k.type == SceneKey::real && (std::holds_alternative<double>(v) || std::holds_alternative<std::int64_t>(v))) ||
      (k.type == SceneKey::integer && std::holds_alternative<std::int64_t>(v)) ||
      (k.type == SceneKey::boolean && std::holds_alternative<bool>(v)) ||
      (k.type == SceneKey::text && std::holds_alternative<std::string>(v));
  if (!ok) {
    static const char* names[] = {"an integer", "a number", "true or false", "a string"};
    bad(where, "key '" + k.key + "': expected " + names[k.type]);
  }
}

void walk(const toml::table& t, const std::string& prefix, Scene& s, const std::string& source) {
  for (const auto& [name, node] : t) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    const auto& src = node.source();
    const std::string where = source + ":" + std::to_string(src.begin.line);
    if (const toml::table* sub = node.as_table()) {
      bool known = false;  // a table is known if some key lives under it
      for (const SceneKey& sk : scene_keys())
        if (sk.key.rfind(key + ".", 0) == 0) known = true;
      if (!known) {
        if (find_key(key)) bad(where, "key '" + key + "' is a value, not a table");
        bad(where, "unknown table [" + key + "] (`quicksand keys` lists every key)");
      }
      if (sub->empty()) bad(where, "table [" + key + "] is empty: give its keys or remove it");
      walk(*sub, key, s, source);
      continue;
    }
    const SceneKey* k = find_key(key);
    if (!k) unknown_key(where, key);
    const KeyValue v = from_toml(node, where, key);
    if (const double* d = std::get_if<double>(&v); d && !std::isfinite(*d))
      bad(where, "key '" + key + "' = " + num(*d) + ": expected a finite number");
    check_type(*k, v, where);
    try {
      k->set(s, v);
    } catch (const ParameterError& e) {
      bad(where, e.what());
    }
    s.explicitly_set.insert(key);
  }
}

}  // namespace

double Scene::bed_density() const {
  return explicitly_set.count("bed.material.rho") ? bed_material.rho : intruder_material.rho / psi;
}
double Scene::intruder_d() const {
  return explicitly_set.count("intruder.diameter") ? intruder_diameter : zeta * bed_diameter;
}

std::string SceneKey::shown(const Scene& s) const {
  return !unset.empty() && !s.explicitly_set.count(key) ? std::string("unset") : get(s);
}

const std::vector<SceneKey>& scene_keys() {
  static const std::vector<SceneKey> keys = build_keys();
  return keys;
}

Scene parse_scene(const std::string& text, const std::string& source) {
  Scene s;
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    bad(source + ":" + std::to_string(e.source().begin.line),
        std::string("TOML syntax: ") + std::string(e.description()));
  }
  if (t.empty()) bad(source, "the scene file sets no key (give at least one, e.g. name = \"x\")");
  walk(t, "", s, source);
  return s;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParameterError(path + ": cannot open the scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str(), path);
}

void apply_setting(Scene& s, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw ParameterError("--set '" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  const SceneKey* k = find_key(key);
  if (!k) unknown_key("--set", key);
  KeyValue v;
  const char* b = text.data();
  const char* e = b + text.size();
  switch (k->type) {
    case SceneKey::integer: {
      std::int64_t i = 0;
      auto [p, ec] = std::from_chars(b, e, i);
      if (ec != std::errc() || p != e) throw ParameterError("--set " + key + " = '" + text + "': expected an integer");
      v = i;
      break;
    }
    case SceneKey::real: {
      double d = 0;
      auto [p, ec] = std::from_chars(b, e, d);
      if (ec != std::errc() || p != e || !std::isfinite(d))
        throw ParameterError("--set " + key + " = '" + text + "': expected a finite number");
      v = d;
      break;
    }
    case SceneKey::boolean:
      if (text != "true" && text != "false")
        throw ParameterError("--set " + key + " = '" + text + "': expected true or false");
      v = text == "true";
      break;
    case SceneKey::text:
      v = text;
      break;
  }
  try {
    k->set(s, v);
  } catch (const ParameterError& err) {
    throw ParameterError(std::string("--set: ") + err.what());
  }
  s.explicitly_set.insert(key);
}

void validate_scene(const Scene& s, const std::string& source) {
  // every row: its range (unless sim/ checks it below, or the key is unset), then its rule
  for (const SceneKey& k : scene_keys()) {
    const bool unset = !k.unset.empty() && !s.explicitly_set.count(k.key);
    if (k.range && k.number && !k.checked_by_sim && !unset) {
      const double v = k.number(s);
      if (!k.range->contains(v)) bad(source, range_complaint(k.key, v, k.range->text()));
    }
    if (k.rule)
      if (const std::string why = k.rule(s); !why.empty()) bad(source, why);
  }
  try {
    RenderOptions ro = render_options(s);  // checked whether or not pictures are drawn: every key is valid up front
    ro.overlays = false;                   // the font is checked when pictures are made
    check_render_options(ro);
  } catch (const ParameterError& e) {
    bad(source, std::string("render: ") + e.what());
  }
  try {
    validate(s.regime);
    Material bed = s.bed_material;
    bed.rho = s.bed_density();
    validate_material(bed, "key 'bed.material'");
    validate_material(s.wall_material, "key 'wall.material'", false);
    validate_material(s.intruder_material, "key 'intruder.material'");
  } catch (const ParameterError& e) {
    bad(source, e.what());
  }
}

RenderOptions render_options(const Scene& s) {
  RenderOptions ro;
  ro.width = s.render_width;
  ro.height = s.render_height;
  ro.color_by = s.render_color_by;
  ro.camera = s.render_camera;
  ro.zoom = s.render_zoom;
  ro.chain_threshold = s.render_chain_threshold;
  ro.chain_force = s.render_chain_force;
  ro.range_min = s.render_color_lo;
  ro.range_max = s.render_color_hi;
  return ro;
}

std::vector<std::pair<std::string, std::string>> scene_parameters(const Scene& s) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const SceneKey& k : scene_keys()) out.emplace_back(k.key, k.get(s));
  out.emplace_back("resolved.bed_density", exact(s.bed_density()));
  out.emplace_back("resolved.intruder_diameter", exact(s.intruder_d()));
  return out;
}

Scene scene_from_parameters(const std::vector<std::pair<std::string, std::string>>& params, const std::string& source) {
  Scene s;
  const std::string bed_density = "resolved.bed_density", intruder_diameter = "resolved.intruder_diameter";
  std::string density, diameter;
  for (const auto& [key, value] : params) {
    if (key == bed_density) {
      density = value;
    } else if (key == intruder_diameter) {
      diameter = value;
    } else {
      try {
        apply_setting(s, key + "=" + value);
      } catch (const ParameterError& e) {
        bad(source, std::string("parameters: ") + e.what());
      }
    }
  }
  if (density.empty() || diameter.empty())
    bad(source, "parameters: no " + bed_density + " or " + intruder_diameter + " (not a quicksand result file?)");
  // the resolved values, as if given: bed_density() and intruder_d() return them
  apply_setting(s, "bed.material.rho=" + density);
  apply_setting(s, "intruder.diameter=" + diameter);
  s.explicitly_set = {"bed.material.rho", "intruder.diameter"};
  return s;
}

Scene quick_scene() {
  Scene s;
  s.name = "quick";
  s.bed_count = 800;
  s.bed_width = 0.08;
  s.psi = 10;
  s.settle_speed = 1e-4;
  s.settle_max_time = 1.0;
  s.settle_density = 490;
  s.max_time = 0.3;
  s.checkpoint_interval = 0.05;
  return s;
}

std::array<double, 2> color_range_from_text(const std::string& text) { return parse_color_range(text); }

}  // namespace qs
