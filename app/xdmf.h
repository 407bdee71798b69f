#pragma once
// The XDMF sidecar of a run file: what ParaView (and VisIt) open to show the particles.
//
// Design note: ParaView 5.11's XDMF 3 readers (Xdmf3ReaderS, the one OpenDataFile picks, and
// Xdmf3ReaderT) crash on HyperSlab data items and on a Polyvertex topology without connectivity,
// so the sidecar uses neither. H5MD keeps each time series in one [F][N][...] dataset, and XDMF
// needs one [N][...] dataset per frame: a second small HDF5 file, <run>.xdmf.h5, holds one HDF5
// virtual dataset per frame and series (a mapping onto row k of the run file's dataset, no data
// copied) and the connectivity 0..N-1. Both files are rewritten atomically (temp file, rename) at
// every flush, so they always describe the flushed frames. The run file is referenced relative to
// the sidecar's folder (HDF5 resolves virtual sources there too), so the folder can be moved.
//
//   run.xdmf      Xdmf 3.0: a temporal collection, one Uniform grid per frame: Time, Polyvertex
//                 topology (run.xdmf.h5:/connectivity), geometry XY (run.xdmf.h5:/position/<k>),
//                 point arrays velocity (vector), angular_velocity, radius, species, id
//   run.xdmf.h5   /connectivity uint32[N]; /position/<k>, /velocity/<k> float64[N][2] and
//                 /angular_velocity/<k> float64[N]: virtual, = run.h5 .../value[k]

#include <cstddef>
#include <string>
#include <vector>

namespace qs {

/// The virtual-dataset file the sidecar `xdmf_path` refers to: `xdmf_path` + ".h5".
std::string xdmf_data_path(const std::string& xdmf_path);

/// Writes `xdmf_path` and xdmf_data_path(xdmf_path) for the run file `h5_path` with
/// `n_particles` particles and the frames at `times` (rows_on_disk >= times.size() is the first
/// extent of the run file's per-frame datasets). Throws std::runtime_error naming the file.
void write_xdmf_files(const std::string& h5_path, const std::string& xdmf_path, std::size_t n_particles,
                      const std::vector<double>& times, std::size_t rows_on_disk, bool velocities);

}  // namespace qs
