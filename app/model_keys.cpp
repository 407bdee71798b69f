// The model's keys; see model_keys.h.
#include "app/model_keys.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "app/scene.h"
#include "sim/core.h"

namespace qs {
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
      {"slab", "", "area A = d_i x slab d_p: slab grain layers (quasi-2D; 0: the paper's pi d_i^2)",
       [](ModelInput& m, double v) { m.slab = v; }, [](const ModelInput& m) { return m.slab; }},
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

}  // namespace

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

void set_model_key(ModelInput& in, const std::string& key, double v) {
  const KeyDef& d = find_key(key);
  d.set(in, v);
  in.given.push_back(d.key);  // by its scene name, whichever name was given
}

bool model_key_given(const ModelInput& in, const char* key) {
  return std::find(in.given.begin(), in.given.end(), key) != in.given.end();
}

std::string model_key_name(const std::string& key) { return find_key(key).key; }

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
  set_model_key(in, key, parse_number("model: --set " + key, assignment.substr(eq + 1)));
}

namespace {
/// A model key that is also a scene key is checked against the scene key table's range (written
/// there only), with the table's text in the refusal.
void check_scene_range(const char* key, double v) {
  for (const SceneKey& k : scene_keys())
    if (k.key == key && k.range) {
      if (!k.range->contains(v)) refuse_range(key, v, k.range->text());
      return;
    }
}
}  // namespace

Params resolve(const ModelInput& in) {
  Params p = in.p;
  if (model_key_given(in, "intruder.zeta") && model_key_given(in, "intruder.diameter"))
    throw ParameterError("model: intruder.zeta and intruder.diameter: give zeta or d_i, not both");
  if (model_key_given(in, "intruder.psi") && model_key_given(in, "bed.material.rho"))
    throw ParameterError("model: intruder.psi and bed.material.rho: give psi or rho_p, not both");
  if (model_key_given(in, "intruder.zeta")) {
    check_scene_range("intruder.zeta", in.zeta);
    check_scene_range("bed.diameter", in.d_p);
    p.d_i = in.zeta * in.d_p;
  }
  if (model_key_given(in, "intruder.psi")) {
    check_scene_range("intruder.psi", in.psi);
    p.rho_p = p.rho_i / in.psi;
  }
  if (!std::isfinite(in.H) || !(in.H > 0)) refuse_range("H", in.H, "> 0 (m)");
  if (!(in.slab >= 0)) refuse_range("slab", in.slab, ">= 0 grain layers (0: the paper's area pi d_i^2)");
  if (in.slab > 0) {
    check_scene_range("bed.diameter", in.d_p);
    p.slab = in.slab * in.d_p;
  }
  model::validate(p);
  return p;
}

}  // namespace qs
