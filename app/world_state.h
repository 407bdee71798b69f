#pragma once
// The World's full state in a state file (run checkpoints, bed-preparation checkpoints): the
// particles as the World was built (radius, material, position, by id), then the World's own
// fields, owner by owner (World::save / load, which list them once; SaveFields / LoadFields in
// binio.h). A World rebuilt from it with the same spec continues bitwise.

#include <cmath>
#include <functional>
#include <vector>

#include "app/binio.h"
#include "sim/world.h"

namespace qs {

inline void write_world(BinWriter& w, const World<2, double>& world) {
  const auto& p = world.particles();
  std::vector<ParticleSpec<2>> specs(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    specs[p.id[i]].radius = p.radius[i];
    specs[p.id[i]].material = p.type[i];
    specs[p.id[i]].x = {p.x[0][i], p.x[1][i]};
  }
  w.vec(specs);
  SaveFields sf{w};
  world.save(sf);
}

/// Reads what write_world wrote; `spec_of` makes the WorldSpec from the stored particles. The
/// particle specs are checked (count, finite, positive radii, known material) before the World is
/// built, and World::load checks every field's shape and index against it; any mismatch is a
/// StateFileError naming `r`'s file.
inline World<2, double> read_world(BinReader& r,
                                   const std::function<WorldSpec<2>(std::vector<ParticleSpec<2>>)>& spec_of,
                                   std::size_t expected_particles) {
  auto specs = r.vec<ParticleSpec<2>>();
  if (specs.size() != expected_particles)
    throw StateFileError(r.path(), "holds " + std::to_string(specs.size()) + " particles, the scene has " +
                                       std::to_string(expected_particles));
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto& s = specs[i];
    if (!(s.radius > 0) || !std::isfinite(s.radius) || !std::isfinite(s.x[0]) || !std::isfinite(s.x[1]) ||
        s.material > 2)
      throw StateFileError(r.path(), "particle " + std::to_string(i) + " is invalid (radius, position or material)");
  }
  World<2, double> world(spec_of(std::move(specs)));
  try {
    LoadFields lf{r};
    world.load(lf);
  } catch (const StateFileError&) {
    throw;
  } catch (const ParameterError& e) {
    throw StateFileError(r.path(), std::string("state does not fit the scene: ") + e.what());
  }
  if (world.step_count() < 0 || !std::isfinite(world.time())) throw StateFileError(r.path(), "invalid step or time");
  return world;
}

}  // namespace qs
