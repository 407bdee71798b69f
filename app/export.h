#pragma once
// Export of a quicksand HDF5 file (app/h5md.h) to LAMMPS text dumps, for OVITO (which does not read
// H5MD) and any tool that reads LAMMPS dumps.
//
// <prefix>.dump: every frame as a LAMMPS "dump custom" snapshot
//   ITEM: TIME / <t> (s; LAMMPS read_dump skips it, OVITO shows it)
//   ITEM: TIMESTEP / <step>
//   ITEM: NUMBER OF ATOMS / <N>
//   ITEM: BOX BOUNDS ff ff pp / 0 W / 0 top / -0.01 0.01    (m; the simulation plane is z = 0;
//     top = the run file's box top of the frame, above every particle: read_dump ... box yes keeps all)
//   ITEM: ATOMS id type x y z vx vy vz radius omegaz
//     id = quicksand id + 1 (LAMMPS ids start at 1), type = species (material index) + 1,
//     x, y (m, y up), z = 0, vx, vy (m/s), vz = 0, radius (m), omegaz = angular velocity about the
//     plane normal (rad/s). Velocities are 0 if the run did not write them.
// <prefix>.contacts.dump: the contacts of every frame as a LAMMPS "dump local" snapshot
//   ITEM: TIME / <t>, ITEM: TIMESTEP / <step>
//   ITEM: NUMBER OF ENTRIES / <C>
//   ITEM: BOX BOUNDS ff ff pp / (as above)
//   ITEM: ENTRIES id1 id2 wall fn ft delta
//     id1 = LAMMPS atom id of particle i (quicksand id + 1);
//     id2 = LAMMPS atom id of particle j, or, when wall = 1, the wall index + 1 (NOT an atom id);
//     wall = 1 for a particle-wall contact, 0 for a particle-particle one;
//     fn = normal force on i (N, >= 0), ft = tangential force on i along perp(n) (N), delta = overlap (m).
//   In OVITO: load <prefix>.dump, then add a "Load trajectory" modifier with the contacts dump and map
//   id1 -> Particle Identifiers.A, id2 -> Particle Identifiers.B (bonds; fn etc. become bond
//   properties). Select and delete the bonds with wall == 1 first, or they connect to the atom whose
//   id equals the wall index + 1.
// Numbers are written in the shortest form that reads back to the same double.

#include <cstdint>
#include <string>

namespace qs {

/// The exporters' refusals, written once: ParameterError "PATH: output file exists; refusing to
/// overwrite it" if `path` exists (they never replace a file), and "H5: has no frames to export".
void refuse_existing_output(const std::string& path);
void require_frames(const std::string& h5_path, std::int64_t frames);

/// Writes <out_prefix>.dump and <out_prefix>.contacts.dump (the latter only if the run wrote
/// contacts) from every flushed frame of `h5_path`. Refuses (ParameterError naming the file) to
/// overwrite either output file, and to read a file that is not quicksand output.
void export_lammps_dump(const std::string& h5_path, const std::string& out_prefix);

/// Writes frame `frame` (negative: from the end, -1 the last) of `h5_path` as a LAMMPS data file
/// for `units si`, `dimension 2`, `atom_style sphere`: the frame's box [0, W] x [0, top] x
/// [-0.01, 0.01]; one atom type per material (type = species + 1); "Atoms # sphere" lines
/// "id type diameter density x y 0 0 0 0" (id = quicksand id + 1, density = the material's rho,
/// kg/m^3: LAMMPS' mass 4/3 pi r^3 rho is quicksand's); "Velocities" lines "id vx vy 0 0 0 omegaz"
/// if the run wrote velocities. Returns the frame index written. Refuses to overwrite out_path.
std::int64_t export_lammps_data(const std::string& h5_path, const std::string& out_path, std::int64_t frame = -1);

}  // namespace qs
