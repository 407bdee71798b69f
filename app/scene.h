#pragma once
// The built-in scenes and their parameter keys.
//
// Design note: every parameter of a scene is reachable by a dotted key ("bed.count",
// "bed.material.E", "time.dt_fraction", ...) through one table, which `--set key=value` uses
// now and the scene-file reader will use too. Unknown keys and unparsable values are refused
// with the key and what is allowed; ranges are checked by the simulator's own validation.

#include <functional>
#include <string>
#include <vector>

#include "sim/bed.h"
#include "sim/world.h"

namespace qs {

struct SettleScene {
  BedGenSpec bed{.count = 600, .diameter = 5e-3, .spread = 0.1, .width = 0.1};
  Material bed_material{"bed", 3.37e9, 0.15, 140.0, 0.5, 0.5, 0.0};
  Material wall_material{"wall", 3.37e9, 0.15, 140.0, 0.5, 0.5, 0.0};
  std::string law = "hertz";  // hertz | linear
  bool rolling = false;
  std::string dt_rule = "rayleigh";  // rayleigh | contact | fixed
  double dt_fraction = 0.2;          // of the Rayleigh time or contact duration
  double dt = 0.0;                   // s, for dt_rule = fixed
  double impact_speed = 1.0;         // m/s, for dt_rule = contact
  double skin = 1e-3;                // m
  double damping = 20.0;             // background damping while settling, 1/s
  double settle_speed = 1e-3;        // stop when every particle is slower, m/s
  double max_time = 1.0;             // simulated-time limit, s
  double gravity = 9.81;             // m/s^2
};

struct SceneKey {
  std::string key;
  std::string type;  // "int", "real", "bool", "string"
  std::string help;
  std::function<void(SettleScene&, const std::string&)> set;
};

const std::vector<SceneKey>& settle_scene_keys();
/// Applies "key=value"; throws ParameterError naming the key on any problem.
void apply_setting(SettleScene& s, const std::string& assignment);
/// Builds the simulator's input from the scene (validation happens in World).
WorldSpec<2> make_world_spec(const SettleScene& s);

}  // namespace qs
