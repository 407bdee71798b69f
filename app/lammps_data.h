#pragma once
// Reader for LAMMPS data files, atom_style sphere (id type diameter density x y z [ix iy iz]).
// LAMMPS 2D runs in the x-y plane: its y is quicksand's vertical. Used by the benchmark to step
// exactly the packing LAMMPS steps.

#include <string>
#include <vector>

#include "sim/world.h"

namespace qs {

struct LammpsAtom {
  long id;
  int type;
  double diameter, density, x, y;
};

struct LammpsData {
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  std::vector<LammpsAtom> atoms;  // in file order
};

/// Throws ParameterError naming the file and line on malformed input.
LammpsData read_lammps_data(const std::string& path);

/// Writes bed particles (type 1, density rho) as an atom_style sphere data file with a box
/// [0, width] x [0, height]. Refuses to overwrite an existing file.
void write_lammps_data(const std::string& path, const std::vector<ParticleSpec<2>>& particles, double width,
                       double height, double rho);

}  // namespace qs
