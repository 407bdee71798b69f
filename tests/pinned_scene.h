#pragma once
// The pinned reference scene (tests/test_pinned.cpp, tests/repro_compilers.sh): 80 bed particles on
// a jittered lattice in a 6.4 cm box, radii from a fixed LCG, rolling resistance on, a zeta = 2
// intruder dropped at 1 m/s, 12000 steps at 0.2 t_R (10 ms: the impact and the first splash). Built from explicit
// numbers only (no bed generator, no cache), so that only the simulator's physics moves its result.
#include <cstdint>

#include "sim/world.h"

namespace qs::test {

inline constexpr std::int64_t kPinnedSteps = 12000;

inline WorldSpec<2> pinned_scene() {
  WorldSpec<2> s;
  s.config.rolling = true;
  s.materials = {Material{"bed", 3.37e8, 0.15, 490.0, 0.5, 0.5, 0.05},
                 Material{"intruder", 210e9, 0.3, 4900.0, 0.5, 0.5, 0.05},
                 Material{"wall", 3.37e8, 0.15, 490.0, 0.5, 0.5, 0.05}};
  std::uint32_t lcg = 12345;
  auto u = [&] {  // uniform in [0, 1), Numerical Recipes' LCG
    lcg = 1664525u * lcg + 1013904223u;
    return (lcg >> 8) / 16777216.0;
  };
  for (int row = 0; row < 8; ++row)
    for (int col = 0; col < 10; ++col) {
      ParticleSpec<2> p;
      p.radius = 2.5e-3 * (0.9 + 0.2 * u());
      p.x = {0.003 + 0.0056 * col + (row % 2) * 0.0028 + 0.0002 * u(), 0.0028 + 0.0049 * row + 0.0002 * u()};
      p.v = {0.0, -0.05};
      s.particles.push_back(p);
    }
  ParticleSpec<2> q;
  q.radius = 5e-3;
  q.material = 1;
  q.x = {0.032, 0.0455};
  q.v = {0.0, -1.0};
  s.particles.push_back(q);
  s.walls = {WallSpec<2>{"floor", {0.0, 0.0}, {0.0, 1.0}, 2}, WallSpec<2>{"left", {0.0, 0.0}, {1.0, 0.0}, 2},
             WallSpec<2>{"right", {0.064, 0.0}, {-1.0, 0.0}, 2}};
  return s;
}

}  // namespace qs::test
