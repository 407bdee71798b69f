#pragma once
// Reader for LAMMPS data files, atom_style sphere (id type diameter density x y z [ix iy iz]).
// LAMMPS 2D runs in the x-y plane: its y is quicksand's vertical. Used by the benchmark to step
// exactly the packing LAMMPS steps.

#include <string>
#include <vector>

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

}  // namespace qs
