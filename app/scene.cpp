#include "app/scene.h"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "app/bed_prep.h"
#include "app/preset.h"
#include "app/scene_text.h"
#include "render/render_options.h"
#include "sim/core.h"

namespace qs {

namespace {

using scene_text::exact;
using scene_text::num;
using scene_text::range_complaint;

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw ParameterError(where.empty() ? what : where + ": " + what);
}

const SceneKey* find_key(const std::string& key) {
  for (const SceneKey& k : scene_keys())
    if (k.key == key) return &k;
  return nullptr;
}

[[noreturn]] void unknown_key(const std::string& where, const std::string& key) {
  // a suggestion is at most 3 edits away, and the distance is at least the difference in length:
  // keys longer or shorter by more are skipped (a 1 MB key took 30 s of edit distances to refuse)
  constexpr std::size_t kMaxEdits = 3;
  std::string best;
  std::size_t bd = 1000;
  for (const SceneKey& k : scene_keys()) {
    if (std::max(key.size(), k.key.size()) - std::min(key.size(), k.key.size()) > kMaxEdits) continue;
    const std::size_t d = edit_distance(key, k.key);
    if (d < bd) {
      bd = d;
      best = k.key;
    }
  }
  const std::string shown =
      key.size() > 80 ? key.substr(0, 60) + "... (" + std::to_string(key.size()) + " characters)" : key;
  bad(where, "unknown key '" + shown + "'" + (bd <= kMaxEdits ? "; did you mean '" + best + "'?" : "") +
                 " (`quicksand keys` lists every key)");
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
  if (!s.bed_file.empty())
    for (const char* k : {"bed.count", "bed.diameter", "bed.spread", "bed.width", "bed.seed"})
      if (s.explicitly_set.count(k))
        bad(source, std::string("key '") + k + "' is given with bed.file = '" + s.bed_file +
                        "'; the file decides the bed (count, sizes, box width): remove it");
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
  ro.chain_scale = s.render_chain_scale;
  ro.bed_density = s.bed_density();
  ro.caption = picture_caption(s.name, s.intruder_material.rho / s.bed_density(), s.intruder_d() / s.bed_diameter);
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
      if (!find_key(key)) bad(source, "parameters: unknown key '" + key + "' (written by another version?)");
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

Scene run_scene(const Scene& s) {
  Scene r = s;
  for (Material* m : {&r.bed_material, &r.wall_material, &r.intruder_material}) m->E *= s.numerics_stiffness_scale;
  if (s.numerics_dt_fraction > 0) r.time_dt_fraction = s.numerics_dt_fraction;
  if (s.numerics_time_rule != "same") r.time_rule = s.numerics_time_rule;
  if (s.numerics_skin > 0) r.contact_skin = s.numerics_skin;
  if (s.numerics_law != "same") r.contact_law = s.numerics_law;
  return r;
}

Scene quick_scene() {
  Scene s;
  s.name = "quick";
  s.bed_count = 800;
  s.bed_width = 0.08;
  s.intruder_psi = 10;
  s.settle_speed = 1e-4;
  s.settle_max_time = 1.0;
  s.settle_density = 490;
  s.run_max_time = 0.3;
  s.output_checkpoint_interval = 0.05;
  // written to its scene.toml, so that re-reads as this scene (`run --resume` of a run of it)
  s.base_set = {"bed.count",       "bed.width",      "intruder.psi", "settle.speed",
                "settle.max_time", "settle.density", "run.max_time", "output.checkpoint_interval"};
  return s;
}

}  // namespace qs
