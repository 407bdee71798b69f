// The scene key table (scene_keys(), app/scene.h): one row per key with its type, default (a
// default Scene), unit, range and consistency rule; ranges of fields sim/ validates are sim's
// (sim/ranges.h), the renderer's render/render_options.h. Every key of a scene is listed here once.
// About 500 lines, kept whole: the table is the one place every key's type, default, unit, range
// and rule is written, and a reader (or `quicksand keys`) finds any key by reading it top to bottom.
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <type_traits>

#include "app/bed_prep.h"
#include "app/preset.h"
#include "app/scene.h"
#include "app/scene_text.h"
#include "sim/core.h"
#include "sim/regime.h"

namespace qs {

namespace {

using scene_text::exact;
using scene_text::num;
using scene_text::range_complaint;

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

// numerics.stiffness_scale < 1 on a deep, heavy bed: the bed's own weight on a floor grain, F =
// (the bed's weight per unit width) x d_p, gives a Hertz overlap delta = (3 F / (4 E* sqrt(R*)))^(2/3)
// between two grains (E* = E / (2 (1 - nu^2)), R* = d_p / 4) at the softened E; about twice that
// while the bed is re-equilibrated. Refused above 2 % of a radius, so the 5 % overlap guard is not
// met before the release (E x 0.01 at psi = 1 on the 0.82 m deep 8k bed: 2.9 %, stopped at 5 %).
std::string softening_complaint(const Scene& s) {
  const double scale = s.numerics_stiffness_scale;
  if (!(scale > 0 && scale < 1) || !(s.bed_count > 0) || !(s.bed_width > 0) || !(s.bed_diameter > 0)) return "";
  const double d = s.bed_diameter, rho = s.bed_density(), E = s.bed_material.E, nu = s.bed_material.nu;
  if (!(rho > 0) || !(E > 0) || !(nu > -1 && nu < 0.5)) return "";  // their own rows refuse those
  const double m = rho * M_PI * d * d * d / 6;
  const double F = static_cast<double>(s.bed_count) * m * 9.81 / s.bed_width * d;
  auto overlap = [&](double sc) {
    const double Es = sc * E / (2 * (1 - nu * nu));
    return std::pow(3 * F / (4 * Es * std::sqrt(d / 4)), 2.0 / 3.0) / (d / 2);
  };
  const double at = overlap(scale), limit = 0.02;
  if (at <= limit) return "";
  const double s_min = std::pow(overlap(1) / limit, 1.5);
  char b[512];
  std::snprintf(b, sizeof b,
                "key 'numerics.stiffness_scale' = %g is too soft for this bed: its weight (about %.3g N on a floor "
                "grain at rho_p = %.4g kg/m^3) would press two grains %.2g %% of a radius into each other, about "
                "twice that while the bed is re-equilibrated, past the 5 %% overlap guard; allowed here: "
                "numerics.stiffness_scale >= %.3g (a lithostatic overlap of 2 %%)",
                scale, F, rho, 100 * at, s_min);
  return b;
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
            return !s.contact_rolling && (s.*m).rolling_friction > 0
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
  integer("bed.count", &Scene::bed_count, ranges::kMinBedCount, ranges::kMaxBedCount, "number of bed particles",
          Extra{"paper: 24,000", "", [](const Scene& s) {
                  // the bed must be deeper than the floor zone the regime rule excludes (the intruder's
                  // radius plus 3 of the largest grains, sim/regime.h floor_zone) plus one d_p to classify from: its
                  // depth at the densest packing of discs (0.9) is a lower bound (0.74 for spheres in a 3D box)
                  const double d = s.bed_diameter, spread2 = s.bed_spread * s.bed_spread;
                  const double depth_min =
                      s.bed_dimension == 3 && s.bed_depth > 0
                          ? s.bed_count * std::numbers::pi / 6 * d * d * d * (1 + spread2) /
                                (0.74 * s.bed_width * s.bed_depth)
                          : s.bed_count * std::numbers::pi * 0.25 * d * d * (1 + spread2 / 3) / (0.9 * s.bed_width);
                  const double need = floor_zone(s.bed_d_max(), 0.5 * s.intruder_d()) + d;
                  if (!(depth_min < need)) return std::string();
                  return "keys 'bed.count' = " + std::to_string(s.bed_count) +
                         " and 'bed.width' = " + num(s.bed_width) + " make a bed about " + num(depth_min) +
                         " m deep; allowed: at least " + num(need) +
                         " m (the floor zone the regime rule excludes, the intruder's radius plus 3 of the largest "
                         "grains d_p (1 + spread), plus one bed.diameter)";
                }});
  real("bed.diameter", &Scene::bed_diameter, "mean particle diameter d_p", ranges::bed_diameter, Extra{"paper: 0.005"});
  real("bed.spread", &Scene::bed_spread, "relative half-width of the uniform size distribution", ranges::bed_spread,
       Extra{"project choice 0.1"});
  real_unit("bed.width", &Scene::bed_width, "inner box width", "m",
            Extra{"at least 4 largest particle diameters; project choice 0.72 (a 0.8 m bed of 24,000 discs)", "",
                  [](const Scene& s) {
                    const double dmax = s.bed_d_max();
                    return s.bed_width >= 4 * dmax && std::isfinite(s.bed_width)
                               ? std::string()
                               : range_complaint("bed.width", s.bed_width,
                                                 ">= 4 largest particle diameters (" + num(4 * dmax) + " m)");
                  }});
  integer("bed.dimension", &Scene::bed_dimension, 2, 3,
          "2: quasi-2D, the paper's set-up (quicksand steps it); 3: a 3D box bed.width x bed.depth, prepared "
          "and run by LAMMPS (quicksand export-scene SCENE --format lammps; run and bed refuse it)",
          Extra{.note = {}, .unset = {}, .rule = [](const Scene& s) -> std::string {
                  if (s.bed_dimension == 3 && !s.bed_file.empty())
                    return "keys 'bed.dimension' = 3 and 'bed.file' = '" + s.bed_file +
                           "': a bed file holds a quasi-2D bed; allowed: one of them";
                  return {};
                }});
  real_unit("bed.depth", &Scene::bed_depth, "box depth along z of a 3D bed (bed.dimension = 3)", "m",
            Extra{"", "a 2D bed has none", [](const Scene& s) -> std::string {
                    const bool given = s.explicitly_set.count("bed.depth") > 0;
                    if (s.bed_dimension != 3)
                      return given ? "key 'bed.depth' is for a 3D bed; allowed: only with bed.dimension = 3"
                                   : std::string();
                    const double dmax = s.bed_d_max();
                    if (!given) return "bed.dimension = 3 needs 'bed.depth' (m), at least 2 largest particle diameters";
                    return s.bed_depth >= 2 * dmax && std::isfinite(s.bed_depth)
                               ? std::string()
                               : range_complaint("bed.depth", s.bed_depth,
                                                 ">= 2 largest particle diameters (" + num(2 * dmax) + " m)");
                  }});
  integer("bed.seed", &Scene::bed_seed, 0, std::numeric_limits<std::int64_t>::max(),
          "random seed of the bed generation");
  row(
      "bed.file", SceneKey::text,
      "LAMMPS/LIGGGHTS data file (atom_style sphere) of a settled bed, relative to the working directory; sets "
      "bed.count, diameter, spread and width; \"\" = generate and sediment a bed",
      std::nullopt, "",
      [](Scene& s, const KeyValue& v) {
        s.bed_file = as_text("bed.file", v);
        apply_bed_file(s);  // sets bed.count, diameter, spread, width from the file
      },
      [](const Scene& s) { return s.bed_file; }, nullptr, Extra{});
  material("bed.material", &Scene::bed_material, true);
  material("wall.material", &Scene::wall_material, false);
  real("intruder.zeta", &Scene::intruder_zeta, "size ratio d_i / d_p", above(0), Extra{"paper: 2 and 3.5"});
  real("intruder.diameter", &Scene::intruder_diameter, "intruder diameter d_i, instead of intruder.zeta", positive_m,
       Extra{"", "intruder.zeta * bed.diameter", [both](const Scene& s) {
               const std::string b =
                   both("intruder.zeta", "intruder.diameter", "give the size ratio or the diameter, not both")(s);
               if (!b.empty()) return b;
               const double dmax = s.bed_d_max();
               return s.intruder_d() < s.bed_width - dmax
                          ? std::string()
                          : range_complaint(
                                "intruder diameter", s.intruder_d(),
                                "smaller than the box width minus one particle (" + num(s.bed_width - dmax) + " m)");
             }});
  real("intruder.psi", &Scene::intruder_psi, "density ratio rho_i / rho_p, sets the bed density", above(0),
       Extra{"paper: 1 .. 350", "",
             both("intruder.psi", "bed.material.rho", "give the density ratio or the bed density, not both")});
  real_unit("intruder.offset", &Scene::intruder_offset,
            "release position: offset of the intruder's centre from the box centre along the surface (+ right); "
            "an ensemble of release positions on one packing measures the run-to-run scatter",
            "m", Extra{"", "", [](const Scene& s) {
                         const double room = 0.5 * s.bed_width - 0.5 * s.intruder_d();
                         return std::abs(s.intruder_offset) <= room
                                    ? std::string()
                                    : range_complaint("intruder.offset", s.intruder_offset,
                                                      "|offset| <= bed.width / 2 - d_i / 2 = " + num(room) +
                                                          " m (the intruder inside the box)");
                       }});
  material("intruder.material", &Scene::intruder_material, true);
  choice("contact.law", &Scene::contact_law, {"hertz", "linear"},
         "normal contact law: hertz (Hertz-Mindlin) | linear (Cundall-Strack)");
  boolean("contact.rolling", &Scene::contact_rolling, "rolling resistance piece on/off (default off)");
  real("contact.skin", &Scene::contact_skin, "Verlet skin", ranges::skin);
  real("contact.tangential_damping_ratio", &Scene::contact_tangential_damping_ratio, "eta_t / eta_n",
       ranges::tangential_damping_ratio);
  choice("time.rule", &Scene::time_rule, {"rayleigh", "contact", "fixed"},
         "time-step rule: rayleigh (fraction of t_R) | contact (fraction of the Hertz contact duration) | fixed",
         Extra{"", "", [](const Scene& s) {
                 return s.time_rule == "fixed" && !(s.time_dt > 0)
                            ? std::string("time.rule = \"fixed\" needs time.dt > 0 (s)")
                            : std::string();
               }});
  real("time.dt_fraction", &Scene::time_dt_fraction, "fraction for the rayleigh and contact rules",
       ranges::dt_fraction);
  real("time.dt", &Scene::time_dt, "time step, for time.rule = fixed", ranges::dt,
       Extra{"", "the rule's step (time.rule)", [](const Scene& s) {
               return s.explicitly_set.count("time.dt") && s.time_rule != "fixed"
                          ? "key 'time.dt' needs time.rule = \"fixed\" (time.rule is '" + s.time_rule + "')"
                          : std::string();
             }});
  real("time.impact_speed", &Scene::time_impact_speed, "impact speed of the contact rule", ranges::impact_speed);
  boolean("time.allow_unstable", &Scene::time_allow_unstable,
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
  text("settle.cache", &Scene::settle_cache,
       "folder of settled beds; default: the per-user cache ~/.cache/quicksand/beds ($XDG_CACHE_HOME); "
       "relative: to the scene file's folder");
  real("settle.lattice_gap", &Scene::settle_lattice_gap,
       "initial lattice spacing beyond the largest diameter, as a fraction of it; smaller = denser start",
       ranges::lattice_gap);
  real("settle.density", &Scene::settle_density,
       "bed density at which beds are sedimented; runs at another density re-equilibrate it", ranges::rho);
  real("run.max_time", &Scene::run_max_time, "simulated-time limit after release", positive_s);
  real("run.arrest_speed", &Scene::run_arrest_speed,
       "arrested when its mean speed over run.arrest_time is below this (its depth within speed x time)", positive_mps);
  real("run.arrest_time", &Scene::run_arrest_time, "the trailing window of the arrest rule", positive_s);
  boolean("run.stop_at_bottom", &Scene::run_stop_at_bottom, "stop when the intruder reaches the floor");
  real("run.bounce_time", &Scene::run_bounce_time, "keep going this long after reaching the floor",
       at_least(0, "", "s"), Extra{"", "", [](const Scene& s) {
                                     return !s.run_stop_at_bottom && s.explicitly_set.count("run.bounce_time")
                                                ? std::string("key 'run.bounce_time' needs run.stop_at_bottom = true")
                                                : std::string();
                                   }});
  real("output.kinematics_interval", &Scene::output_kinematics_interval, "intruder kinematics sampling interval",
       positive_s);
  real("output.frame_interval", &Scene::output_frame_interval, "full-state frame interval", positive_s);
  boolean("output.contacts", &Scene::output_contacts, "write the contacts (pairs, forces) of every frame");
  real("output.flush_interval", &Scene::output_flush_interval, "wall-clock seconds between flushes of the HDF5 file",
       positive_s);
  real("output.checkpoint_interval", &Scene::output_checkpoint_interval, "simulated time between checkpoints",
       at_least(0, "", "s"), Extra{"0 = off"});
  boolean("render.enabled", &Scene::render_enabled,
          "draw every output frame to OUTDIR/frames/frame_NNNNNN.png while running");
  integer("render.width", &Scene::render_width, 0, kMaxImageSize,
          "image width, pixels; 0 = auto: the bed's aspect at render.height (bed camera), 16:9 (follow)");
  integer("render.height", &Scene::render_height, kMinImageHeight, kMaxImageSize, "image height, pixels");
  integer("run.threads", &Scene::run_threads, 0, 1024,
          "stepping threads (0 = all cores); the results are bitwise the same for any number");
  integer("run.parallel_grain", &Scene::run_parallel_grain, 1, ranges::kMaxParallelGrain,
          "particles per stepping thread at least (a smaller world runs fewer threads); results do not depend on it");
  choice("render.gl", &Scene::render_gl, {"osmesa", "egl"}, "off-screen GL backend: osmesa | egl");
  choice("render.color_by", &Scene::render_color_by, {"speed", "vy", "contacts", "layer", "flat"},
         "bed particle colour: speed | vy | contacts | layer (depth of origin, striped) | flat");
  choice("render.camera", &Scene::render_camera, {"bed", "follow"}, "bed (whole box) | follow (the intruder)");
  real("render.zoom", &Scene::render_zoom, "follow camera: the view spans box width / zoom", render_ranges::zoom);
  real("render.chain_threshold", &Scene::render_chain_threshold,
       "draw contacts with |Fn| / F_ref at least this; F_ref = <Fn> of the frame, or render.chain_force",
       render_ranges::chain_threshold);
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
        if (std::isnan(s.render_color_lo)) return std::string("auto");
        std::string t = "[";  // appended, not "[" + ...: GCC 12 warns falsely (-Wrestrict) on that
        t += exact(s.render_color_lo);
        t += ", ";
        t += exact(s.render_color_hi);
        t += "]";
        return t;
      },
      nullptr, {});
  real("render.chain_force", &Scene::render_chain_force,
       "fixed chain force scale F_ref: width and colour from |Fn| / F_ref, comparable across frames",
       render_ranges::chain_force, Extra{"0 = <Fn> of each frame"});
  choice("render.chain_scale", &Scene::render_chain_scale, {"mean", "fixed", "lithostatic"},
         "F_ref of the chains: mean (<Fn> of each frame) | fixed (render.chain_force) | lithostatic (the weight "
         "a contact bears at its depth, sigma_b g z d_p: the excess around the intruder stands out)");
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
  // the run's numerics (levers of the speed/accuracy trade; app/preset.h, docs/trade.md)
  row(
      "preset", SceneKey::text,
      "fast | balanced | accurate (the reference, default): a set of numerics.* values (app/preset.cpp); keys "
      "given explicitly override it",
      std::nullopt, "", [](Scene& s, const KeyValue& v) { apply_preset(s, as_text("preset", v)); },
      [](const Scene& s) { return s.preset; }, nullptr, Extra{});
  real("numerics.stiffness_scale", &Scene::numerics_stiffness_scale,
       "E of every material x this in the run (the bed is sedimented at the real E and re-equilibrated at the "
       "run's)",
       between(0, false, 1, true),
       Extra{.note = {}, .unset = {}, .rule = [](const Scene& s) -> std::string {
               if (s.time_rule == "fixed" &&
                   (s.numerics_time_rule != "same" || s.numerics_dt_fraction > 0 || s.numerics_stiffness_scale != 1))
                 return "time.rule = \"fixed\" fixes the run's step too: numerics.time_rule, numerics.dt_fraction "
                        "and numerics.stiffness_scale need time.rule = rayleigh or contact";
               return softening_complaint(s);
             }});
  real("numerics.dt_fraction", &Scene::numerics_dt_fraction,
       "time-step fraction of the run, of t_R or of the contact duration; 0 = time.dt_fraction",
       between(0, true, 1, true));
  choice("numerics.time_rule", &Scene::numerics_time_rule, {"same", "rayleigh", "contact"},
         "time-step rule of the run: same (time.rule) | rayleigh | contact");
  real("numerics.skin", &Scene::numerics_skin, "Verlet skin of the run; 0 = contact.skin", at_least(0, "", "m"));
  choice("numerics.law", &Scene::numerics_law, {"same", "hertz", "linear"},
         "normal contact law of the run: same (contact.law) | hertz | linear (stiffness matched to the Hertz "
         "duration at 1 m/s)");
  boolean("numerics.frozen_far_field", &Scene::numerics_frozen_far_field,
          "particles far from the intruder, at rest, with quiet contacts skip integration until woken");
  real("numerics.freeze_distance", &Scene::numerics_freeze_distance,
       "frozen far field: particles within this many intruder diameters of its centre stay awake", above(0));
  real("numerics.freeze_speed", &Scene::numerics_freeze_speed,
       "frozen far field: a particle slower than this may sleep; an awake contact partner faster than it wakes it",
       ranges::sleep_speed);
  integer("numerics.energy_check_interval", &Scene::numerics_energy_check_interval, 0, ranges::kMaxEnergyCheckEvery,
          "steps between energy-growth checks (0 = off)");
  return k;
}

}  // namespace

double Scene::bed_density() const {
  return explicitly_set.count("bed.material.rho") ? bed_material.rho : intruder_material.rho / intruder_psi;
}
double Scene::release_x() const { return 0.5 * bed_width + intruder_offset; }

double Scene::intruder_d() const {
  return explicitly_set.count("intruder.diameter") ? intruder_diameter : intruder_zeta * bed_diameter;
}

std::string SceneKey::shown(const Scene& s) const {
  return !unset.empty() && !s.explicitly_set.count(key) ? std::string("unset") : get(s);
}

const std::vector<SceneKey>& scene_keys() {
  static const std::vector<SceneKey> keys = build_keys();
  return keys;
}

std::array<double, 2> color_range_from_text(const std::string& text) { return parse_color_range(text); }

}  // namespace qs
