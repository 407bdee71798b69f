// H5mdWriter (app/h5md.h): creates run.h5 with the layout (app/h5md_layout.h), appends frames
// and samples in SWMR mode, resumes a file, and records the result.
#include <algorithm>
#include <array>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "app/h5md.h"
#include "app/h5md_hdf5.h"
#include "app/h5md_layout.h"
#include "app/xdmf.h"
#include "sim/core.h"

namespace qs {

using namespace h5;
using namespace layout;

namespace {

constexpr std::size_t kSampleBuffer = 1024;

std::string xdmf_path_for(const std::string& h5_path) {
  const std::string ext = ".h5";
  if (h5_path.size() > ext.size() && h5_path.compare(h5_path.size() - ext.size(), ext.size(), ext) == 0)
    return h5_path.substr(0, h5_path.size() - ext.size()) + ".xdmf";
  return h5_path + ".xdmf";
}

/// Opens an existing file read-write, clearing the "open for writing" mark a killed writer leaves.
hid_t open_rdwr_clearing(const std::string& path) {
  Handle fapl = latest_fapl();
  hbool_t clear = true;
  if (H5Pset(fapl.get(), "clear_status_flags", &clear) < 0) H5Eclear2(H5E_DEFAULT);  // private (h5clear's) property
  return H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get());
}

/// One open extendible dataset and its number of rows.
struct Series {
  SeriesSpec spec;
  Handle d;
  hsize_t rows = 0;

  void append(const void* buf, hsize_t n) {
    if (n == 0) return;
    std::vector<hsize_t> dims{rows + n}, start{rows}, count{n};
    for (hsize_t r : spec.row) {
      dims.push_back(r);
      start.push_back(0);
      count.push_back(r);
    }
    check(H5Dset_extent(d.get(), dims.data()), "extend " + spec.path);
    Handle fs = own(H5Dget_space(d.get()), H5Sclose, "H5Dget_space");
    check(H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
          "H5Sselect_hyperslab");
    Handle ms = simple_space(count);
    check(H5Dwrite(d.get(), spec.mem_type, ms.get(), fs.get(), H5P_DEFAULT, buf), "write " + spec.path);
    rows += n;
  }
  void truncate(hsize_t n) {
    std::vector<hsize_t> dims{n};
    for (hsize_t r : spec.row) dims.push_back(r);
    check(H5Dset_extent(d.get(), dims.data()), "truncate " + spec.path);
    rows = n;
  }
};

}  // namespace

double box_top(double previous, const Frame& f) {
  double top = previous;
  for (std::size_t i = 0; i < f.y.size() && i < f.radius.size(); ++i) top = std::max(top, f.y[i] + f.radius[i]);
  return top;
}

struct H5mdWriter::Impl {
  std::string path;
  RunMeta meta;
  Handle file;
  std::vector<Series> series;  // series_layout(meta) order
  Series *f_step = nullptr, *f_time = nullptr, *box = nullptr, *pos = nullptr, *vel = nullptr, *angvel = nullptr,
         *coord = nullptr, *c_offset = nullptr, *c_count = nullptr;
  std::vector<Series*> walls;
  Series *s_step = nullptr, *s_time = nullptr, *s_depth = nullptr, *s_vel = nullptr, *s_acc = nullptr,
         *s_force = nullptr, *s_contacts = nullptr;
  Series *c_pair = nullptr, *c_wall = nullptr, *c_fn = nullptr, *c_ft = nullptr, *c_delta = nullptr;
  Handle id, species, radius, committed;
  std::vector<std::uint32_t> ids;  // of the first frame
  std::vector<double> times;       // of every frame (for the XDMF sidecar)
  double top = 0;                  // box top so far (m): box_top over the frames written
  std::int64_t frames = 0, contacts = 0, samples_written = 0;
  std::vector<KinematicsSample> pending;  // samples not written yet
  bool closed = false;

  /// Opens every dataset (file already in SWMR write mode) and sets the row counts to `c`.
  void open_all(const H5mdCounts& c) {
    series.clear();
    walls.clear();
    for (auto& s : series_layout(meta)) {
      Series x{s, open_dataset(file.get(), s.path), 0};
      x.rows = static_cast<hsize_t>(s.clock == Clock::frame    ? c.frames
                                    : s.clock == Clock::sample ? c.samples
                                                               : c.contacts);
      series.push_back(std::move(x));
    }
    auto find = [&](const std::string& p) -> Series* {
      for (auto& s : series)
        if (s.spec.path == p) return &s;
      return nullptr;
    };
    f_step = find(path::frame_step);
    f_time = find(path::frame_time);
    box = find(path::value(path::box_edges));
    pos = find(path::value(path::position));
    vel = find(path::value(path::velocity));
    angvel = find(path::value(path::angular_velocity));
    for (const auto& w : meta.wall_names) walls.push_back(find(path::value(path::wall_force(w))));
    coord = find(path::value(path::coordination));
    c_offset = find(path::value(path::contact_offset));
    c_count = find(path::value(path::contact_count));
    s_step = find(path::sample_step);
    s_time = find(path::sample_time);
    s_depth = find(path::value(path::intruder_element(kDepth)));
    s_vel = find(path::value(path::intruder_element(kVelocity)));
    s_acc = find(path::value(path::intruder_element(kAcceleration)));
    s_force = find(path::value(path::intruder_element(kForce)));
    s_contacts = find(path::value(path::intruder_element(kContacts)));
    c_pair = find(path::contact_pair);
    c_wall = find(path::contact_wall);
    c_fn = find(path::contact_fn);
    c_ft = find(path::contact_ft);
    c_delta = find(path::contact_delta);
    id = open_dataset(file.get(), path::id);
    species = open_dataset(file.get(), path::species);
    radius = open_dataset(file.get(), path::radius);
    committed = open_dataset(file.get(), path::committed);
    frames = c.frames;
    samples_written = c.samples;
    contacts = c.contacts;
  }

  void write_pending() {
    if (pending.empty()) return;
    const std::size_t n = pending.size();
    std::vector<std::int64_t> step(n);
    std::vector<double> time(n), depth(n), v(n), a(n), f(n);
    std::vector<std::int32_t> nc(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& s = pending[i];
      step[i] = s.step;
      time[i] = s.time;
      depth[i] = s.depth;
      v[i] = s.velocity;
      a[i] = s.acceleration;
      f[i] = s.force;
      nc[i] = s.contacts;
    }
    s_depth->append(depth.data(), n);
    s_vel->append(v.data(), n);
    s_acc->append(a.data(), n);
    s_force->append(f.data(), n);
    s_contacts->append(nc.data(), n);
    s_step->append(step.data(), n);
    s_time->append(time.data(), n);
    samples_written += static_cast<std::int64_t>(n);
    pending.clear();
  }

  void flush() {
    write_pending();
    for (auto& s : series) check(H5Dflush(s.d.get()), "flush " + s.spec.path);
    for (hid_t d : {id.get(), species.get(), radius.get()}) check(H5Dflush(d), "flush particle data");
    // Only now that every row is in the file do the counts say so.
    const std::array<std::int64_t, 3> c{frames, samples_written, contacts};
    check(H5Dwrite(committed.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data()), "write committed");
    check(H5Dflush(committed.get()), "flush committed");
    check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "H5Fflush");
    write_xdmf_files(path, xdmf_path_for(path), meta.n_particles, times, static_cast<std::size_t>(frames),
                     meta.write_velocities);
  }

  /// Drops every handle without flushing.
  void release() {
    series.clear();
    for (Handle* h : {&id, &species, &radius, &committed, &file}) h->reset();
    closed = true;
  }

  void close() {
    if (closed) return;
    flush();
    series.clear();
    id.close("close id");
    species.close("close species");
    radius.close("close radius");
    committed.close("close committed");
    file.close("close the file");
    closed = true;
  }
};

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
H5mdWriter::H5mdWriter(H5mdWriter&&) noexcept = default;
H5mdWriter& H5mdWriter::operator=(H5mdWriter&& o) noexcept {
  if (this != &o) {
    try {
      if (impl_) impl_->close();
    } catch (...) {
    }
    impl_ = std::move(o.impl_);
  }
  return *this;
}
H5mdWriter::~H5mdWriter() {
  if (!impl_) return;
  QuietErrors q;
  try {
    impl_->close();
  } catch (...) {
  }
}

H5mdWriter::Impl& H5mdWriter::impl() const {
  if (!impl_) throw std::logic_error("H5mdWriter: used after move");
  if (impl_->closed) throw std::logic_error("H5mdWriter: " + impl_->path + " is closed");
  return *impl_;
}

namespace {
template <class F>
auto with_path(const std::string& path, F&& f) -> decltype(f()) {
  QuietErrors q;
  try {
    return f();
  } catch (const H5Failure& e) {
    throw IoError(path + ": HDF5: " + e.what());
  }
}
}  // namespace

H5mdWriter H5mdWriter::create(const std::string& path, const RunMeta& meta) {
  validate_meta(path, meta);
  std::error_code ec;
  if (std::filesystem::exists(path, ec) || ec)
    throw ParameterError(path + ": output file exists; refusing to overwrite it");
  return with_path(path, [&] {
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    impl->meta = meta;
    Handle fapl = latest_fapl();
    Handle fcpl = creation_plist(H5P_FILE_CREATE);
    // made under a temporary name and renamed once the layout is on disk in SWMR mode, so a kill
    // at any moment leaves either no file or one that opens (the folder is this run's: a leftover
    // temporary from a killed run is removed)
    const std::string tmp = path + ".creating";
    std::filesystem::remove(tmp, ec);
    const hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, fcpl.get(), fapl.get());
    if (f < 0) {
      const std::string msg = hdf5_message();
      throw ParameterError(path + ": cannot create the output file (" + msg + ")");
    }
    impl->file = Handle(f, H5Fclose);
    try {
      create_layout(f, meta);
      check(H5Fstart_swmr_write(f), "H5Fstart_swmr_write");
      impl->open_all({});
      check(H5Fflush(f, H5F_SCOPE_GLOBAL), "H5Fflush");
      if (std::filesystem::exists(path, ec))
        throw ParameterError(path + ": output file exists; refusing to overwrite it");
      std::filesystem::rename(tmp, path);
    } catch (...) {
      impl->release();
      std::filesystem::remove(tmp, ec);
      throw;
    }
    return H5mdWriter(std::move(impl));
  });
}

H5mdWriter H5mdWriter::reopen(const std::string& path, const Counts& keep) {
  QuietErrors q;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ParameterError(path + ": cannot resume: no such file");
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  const hid_t f = open_rdwr_clearing(path);
  if (f < 0)
    throw ParameterError(path + ": cannot open for resuming (" + hdf5_message() +
                         "; HDF5 locks a file another program has open: close it there, e.g. in ParaView or h5py)");
  impl->file = Handle(f, H5Fclose);
  try {
    const std::string missing = missing_object(f);
    if (!missing.empty()) throw ParameterError(path + ": not a quicksand output file: missing " + missing);
    impl->meta = read_meta(f);
    const H5mdCounts have = read_counts(f, impl->meta, false);
    auto bad = [&](const std::string& what) { throw ParameterError(path + ": cannot resume: " + what); };
    if (keep.frames < 0 || keep.samples < 0 || keep.contacts < 0) bad("negative counts to keep");
    if (keep.frames > have.frames || keep.samples > have.samples || keep.contacts > have.contacts)
      bad("asked to keep " + std::to_string(keep.frames) + " frames, " + std::to_string(keep.samples) + " samples, " +
          std::to_string(keep.contacts) + " contacts; the file has " + std::to_string(have.frames) + ", " +
          std::to_string(have.samples) + ", " + std::to_string(have.contacts) + " (as of its last flush)");
    if (impl->meta.write_contacts) {
      std::int64_t expect = have.contacts;
      if (keep.frames < have.frames) {
        Handle off = open_dataset(f, path::value(path::contact_offset));
        expect = read_rows<std::int64_t>(off.get(), H5T_NATIVE_INT64, static_cast<hsize_t>(keep.frames), 1).at(0);
      }
      if (keep.contacts != expect)
        bad("frame " + std::to_string(keep.frames) + " starts at contact " + std::to_string(expect) + ", not " +
            std::to_string(keep.contacts));
    } else if (keep.contacts != 0) {
      bad("the file has no contacts");
    }
    // Truncate everything to `keep`, record it, then write on in SWMR mode.
    for (const auto& s : series_layout(impl->meta)) {
      Series x{s, open_dataset(f, s.path), 0};
      x.truncate(static_cast<hsize_t>(s.clock == Clock::frame    ? keep.frames
                                      : s.clock == Clock::sample ? keep.samples
                                                                 : keep.contacts));
    }
    {
      Handle c = open_dataset(f, path::committed);
      const std::array<std::int64_t, 3> v{keep.frames, keep.samples, keep.contacts};
      check(H5Dwrite(c.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write committed");
    }
    check(H5Fflush(f, H5F_SCOPE_GLOBAL), "H5Fflush");
    check(H5Fstart_swmr_write(f), "H5Fstart_swmr_write");
    impl->open_all(keep);
    impl->times = read_rows<double>(impl->f_time->d.get(), H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(keep.frames));
    if (keep.frames > 0) {
      impl->ids = read_rows<std::uint32_t>(impl->id.get(), H5T_NATIVE_UINT32, 0, impl->meta.n_particles);
      impl->top =
          read_rows<double>(impl->box->d.get(), H5T_NATIVE_DOUBLE, static_cast<hsize_t>(keep.frames - 1), 1).at(1);
    }
    impl->flush();
  } catch (const H5Failure& e) {
    throw IoError(path + ": HDF5: " + e.what());
  }
  return H5mdWriter(std::move(impl));
}

void H5mdWriter::write_result(const std::string& path, const std::vector<std::pair<std::string, std::string>>& attrs,
                              const std::set<std::string>& text_keys) {
  QuietErrors q;
  Handle fapl = latest_fapl();
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get());
  if (f < 0) throw ParameterError(path + ": cannot open to write the result (" + hdf5_message() + ")");
  Handle file(f, H5Fclose);
  try {
    if (!exists(f, path::h5md)) throw ParameterError(path + ": not an H5MD file: missing " + path::h5md);
    Handle g = exists(f, path::result) ? open_group(f, path::result) : make_group(f, path::result, true);
    for (const auto& [k, v] : attrs) {
      if (k.empty()) throw ParameterError(path + ": empty result key");
      if (H5Aexists(g.get(), k.c_str()) > 0) check(H5Adelete(g.get(), k.c_str()), "replace result '" + k + "'");
      attr_typed(g.get(), k, v, text_keys.count(k) > 0);
    }
    g.close("close /result");
    file.close("close the file");
  } catch (const H5Failure& e) {
    throw IoError(path + ": HDF5: " + e.what());
  }
}

void H5mdWriter::write_frame(const Frame& fr) {
  Impl& m = impl();
  const std::size_t n = m.meta.n_particles;
  auto bad = [&](const std::string& what) {
    throw ParameterError(m.path + ": frame at step " + std::to_string(fr.step) + ": " + what);
  };
  if (fr.id.size() != n) bad("has " + std::to_string(fr.id.size()) + " particles, the file has " + std::to_string(n));
  if (fr.material.size() != n || fr.radius.size() != n || fr.x.size() != n || fr.y.size() != n)
    bad("material, radius, x, y must each have one entry per particle");
  if (m.meta.write_velocities && (fr.vx.size() != n || fr.vy.size() != n || fr.w.size() != n))
    bad("vx, vy, w must each have one entry per particle");
  for (std::size_t i = 1; i < n; ++i)
    if (!(fr.id[i - 1] < fr.id[i])) bad("particles are not ordered by id (at index " + std::to_string(i) + ")");
  if (!m.ids.empty() && fr.id != m.ids) bad("particle ids differ from the first frame's");
  const std::size_t nw = m.meta.wall_names.size();
  if (fr.wall_fx.size() != nw || fr.wall_fy.size() != nw)
    bad("wall_fx, wall_fy must have one entry per wall (" + std::to_string(nw) + ")");
  std::int64_t pp = 0;
  for (const auto& c : fr.contacts) {
    if (c.wall && c.j >= nw) bad("wall contact with wall index " + std::to_string(c.j) + " out of range");
    if (!c.wall) ++pp;
  }

  with_path(m.path, [&] {
    if (m.ids.empty()) {
      std::vector<std::int32_t> sp(fr.material.begin(), fr.material.end());
      check(H5Dwrite(m.id.get(), H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, fr.id.data()), "write id");
      check(H5Dwrite(m.species.get(), H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, sp.data()), "write species");
      check(H5Dwrite(m.radius.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, fr.radius.data()),
            "write radius");
      m.ids = fr.id;
    }
    std::vector<double> buf(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      buf[2 * i] = fr.x[i];
      buf[2 * i + 1] = fr.y[i];
    }
    m.pos->append(buf.data(), 1);
    m.top = box_top(m.frames == 0 ? m.meta.box_height : m.top, fr);
    const std::array<double, 2> edges{m.meta.box_width, m.top};
    m.box->append(edges.data(), 1);
    if (m.meta.write_velocities) {
      for (std::size_t i = 0; i < n; ++i) {
        buf[2 * i] = fr.vx[i];
        buf[2 * i + 1] = fr.vy[i];
      }
      m.vel->append(buf.data(), 1);
      m.angvel->append(fr.w.data(), 1);
    }
    for (std::size_t w = 0; w < nw; ++w) {
      const std::array<double, 2> f{fr.wall_fx[w], fr.wall_fy[w]};
      m.walls[w]->append(f.data(), 1);
    }
    const double z = 2.0 * static_cast<double>(pp) / static_cast<double>(n);
    m.coord->append(&z, 1);
    if (m.meta.write_contacts) {
      const std::size_t nc = fr.contacts.size();
      std::vector<std::uint32_t> pair(2 * nc);
      std::vector<std::uint8_t> wall(nc);
      std::vector<double> fn(nc), ft(nc), delta(nc);
      for (std::size_t c = 0; c < nc; ++c) {
        const auto& k = fr.contacts[c];
        pair[2 * c] = k.i;
        pair[2 * c + 1] = k.j;
        wall[c] = k.wall ? 1 : 0;
        fn[c] = k.fn;
        ft[c] = k.ft;
        delta[c] = k.delta;
      }
      m.c_pair->append(pair.data(), nc);
      m.c_wall->append(wall.data(), nc);
      m.c_fn->append(fn.data(), nc);
      m.c_ft->append(ft.data(), nc);
      m.c_delta->append(delta.data(), nc);
      const std::int64_t off = m.contacts, cnt = static_cast<std::int64_t>(nc);
      m.c_offset->append(&off, 1);
      m.c_count->append(&cnt, 1);
      m.contacts += cnt;
    }
    m.f_step->append(&fr.step, 1);
    m.f_time->append(&fr.time, 1);
    m.times.push_back(fr.time);
    ++m.frames;
  });
}

void H5mdWriter::write_sample(const KinematicsSample& s) {
  Impl& m = impl();
  m.pending.push_back(s);
  if (m.pending.size() >= kSampleBuffer) with_path(m.path, [&] { m.write_pending(); });
}

void H5mdWriter::flush() {
  Impl& m = impl();
  with_path(m.path, [&] { m.flush(); });
}

void H5mdWriter::close() {
  if (!impl_ || impl_->closed) return;
  with_path(impl_->path, [&] { impl_->close(); });
}

H5mdWriter::Counts H5mdWriter::counts() const {
  const Impl& m = impl();
  return {m.frames, m.samples_written + static_cast<std::int64_t>(m.pending.size()), m.contacts};
}

const std::string& H5mdWriter::path() const {
  if (!impl_) throw std::logic_error("H5mdWriter: used after move");
  return impl_->path;
}

std::string H5mdWriter::xdmf_path() const { return xdmf_path_for(path()); }

}  // namespace qs
