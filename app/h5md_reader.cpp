// H5mdReader (app/h5md.h): reads run.h5 (also while it is written, SWMR, or after a kill) through
// the layout (app/h5md_layout.h); write_xdmf rewrites the sidecar of an existing file.
#include <cstdint>
#include <filesystem>
#include <system_error>
#include <type_traits>

#include "app/h5md.h"
#include "app/h5md_hdf5.h"
#include "app/h5md_layout.h"
#include "app/xdmf.h"
#include "sim/core.h"

namespace qs {

using namespace h5;
using namespace layout;

static_assert(std::is_same_v<hid_t, std::int64_t>, "from_open_file takes an hid_t as std::int64_t");

struct H5mdReader::Impl {
  std::string path;
  Handle file;
  bool swmr = false;
  RunMeta meta;

  [[noreturn]] void unreadable(const std::string& what) const { throw ParameterError(path + ": " + what); }

  Handle dataset(const std::string& name) const {
    Handle d = open_dataset(file.get(), name);
    if (swmr) H5Drefresh(d.get());
    return d;
  }

  template <class F>
  auto guard(F&& f) const -> decltype(f()) {
    QuietErrors q;
    try {
      return f();
    } catch (const H5Failure& e) {
      unreadable(std::string("cannot read the quicksand output: ") + e.what());
    }
  }

  // every object there, the metadata read, every dataset's shape against the others
  void check() {
    guard([&] {
      const std::string missing = missing_object(file.get());
      if (!missing.empty()) unreadable("not a quicksand output file: missing " + missing);
      meta = read_meta(file.get());
      const std::string bad_shape = shape_mismatch(file.get(), meta);
      if (!bad_shape.empty()) unreadable(bad_shape);
      return 0;
    });
  }
};

H5mdReader::H5mdReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  QuietErrors q;
  Impl& m = *impl_;
  m.path = path;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) m.unreadable("no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    m.unreadable("not an HDF5 file");
  }
  Handle fapl = latest_fapl();
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get());
  m.swmr = f >= 0;
  if (f < 0) {
    H5Eclear2(H5E_DEFAULT);
    f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  }
  if (f < 0) m.unreadable("cannot open the HDF5 file (" + hdf5_message() + ")");
  m.file = Handle(f, H5Fclose);
  m.check();
}

H5mdReader H5mdReader::from_open_file(std::int64_t file_id, const std::string& name) {
  QuietErrors q;
  auto m = std::make_unique<Impl>();
  m->path = name;
  m->file = Handle(file_id, H5Fclose);
  m->check();
  return H5mdReader(std::move(m));
}

H5mdReader::H5mdReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

H5mdReader::H5mdReader(H5mdReader&&) noexcept = default;
H5mdReader& H5mdReader::operator=(H5mdReader&&) noexcept = default;
H5mdReader::~H5mdReader() = default;

RunMeta H5mdReader::meta() const { return impl_->meta; }
const std::string& H5mdReader::path() const { return impl_->path; }

H5mdReader::Counts H5mdReader::counts() const {
  return impl_->guard([&] { return read_counts(impl_->file.get(), impl_->meta, impl_->swmr); });
}

std::vector<std::int64_t> H5mdReader::frame_steps() const {
  const auto c = counts();
  return impl_->guard([&] {
    Handle d = impl_->dataset(path::frame_step);
    return read_rows<std::int64_t>(d.get(), H5T_NATIVE_INT64, 0, static_cast<hsize_t>(c.frames));
  });
}

std::vector<double> H5mdReader::frame_times() const {
  const auto c = counts();
  return impl_->guard([&] {
    Handle d = impl_->dataset(path::frame_time);
    return read_rows<double>(d.get(), H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(c.frames));
  });
}

std::vector<double> H5mdReader::box_tops() const {
  const auto c = counts();
  return impl_->guard([&] {
    Handle d = impl_->dataset(path::value(path::box_edges));
    const auto e = read_rows<double>(d.get(), H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(c.frames));
    std::vector<double> top(static_cast<std::size_t>(c.frames));
    for (std::size_t k = 0; k < top.size(); ++k) top[k] = e[2 * k + 1];
    return top;
  });
}

Frame H5mdReader::frame(std::int64_t k) const {
  const Impl& m = *impl_;
  const auto c = counts();
  if (k < 0 || k >= c.frames)
    m.unreadable("frame " + std::to_string(k) + " out of range (the file has " + std::to_string(c.frames) + ")");
  return m.guard([&] {
    const auto row = static_cast<hsize_t>(k);
    const std::size_t n = m.meta.n_particles;
    Frame f;
    f.step = read_rows<std::int64_t>(m.dataset(path::frame_step).get(), H5T_NATIVE_INT64, row, 1).at(0);
    f.time = read_rows<double>(m.dataset(path::frame_time).get(), H5T_NATIVE_DOUBLE, row, 1).at(0);
    f.id = read_rows<std::uint32_t>(m.dataset(path::id).get(), H5T_NATIVE_UINT32, 0, n);
    const auto sp = read_rows<std::int32_t>(m.dataset(path::species).get(), H5T_NATIVE_INT32, 0, n);
    f.material.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (sp[i] < 0 || sp[i] > 255) m.unreadable("species " + std::to_string(sp[i]) + " out of range");
      f.material[i] = static_cast<std::uint8_t>(sp[i]);
    }
    f.radius = read_rows<double>(m.dataset(path::radius).get(), H5T_NATIVE_DOUBLE, 0, n);
    auto xy = read_rows<double>(m.dataset(path::value(path::position)).get(), H5T_NATIVE_DOUBLE, row, 1);
    f.x.resize(n);
    f.y.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      f.x[i] = xy[2 * i];
      f.y[i] = xy[2 * i + 1];
    }
    if (m.meta.write_velocities) {
      xy = read_rows<double>(m.dataset(path::value(path::velocity)).get(), H5T_NATIVE_DOUBLE, row, 1);
      f.vx.resize(n);
      f.vy.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        f.vx[i] = xy[2 * i];
        f.vy[i] = xy[2 * i + 1];
      }
      f.w = read_rows<double>(m.dataset(path::value(path::angular_velocity)).get(), H5T_NATIVE_DOUBLE, row, 1);
    }
    for (const auto& w : m.meta.wall_names) {
      const auto v = read_rows<double>(m.dataset(path::value(path::wall_force(w))).get(), H5T_NATIVE_DOUBLE, row, 1);
      f.wall_fx.push_back(v.at(0));
      f.wall_fy.push_back(v.at(1));
    }
    if (m.meta.write_contacts) {
      const auto off =
          read_rows<std::int64_t>(m.dataset(path::value(path::contact_offset)).get(), H5T_NATIVE_INT64, row, 1)[0];
      const auto cnt =
          read_rows<std::int64_t>(m.dataset(path::value(path::contact_count)).get(), H5T_NATIVE_INT64, row, 1)[0];
      if (off < 0 || cnt < 0 || off + cnt > c.contacts)
        m.unreadable("frame " + std::to_string(k) + ": contact rows [" + std::to_string(off) + ", " +
                     std::to_string(off + cnt) + ") beyond the " + std::to_string(c.contacts) + " contacts");
      const auto r0 = static_cast<hsize_t>(off), nc = static_cast<hsize_t>(cnt);
      const auto pair = read_rows<std::uint32_t>(m.dataset(path::contact_pair).get(), H5T_NATIVE_UINT32, r0, nc);
      const auto wall = read_rows<std::uint8_t>(m.dataset(path::contact_wall).get(), H5T_NATIVE_UINT8, r0, nc);
      const auto fn = read_rows<double>(m.dataset(path::contact_fn).get(), H5T_NATIVE_DOUBLE, r0, nc);
      const auto ft = read_rows<double>(m.dataset(path::contact_ft).get(), H5T_NATIVE_DOUBLE, r0, nc);
      const auto delta = read_rows<double>(m.dataset(path::contact_delta).get(), H5T_NATIVE_DOUBLE, r0, nc);
      f.contacts.resize(nc);
      for (std::size_t i = 0; i < nc; ++i)
        f.contacts[i] = FrameContact{pair[2 * i], pair[2 * i + 1], wall[i] != 0, fn[i], ft[i], delta[i]};
    }
    return f;
  });
}

std::vector<KinematicsSample> H5mdReader::samples() const {
  const Impl& m = *impl_;
  const auto c = counts();
  return m.guard([&] {
    const auto n = static_cast<hsize_t>(c.samples);
    const auto step = read_rows<std::int64_t>(m.dataset(path::sample_step).get(), H5T_NATIVE_INT64, 0, n);
    const auto time = read_rows<double>(m.dataset(path::sample_time).get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto depth =
        read_rows<double>(m.dataset(path::value(path::intruder_element(kDepth))).get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto v =
        read_rows<double>(m.dataset(path::value(path::intruder_element(kVelocity))).get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto a =
        read_rows<double>(m.dataset(path::value(path::intruder_element(kAcceleration))).get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto f =
        read_rows<double>(m.dataset(path::value(path::intruder_element(kForce))).get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto nc = read_rows<std::int32_t>(m.dataset(path::value(path::intruder_element(kContacts))).get(),
                                            H5T_NATIVE_INT32, 0, n);
    std::vector<KinematicsSample> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = {step[i], time[i], depth[i], v[i], a[i], f[i], nc[i]};
    return out;
  });
}

std::vector<std::pair<std::string, std::string>> H5mdReader::result() const {
  const Impl& m = *impl_;
  return m.guard([&] {
    std::vector<std::pair<std::string, std::string>> out;
    if (!exists(m.file.get(), path::result)) return out;
    Handle g = open_group(m.file.get(), path::result);
    for (const auto& name : attribute_names(g.get())) out.emplace_back(name, read_attr_text(g.get(), name));
    return out;
  });
}

void write_xdmf(const std::string& h5_path, const std::string& xdmf_path) {
  H5mdReader r(h5_path);
  const RunMeta m = r.meta();
  const std::vector<double> times = r.frame_times();
  // The HDF5 dimensions the sidecar declares are the dataset's own (a killed run may hold rows
  // beyond its last flush); the grids are the flushed frames.
  const auto rows = r.impl_->guard([&] {
    Handle d = r.impl_->dataset(path::value(path::position));
    return static_cast<std::size_t>(dataset_dims(d.get()).at(0));
  });
  QuietErrors q;
  write_xdmf_files(h5_path, xdmf_path, m.n_particles, times, rows, m.write_velocities);
}

}  // namespace qs