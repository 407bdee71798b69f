#pragma once
// HDF5 output of a run in the H5MD 1.1 layout (https://www.nongnu.org/h5md/h5md.html), its reader,
// and the XDMF sidecar (app/xdmf.h) that lets ParaView open the particles. docs/h5md.md describes
// the layout for users. The code: app/h5md_hdf5.{h,cpp} (HDF5 handles and typed helpers),
// app/h5md_layout.{h,cpp} (every path and attribute name, once; creating, checking and reading
// the layout), app/h5md_writer.cpp, app/h5md_reader.cpp.
//
// Design note: the simulator (sim/) knows nothing about files; it hands Frames and
// KinematicsSamples to the writer. The whole layout is created up front, then the file is
// switched to SWMR write mode (HDF5 1.10): a run killed at any moment leaves a file that opens
// (H5F_ACC_SWMR_READ, or h5py.File(path, "r", swmr=True)) and is complete up to its last flush().
// flush() records the flushed counts in /quicksand/committed *after* every dataset is flushed, and
// H5mdReader reads exactly those; rows appended after the last flush are ignored (and truncated
// by reopen()). A cleanly closed file opens with any HDF5 reader.
//
// Layout (N particles, F frames, S samples, C contacts in all frames; "element" = H5MD
// time-dependent group {step int64[F], time float64[F], value}; every element sampled per frame
// hard-links its step/time to /particles/all/position/{step,time}, every intruder observable to
// /observables/intruder/depth/{step,time}):
//
//   /h5md                       +version int32[2] = {1,1}
//     author                    +name = "quicksand user"
//     creator                   +name = "quicksand", +version = code_version
//     modules/units             +version int32[2] = {1,0}, +system = "SI"
//   /particles/all
//     box                       +dimension = 2, +boundary = ["none","none"] (walls, not periodic)
//       edges                   element, value float64[F][2] = {W, top_k} (m): the container,
//                               top_k = box_top(top_{k-1}, frame k) >= every particle top so far
//     position                  element, value float64[F][N][2]  (m)
//     velocity                  element, value float64[F][N][2]  (m s-1)    (if write_velocities)
//     angular_velocity          element, value float64[F][N]     (rad s-1)  (if write_velocities)
//     id                        uint32[N]   persistent particle id (rows ordered by id)
//     species                   int32[N]    material index
//     radius                    float64[N]  (m)
//   /observables
//     intruder/{depth,velocity,acceleration,force,contacts}   elements, value [S]
//                               (m, m s-1, m s-2, N; contacts int32), down positive
//     walls/<wall_name>/force   element, value float64[F][2] (N)   (if there are walls)
//     coordination_number       element, value float64[F] = 2 * particle-particle contacts / N
//   /contacts                   (not H5MD: a ragged table, only if write_contacts)
//     offset                    element, value int64[F]: row of the frame's first contact
//     count                     element, value int64[F]: number of contacts of the frame
//     pair                      uint32[C][2]  (i, j): particle ids, or (i, wall index) if wall = 1
//     wall                      uint8[C]      1 if j is a wall index
//     fn, ft, delta             float64[C]    normal force, tangential force along perp(n) (N), overlap (m)
//                               frame t is rows [offset[t], offset[t] + count[t])
//   /parameters                 +<scene key> = value, one per resolved key, in order: float64 or
//                               int64 for numbers, an h5py-style bool enum for true/false, a string
//                               otherwise (and for RunMeta::text_parameters)
//                               +code_version, +seed uint64, +intruder_id uint32, +z_surface (m),
//                               +dt (s), +write_contacts uint8, +write_velocities uint8
//                               scene_text (string dataset, scene file verbatim),
//                               material_names, wall_names (string datasets [M], [W])
//   /quicksand                  +format_version int32 = 2, +initial_box float64[2] = RunMeta {W, H}
//     committed                 int64[3] = {frames, samples, contacts} at the last flush()
//   /result                     (after the run, write_result) +<key> = value, typed as /parameters
//
// Strings are variable-length UTF-8 (H5MD's rule; h5py reads them as str). Chunked, extendible (H5S_UNLIMITED along the
// first axis), uncompressed. Errors: ParameterError (sim/core.h) for refused input and for files
// that are not readable quicksand output, naming the file; std::runtime_error for HDF5 I/O failures.

#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "sim/frame.h"

namespace qs {

/// Everything about a run that does not change over time.
struct RunMeta {
  std::vector<std::pair<std::string, std::string>> parameters;  // every resolved scene key -> value
  /// Keys of `parameters` stored as strings even where the value reads as a number or boolean
  /// (text keys such as `name`); every other value is stored as a number or boolean if it is one.
  std::set<std::string> text_parameters;
  /// The value of scene key `key` in `parameters` ("" if absent).
  std::string parameter(const std::string& key) const {
    for (const auto& [k, v] : parameters)
      if (k == key) return v;
    return {};
  }
  std::string scene_text;  // scene file verbatim
  std::string code_version;
  std::uint64_t seed = 0;
  double box_width = 0, box_height = 0;  // m
  std::vector<std::string> material_names;
  std::vector<std::string> wall_names;  // also HDF5 group names: no '/', not "." or ".."
  std::uint32_t intruder_id = 0;
  std::size_t n_particles = 0;  // including the intruder
  bool write_contacts = false;
  bool write_velocities = true;
  double z_surface = 0;  // m
  double dt = 0;         // s

  bool operator==(const RunMeta&) const = default;
};

/// How much of each kind of time series a file holds.
struct H5mdCounts {
  std::int64_t frames = 0, samples = 0, contacts = 0;
  bool operator==(const H5mdCounts&) const = default;
};

class H5mdWriter {
 public:
  using Counts = H5mdCounts;

  /// Creates `path` with the whole layout and switches to SWMR writing. Refuses (ParameterError
  /// naming the path) if the file exists, and refuses inconsistent metadata.
  static H5mdWriter create(const std::string& path, const RunMeta& meta);

  /// Resumes a file written by create() (cleanly closed or killed): truncates every time series to
  /// `keep` (which must not exceed what the file had at its last flush, and keep.contacts must be
  /// where frame keep.frames starts) and continues appending in SWMR mode.
  static H5mdWriter reopen(const std::string& path, const Counts& keep);

  /// After close(): stores one attribute per pair in /result (created, or reused; an existing
  /// attribute of the same name is replaced), a number or boolean where the text is one (give
  /// numbers in their shortest round-trip form to keep full precision), a string otherwise and for
  /// the keys in `text_keys`.
  static void write_result(const std::string& path, const std::vector<std::pair<std::string, std::string>>& attrs,
                           const std::set<std::string>& text_keys = {});

  H5mdWriter(H5mdWriter&&) noexcept;
  H5mdWriter& operator=(H5mdWriter&&) noexcept;
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;
  ~H5mdWriter();  // close(), errors swallowed

  /// Appends one frame: positions, velocities, angular velocities, wall forces, coordination
  /// number and (if write_contacts) its contacts. The particles must be ordered by id, be
  /// n_particles of them, and keep the ids of the first frame (else ParameterError).
  void write_frame(const Frame& f);
  /// Appends one intruder sample (buffered; written at flush() or every 1024 samples).
  void write_sample(const KinematicsSample& s);
  /// Writes buffered samples, flushes every dataset, then records the counts in
  /// /quicksand/committed and rewrites the XDMF sidecar <path without .h5>.xdmf (atomically).
  void flush();
  /// flush() and release every handle. Idempotent.
  void close();

  /// What has been written (including what is not flushed yet).
  Counts counts() const;
  const std::string& path() const;
  /// The sidecar path: `path` with its ".h5" replaced by ".xdmf" (or ".xdmf" appended).
  std::string xdmf_path() const;

 private:
  struct Impl;
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  Impl& impl() const;
  std::unique_ptr<Impl> impl_;
};

/// The box top after frame `f` (m): the larger of `previous` and the highest particle top y + r
/// in f. The box of frame k is [0, W] x [0, top_k] with top_k = box_top(top_{k-1}, frame k),
/// top_{-1} = RunMeta::box_height, so it holds every particle up to that frame and never shrinks.
double box_top(double previous, const Frame& f);

/// Read-only access to a file written by H5mdWriter, also while it is being written (SWMR) or
/// after the writer was killed; sees what was flushed.
class H5mdReader {
 public:
  using Counts = H5mdCounts;

  /// Throws ParameterError naming the file and what is missing if it is not readable quicksand output.
  explicit H5mdReader(const std::string& path);
  /// The same checks on an HDF5 file already open (e.g. a file image in memory, HDF5's core
  /// driver: the H5MD fuzz target), taking ownership of `file_id` (an hid_t); `name` stands for the
  /// path in messages. Not SWMR: the file is read as it is.
  static H5mdReader from_open_file(std::int64_t file_id, const std::string& name);
  H5mdReader(H5mdReader&&) noexcept;
  H5mdReader& operator=(H5mdReader&&) noexcept;
  H5mdReader(const H5mdReader&) = delete;
  H5mdReader& operator=(const H5mdReader&) = delete;
  ~H5mdReader();

  RunMeta meta() const;
  Counts counts() const;
  /// Frame k (0 <= k < counts().frames): everything write_frame stored, contacts included; the
  /// intruder KinematicsSample stays default; vx, vy, w are empty if velocities were not written.
  Frame frame(std::int64_t k) const;
  /// Step and time of every frame.
  std::vector<std::int64_t> frame_steps() const;
  std::vector<double> frame_times() const;
  /// The box top (m) of every frame: /particles/all/box/edges/value[k][1].
  std::vector<double> box_tops() const;
  std::vector<KinematicsSample> samples() const;
  /// The /result attributes in the order written (empty if none), numbers as shortest round-trip text.
  std::vector<std::pair<std::string, std::string>> result() const;
  const std::string& path() const;

 private:
  friend void write_xdmf(const std::string& h5_path, const std::string& xdmf_path);
  struct Impl;
  explicit H5mdReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Writes the XDMF sidecar of `h5_path` (app/xdmf.h) to `xdmf_path` and `xdmf_path`.h5 for the
/// flushed frames.
void write_xdmf(const std::string& h5_path, const std::string& xdmf_path);

}  // namespace qs
