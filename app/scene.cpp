#include "app/scene.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "sim/core.h"

namespace qs {

namespace {

double parse_real(const std::string& key, const std::string& v) {
  double out = 0;
  const char* b = v.data();
  const char* e = b + v.size();
  auto [ptr, ec] = std::from_chars(b, e, out);
  if (ec != std::errc() || ptr != e || !std::isfinite(out))
    throw ParameterError(key + " = '" + v + "' is not a finite real number");
  return out;
}

long parse_int(const std::string& key, const std::string& v) {
  long out = 0;
  const char* b = v.data();
  const char* e = b + v.size();
  auto [ptr, ec] = std::from_chars(b, e, out);
  if (ec != std::errc() || ptr != e) throw ParameterError(key + " = '" + v + "' is not an integer");
  return out;
}

bool parse_bool(const std::string& key, const std::string& v) {
  if (v == "true" || v == "1" || v == "on") return true;
  if (v == "false" || v == "0" || v == "off") return false;
  throw ParameterError(key + " = '" + v + "' is not a boolean; allowed: true, false");
}

std::string parse_choice(const std::string& key, const std::string& v, std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += list.empty() ? a : std::string(", ") + a;
  }
  throw ParameterError(key + " = '" + v + "' is not allowed; allowed: " + list);
}

void add_material_keys(std::vector<SceneKey>& keys, const std::string& prefix, Material SettleScene::*m) {
  auto real = [&](const char* name, double Material::*f, const char* help) {
    keys.push_back(
        {prefix + "." + name, "real", help,
         [m, f, k = prefix + "." + name](SettleScene& s, const std::string& v) { (s.*m).*f = parse_real(k, v); }});
  };
  real("E", &Material::E, "Young's modulus, Pa (> 0)");
  real("nu", &Material::nu, "Poisson ratio (-1, 0.5)");
  real("rho", &Material::rho, "density, kg/m^3 (> 0)");
  real("restitution", &Material::restitution, "coefficient of restitution (0, 1]");
  real("friction", &Material::friction, "sliding friction coefficient (>= 0)");
  real("rolling_friction", &Material::rolling_friction, "rolling resistance coefficient (>= 0)");
}

}  // namespace

const std::vector<SceneKey>& settle_scene_keys() {
  static const std::vector<SceneKey> keys = [] {
    std::vector<SceneKey> k;
    auto real = [&](const std::string& key, double SettleScene::*f, const char* help) {
      k.push_back({key, "real", help, [f, key](SettleScene& s, const std::string& v) { s.*f = parse_real(key, v); }});
    };
    auto bedreal = [&](const std::string& key, double BedGenSpec::*f, const char* help) {
      k.push_back(
          {key, "real", help, [f, key](SettleScene& s, const std::string& v) { s.bed.*f = parse_real(key, v); }});
    };
    k.push_back({"bed.count", "int", "number of bed particles (>= 1)", [](SettleScene& s, const std::string& v) {
                   const long n = parse_int("bed.count", v);
                   if (n < 1 || n > 100000000)
                     throw ParameterError("bed.count = " + v + " is out of range; allowed: 1 .. 100000000");
                   s.bed.count = static_cast<int>(n);
                 }});
    bedreal("bed.diameter", &BedGenSpec::diameter, "mean particle diameter d_p, m (> 0)");
    bedreal("bed.spread", &BedGenSpec::spread, "relative half-width of the uniform size distribution [0, 1)");
    bedreal("bed.width", &BedGenSpec::width, "box width, m");
    k.push_back({"bed.seed", "int", "random seed (>= 0)", [](SettleScene& s, const std::string& v) {
                   const long n = parse_int("bed.seed", v);
                   if (n < 0) throw ParameterError("bed.seed = " + v + " is out of range; allowed: >= 0");
                   s.bed.seed = static_cast<std::uint64_t>(n);
                 }});
    add_material_keys(k, "bed.material", &SettleScene::bed_material);
    add_material_keys(k, "wall.material", &SettleScene::wall_material);
    k.push_back(
        {"contact.law", "string", "normal contact law: hertz | linear", [](SettleScene& s, const std::string& v) {
           s.law = parse_choice("contact.law", v, {"hertz", "linear"});
         }});
    k.push_back({"contact.rolling", "bool", "rolling resistance on/off",
                 [](SettleScene& s, const std::string& v) { s.rolling = parse_bool("contact.rolling", v); }});
    real("contact.skin", &SettleScene::skin, "Verlet skin, m (> 0)");
    k.push_back(
        {"time.rule", "string", "time-step rule: rayleigh | contact | fixed", [](SettleScene& s, const std::string& v) {
           s.dt_rule = parse_choice("time.rule", v, {"rayleigh", "contact", "fixed"});
         }});
    real("time.dt_fraction", &SettleScene::dt_fraction, "fraction of the Rayleigh time / contact duration (0, 1]");
    k.push_back({"time.dt", "real", "fixed time step, s (> 0); implies time.rule = fixed",
                 [](SettleScene& s, const std::string& v) {
                   s.dt = parse_real("time.dt", v);
                   s.dt_rule = "fixed";
                 }});
    real("time.impact_speed", &SettleScene::impact_speed, "impact speed for time.rule = contact, m/s (> 0)");
    real("time.max", &SettleScene::max_time, "simulated-time limit, s (> 0)");
    real("settle.damping", &SettleScene::damping, "background viscous damping while settling, 1/s (>= 0)");
    real("settle.speed", &SettleScene::settle_speed, "settled when every particle is slower, m/s (> 0)");
    real("gravity", &SettleScene::gravity, "gravitational acceleration, m/s^2");
    return k;
  }();
  return keys;
}

void apply_setting(SettleScene& s, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw ParameterError("--set '" + assignment + "': expected key=value");
  const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  for (const SceneKey& k : settle_scene_keys())
    if (k.key == key) {
      k.set(s, value);
      return;
    }
  std::ostringstream os;
  os << "unknown key '" << key << "'; known keys:";
  for (const SceneKey& k : settle_scene_keys()) os << ' ' << k.key;
  throw ParameterError(os.str());
}

WorldSpec<2> make_world_spec(const SettleScene& s) {
  WorldSpec<2> w;
  w.materials = {s.bed_material, s.wall_material};
  w.materials[0].name = "bed";
  w.materials[1].name = "wall";
  BedGenSpec b = s.bed;
  b.material = 0;
  w.particles = generate_bed(b);
  w.walls = box_walls(s.bed.width, 0.0, 1);
  auto& c = w.config;
  c.normal = s.law == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  c.rolling = s.rolling;
  c.skin = s.skin;
  c.gravity = {0.0, -s.gravity};
  c.background_damping = s.damping;
  if (s.dt_rule == "fixed") {
    c.dt.mode = TimeStepMode::fixed;
    c.dt.value = s.dt;
  } else {
    c.dt.mode = s.dt_rule == "contact" ? TimeStepMode::contact : TimeStepMode::rayleigh;
    c.dt.value = s.dt_fraction;
    c.dt.impact_speed = s.impact_speed;
  }
  return w;
}

}  // namespace qs
