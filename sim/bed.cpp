#include "sim/bed.h"

#include <cmath>
#include <string>

#include "sim/random.h"

namespace qs {

void validate_bed(const BedGenSpec& b) {
  auto bad = [](const std::string& key, double v, const std::string& allowed) {
    throw ParameterError("bed." + key + " = " + std::to_string(v) + " is out of range; allowed: " + allowed);
  };
  if (b.count < 1) bad("count", b.count, "count >= 1");
  if (!(b.diameter > 0) || !std::isfinite(b.diameter)) bad("diameter", b.diameter, "> 0 (m)");
  if (!(b.spread >= 0 && b.spread < 1)) bad("spread", b.spread, "0 <= spread < 1");
  if (!(b.lattice_gap >= 0)) bad("lattice_gap", b.lattice_gap, ">= 0");
  if (!(b.speed >= 0)) bad("speed", b.speed, ">= 0 (m/s)");
  const double dmax = b.diameter * (1 + b.spread);
  if (!(b.width >= dmax * (1 + b.lattice_gap)))
    bad("width", b.width, ">= one largest particle diameter plus gap (" + std::to_string(dmax) + " m)");
}

std::vector<ParticleSpec<2>> generate_bed(const BedGenSpec& b) {
  validate_bed(b);
  Rng rng(b.seed);
  const double dmax = b.diameter * (1 + b.spread);
  const double pitch = dmax * (1 + b.lattice_gap);
  const int per_row = static_cast<int>(std::floor(b.width / pitch));
  const double x0 = 0.5 * (b.width - per_row * pitch) + 0.5 * pitch;
  std::vector<ParticleSpec<2>> out;
  out.reserve(b.count);
  for (int k = 0; k < b.count; ++k) {
    const int row = k / per_row, col = k % per_row;
    ParticleSpec<2> p;
    p.radius = 0.5 * b.diameter * (1 + b.spread * rng.uniform(-1, 1));
    const double slack = 0.5 * pitch - p.radius;  // >= 0 by construction
    p.x[0] = x0 + col * pitch + slack * rng.uniform(-1, 1);
    p.x[1] = b.floor + 0.5 * pitch + row * pitch + slack * rng.uniform(-1, 1);
    p.v[0] = b.speed * rng.uniform(-1, 1);
    p.v[1] = b.speed * rng.uniform(-1, 1);
    p.material = b.material;
    out.push_back(p);
  }
  return out;
}

std::vector<WallSpec<2>> box_walls(double width, double floor, int material) {
  return {WallSpec<2>{"floor", {0.0, floor}, {0.0, 1.0}, material},
          WallSpec<2>{"left", {0.0, 0.0}, {1.0, 0.0}, material},
          WallSpec<2>{"right", {width, 0.0}, {-1.0, 0.0}, material}};
}

}  // namespace qs
