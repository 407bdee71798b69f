#pragma once
// The World's full state in a state file (run checkpoints, bed-preparation checkpoints): the
// particles as the World was built (radius, material, position, by id), then World::State.
// One place for the field list; a World rebuilt from it with the same spec continues bitwise.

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
  const auto st = world.save_state();
  w.pod(st.step);
  w.pod(st.time);
  w.vec(st.id);
  for (int d = 0; d < 2; ++d) {
    w.vec(st.x[d]);
    w.vec(st.v[d]);
    w.vec(st.x_build[d]);
  }
  w.vec(st.w[0]);
  w.vec(st.acc);
  w.vec(st.nb_start);
  w.vec(st.nb_j);
  w.vec(st.near_wall);
  w.vec(st.hist_xi);
  w.vec(st.hist_psi);
  w.vec(st.wall_xi);
  w.vec(st.wall_psi);
  w.pod(st.builds);
  w.pod(st.energy_ref);
  w.pod(st.pe_ref_height);
  w.pod<std::uint8_t>(st.energy_ref_set);
}

/// Reads what write_world wrote; `spec_of` makes the WorldSpec from the stored particles. The
/// particle specs are checked (finite, positive radii, known material) before the World is
/// built, and load_state checks the state's shapes against it (ParameterError naming `r`'s file).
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
  World<2, double>::State st;
  st.step = r.pod<std::int64_t>();
  st.time = r.pod<double>();
  st.id = r.vec<std::uint32_t>();
  for (int d = 0; d < 2; ++d) {
    st.x[d] = r.vec<double>();
    st.v[d] = r.vec<double>();
    st.x_build[d] = r.vec<double>();
  }
  st.w[0] = r.vec<double>();
  st.acc = r.vec<ForceAcc<double>>();
  st.nb_start = r.vec<std::uint32_t>();
  st.nb_j = r.vec<std::uint32_t>();
  st.near_wall = r.vec<std::uint32_t>();
  st.hist_xi = r.vec<double>();
  st.hist_psi = r.vec<double>();
  st.wall_xi = r.vec<double>();
  st.wall_psi = r.vec<double>();
  st.builds = r.pod<std::int64_t>();
  st.energy_ref = r.pod<double>();
  st.pe_ref_height = r.pod<double>();
  st.energy_ref_set = r.pod<std::uint8_t>() != 0;
  if (st.step < 0 || !std::isfinite(st.time)) throw StateFileError(r.path(), "invalid step or time");
  // every shape and index against the World, before load_state trusts them
  const std::size_t n = expected_particles, pairs = st.nb_j.size();
  auto shape = [&](const char* what, std::size_t got, std::size_t want) {
    if (got != want)
      throw StateFileError(r.path(), std::string("state field ") + what + " has " + std::to_string(got) +
                                         " entries, expected " + std::to_string(want));
  };
  for (int d = 0; d < 2; ++d) {
    shape("x", st.x[d].size(), n);
    shape("v", st.v[d].size(), n);
    shape("x_build", st.x_build[d].size(), n);
  }
  shape("w", st.w[0].size(), n);
  shape("id", st.id.size(), n);
  shape("acc", st.acc.size(), n);
  shape("nb_start", st.nb_start.size(), n + 1);
  shape("hist_xi", st.hist_xi.size(), pairs);
  if (!st.hist_psi.empty()) shape("hist_psi", st.hist_psi.size(), pairs);
  const std::size_t nw = world.num_walls();
  shape("wall_xi", st.wall_xi.size(), n * nw);
  if (!st.wall_psi.empty()) shape("wall_psi", st.wall_psi.size(), n * nw);
  if (st.nb_start.front() != 0 || st.nb_start.back() != pairs)
    throw StateFileError(r.path(), "state field nb_start does not span the pair list");
  for (std::size_t i = 0; i < n; ++i)
    if (st.nb_start[i] > st.nb_start[i + 1] || st.id[i] >= n)
      throw StateFileError(r.path(), "state: particle " + std::to_string(i) + " has an invalid id or pair range");
  for (const std::uint32_t j : st.nb_j)
    if (j >= n) throw StateFileError(r.path(), "state: a neighbour index is out of range");
  for (const std::uint32_t k : st.near_wall)
    if (k >= n * nw) throw StateFileError(r.path(), "state: a wall contact index is out of range");
  try {
    world.load_state(st);
  } catch (const ParameterError& e) {
    throw StateFileError(r.path(), std::string("state does not fit the scene: ") + e.what());
  }
  return world;
}

}  // namespace qs
