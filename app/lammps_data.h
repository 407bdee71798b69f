#pragma once
// LAMMPS data files, atom_style sphere (Atoms lines "id type diameter density x y z [ix iy iz]").
// LAMMPS 2D runs in the x-y plane: its y is quicksand's vertical.
//
// Design note: read_lammps_data is the one reader of the format (the benchmark, the `bed.file`
// scene key, the fuzzer). It checks the whole file before returning: the header (atom count,
// box, no triclinic tilt), the Atoms section's style and column count, every number (finite, in
// range, nothing trailing), unique ids, the count against the header, every centre in the box.
// Every refusal is a ParameterError "FILE:LINE: what is wrong". read_lammps_bed adds the checks
// that make the atoms a quasi-2D bed quicksand can start from (one plane, one density, inside the
// walls, no overlap beyond the contact law's range) and converts it.

#include <cstdint>
#include <string>
#include <vector>

#include "sim/world.h"

namespace qs {

struct LammpsAtom {
  long id;
  int type;
  double diameter, density, x, y, z;  // m, kg/m^3, m
  long line;                          // 1-based line of the file, for messages
};

struct LammpsData {
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, zlo = 0, zhi = 0;
  std::vector<LammpsAtom> atoms;  // in file order
};

/// Throws ParameterError naming the file and line on malformed input; a folder, a device and a
/// file over kMaxDataFileBytes are refused before reading.
LammpsData read_lammps_data(const std::string& path);
/// The same on the file's text (`path` names it in messages).
LammpsData parse_lammps_data(const std::string& text, const std::string& path);
inline constexpr std::uintmax_t kMaxDataFileBytes = 4ull << 30;  // 10,000,000 atoms at ~400 bytes a line

/// Writes bed particles (type 1, density rho) as an atom_style sphere data file with a box
/// [0, width] x [0, height], every number at full precision (reads back bitwise). Refuses to
/// overwrite an existing file.
void write_lammps_data(const std::string& path, const std::vector<ParticleSpec<2>>& particles, double width,
                       double height, double rho);

/// A settled bed from a LAMMPS / LIGGGHTS data file (the scene key bed.file).
struct LammpsBed {
  std::vector<ParticleSpec<2>> particles;  // sorted by atom id; x - xlo, y - ylo; material 0, at rest
  double density = 0;                      // kg/m^3 (every atom's)
  double width = 0;                        // m, xhi - xlo: the box between the side walls
  double mean_diameter = 0;                // m
  double spread = 0;                       // max |d / mean_diameter - 1|
  std::uint64_t content_hash = 0;          // FNV-1a 64 of the file's bytes (the bed's identity)
};

/// Largest overlap accepted between two particles, or a particle and a wall, as a fraction of the
/// smaller radius: Hertz' law (and the linear spring calibrated on it) holds for overlaps small
/// against the radius; a settled bed under its own weight has ~1e-4 (the benchmark bed: 2.0e-4).
inline constexpr double kBedOverlapTolerance = 0.01;

/// read_lammps_data plus the checks of a quasi-2D bed: every z equal (one plane), one density,
/// each particle inside the side walls and above the floor (ylo) and no two overlapping, each
/// within kBedOverlapTolerance, mean diameter and spread as a scene's bed.spread (< 0.5).
LammpsBed read_lammps_bed(const std::string& path);
/// The bed checks on parsed data (content_hash left 0).
LammpsBed lammps_bed(const LammpsData& d, const std::string& path);

}  // namespace qs
