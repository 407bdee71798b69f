#pragma once
// Export of a run file (app/h5md.h) to an H5MD file that MDAnalysis (2.4, Debian 12) reads.
//
// Design note: run.h5 stays 2D and SI, which is what the simulation is. MDAnalysis' H5MD reader
// accepts only 3-dimensional boxes, length units in nm/Angstrom/pm/fm, a time-dependent
// box/edges/value [F][3][3], and reads every /observables group as one [F] series; so this export
// writes what it needs, not a copy of run.h5:
//
//   <out>.h5md                 (MDAnalysis picks its H5MD reader by the .h5md extension)
//   /h5md                      +version [1,1]; author +name; creator +name = "quicksand", +version
//   /particles/trajectory      (MDAnalysis' own group name, so Universe("<out>.h5md") needs no topology)
//     box                      +dimension = 3, +boundary = ["none","none","none"]
//       edges                  step int64[F], time float64[F] (ps), value float64[F][3][3] (nm):
//                              diag(W, top_k, the largest diameter), top_k the run's box top
//     position                 step, time (ps), value float64[F][N][3] (nm): x, y, z = 0
//     velocity                 step, time (ps), value float64[F][N][3] (nm ps-1): vx, vy, 0
//     radius                   float64[N] (nm); id uint32[N]; species int32[N] (not read by MDAnalysis)
// Units: 1 m = 1e9 nm, 1 s = 1e12 ps, 1 m/s = 1e-3 nm/ps. Strings are variable-length UTF-8.
// Velocities are written only if the run wrote them.

#include <string>

namespace qs {

/// Writes `out_path` (refused if it exists) from every flushed frame of `h5_path`.
void export_mdanalysis(const std::string& h5_path, const std::string& out_path);

}  // namespace qs
