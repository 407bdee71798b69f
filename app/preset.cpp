#include "app/preset.h"

#include "app/scene.h"
#include "sim/core.h"

namespace qs {

const std::vector<Preset>& presets() {
  // The Rayleigh step scales as E^-1/2: a stiffness scale s gives s^-1/2 times fewer steps at the
  // same fraction of t_R (x 5.8 at 0.03, x 10 at 0.01). The overlaps grow as s^-2/5 (Hertz:
  // delta_max ~ (m* v^2 / (E* sqrt(R*)))^(2/5)): at E x 1e-3 and x 0.003 the zeta = 3.5 intruder
  // pushed bed grains past the 5 % overlap guard (measured, docs/trade.md), so fast stops at
  // 0.01. It keeps the 0.2 t_R step: at 0.5 t_R (its first form) the intruder crept on at 2-10
  // mm/s on the 8k bed at psi = 10 where 0.2 t_R arrests it (measured, docs/trade.md), and the
  // frozen far field measured slower than no freezing on the 8k bench.
  static const std::vector<Preset> p = {
      {"fast", "E x 0.01 (10x fewer steps at 0.2 t_R)", {{"numerics.stiffness_scale", "0.01"}}},
      {"balanced", "E x 0.03 (5.8x fewer steps at 0.2 t_R)", {{"numerics.stiffness_scale", "0.03"}}},
      {"accurate", "the reference: the real stiffness at 0.2 t_R, nothing frozen", {}},
  };
  return p;
}

const Preset& find_preset(const std::string& name) {
  std::string list;
  for (const Preset& p : presets()) {
    if (p.name == name) return p;
    list += (list.empty() ? "" : ", ") + p.name;
  }
  throw ParameterError("key 'preset' = '" + name + "' is not allowed; allowed: " + list);
}

void apply_preset(Scene& s, const std::string& name) {
  const Preset& p = find_preset(name);
  const auto given = s.explicitly_set;
  auto set = [&](const std::string& key, const std::string& value) {
    if (given.count(key)) return;
    apply_setting(s, key + "=" + value);
    s.explicitly_set = given;  // a preset's value is not an explicit key
  };
  // a preset given after another one: the keys the first one set go back to their defaults first
  const Scene defaults;
  for (const Preset& q : presets())
    for (const auto& kv : q.values)
      for (const SceneKey& k : scene_keys())
        if (k.key == kv.first) set(k.key, k.get(defaults));
  s.preset = p.name;
  for (const auto& [key, value] : p.values) set(key, value);
}

}  // namespace qs
