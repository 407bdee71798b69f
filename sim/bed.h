#pragma once
// Bed generation: random, non-overlapping particles in a tall box, ready to sediment.
//
// Design note: particles are dropped onto a jittered lattice whose spacing exceeds the largest
// diameter, so no two overlap whatever the jitter; diameters are uniform in
// [d (1 - spread), d (1 + spread)]. Everything derives from the seed (random.h).

#include <cstdint>
#include <vector>

#include "sim/world.h"

namespace qs {

struct BedGenSpec {
  int count = 600;           // number of particles
  double diameter = 5e-3;    // mean diameter d_p, m
  double spread = 0.1;       // relative half-width of the uniform size distribution, in [0, 1)
  double width = 0.1;        // inner box width, m (walls at x = 0 and x = width)
  double floor = 0.0;        // floor height, m
  double lattice_gap = 0.1;  // extra lattice spacing, fraction of the largest diameter
  double speed = 0.0;        // random initial speed scale, m/s (uniform components in [-s, s])
  std::uint64_t seed = 1;
  int material = 0;
};

/// Throws ParameterError naming the key if out of range.
void validate_bed(const BedGenSpec& b);
std::vector<ParticleSpec<2>> generate_bed(const BedGenSpec& b);
/// Floor and two side walls of the box [0, width] x [floor, inf).
std::vector<WallSpec<2>> box_walls(double width, double floor, int material);

}  // namespace qs
