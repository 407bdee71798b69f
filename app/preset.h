#pragma once
// Presets: named sets of the run's numerics (the levers of the speed/accuracy trade).
//
// Design note: this file is the one place that says what `preset = "fast" | "balanced" |
// "accurate"` means. A preset is a list of scene keys and values (all numerics.*: the bed's
// preparation is never changed by a preset, so every preset runs on the same packing); setting
// the `preset` key sets each of them unless the key was given explicitly (before or after: an
// explicit key always wins). "accurate" is the reference and sets nothing, so a scene without a
// preset, or with preset = "accurate", runs exactly as before presets existed. The values were
// chosen from the physics (a softened stiffness with the Rayleigh step it allows, the frozen far
// field) and checked against the reference by `quicksand trade`; the measured cost and errors are
// in docs/trade.md.

#include <string>
#include <utility>
#include <vector>

namespace qs {

struct Scene;

struct Preset {
  std::string name;
  std::string summary;                                      // one line: what it trades
  std::vector<std::pair<std::string, std::string>> values;  // scene key, value as for --set
};

/// fast, balanced, accurate, in that order.
const std::vector<Preset>& presets();

/// The preset called `name`; ParameterError naming the key 'preset' and the allowed names otherwise.
const Preset& find_preset(const std::string& name);

/// Sets s.preset and every value of the preset whose key is not in s.explicitly_set (the preset's
/// keys are not marked explicit, so a later explicit key overrides them).
void apply_preset(Scene& s, const std::string& name);

}  // namespace qs
