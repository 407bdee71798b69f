#pragma once
// Rigid plane walls, as the simulator holds them after set-up.
//
// Design note: a wall is geometry only (a point, a unit normal towards the particles, a material);
// it has no state of its own that evolves: the contact history of particle-wall contacts is the
// ContactList's (contacts.h), the force on each wall is an output of the last step. So a wall's
// saved state is empty and a World rebuilt from the same spec has the same walls.

#include <string>

#include "sim/core.h"

namespace qs {

template <int D>
struct Wall {
  VecD<D> point{};   // a point of the plane, m
  VecD<D> normal{};  // unit normal towards the particles
  int material = 0;
  std::string name;

  /// Signed distance of the point (x, y) from the plane, m, in the kernels' type T (the one touch
  /// test for walls: a particle of radius r touches when r - distance > 0).
  template <class T>
  T distance(T x, T y) const {
    return (x - static_cast<T>(point[0])) * static_cast<T>(normal[0]) +
           (y - static_cast<T>(point[1])) * static_cast<T>(normal[1]);
  }
};

}  // namespace qs
