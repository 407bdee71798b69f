#include "app/export_mda.h"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "app/export.h"
#include "app/h5md.h"
#include "app/h5md_layout.h"
#include "sim/core.h"

namespace qs {

namespace {

constexpr double kNm = 1e9;     // nm per m
constexpr double kPs = 1e12;    // ps per s
constexpr double kNmPs = 1e-3;  // nm/ps per m/s

/// One HDF5 id, closed when it goes out of scope; an invalid id throws, naming the output.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id_ < 0) throw std::runtime_error(what);
  }
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

struct Writer {
  hid_t file;
  std::string what;

  void check(herr_t r) const {
    if (r < 0) throw std::runtime_error(what);
  }
  Id group(hid_t loc, const char* name) const {
    return Id(H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, what);
  }
  void attr_string(hid_t obj, const char* name, const std::string& v) const {
    Id t(H5Tcopy(H5T_C_S1), H5Tclose, what);
    check(H5Tset_size(t.get(), H5T_VARIABLE));
    check(H5Tset_cset(t.get(), H5T_CSET_UTF8));
    Id s(H5Screate(H5S_SCALAR), H5Sclose, what);
    Id a(H5Acreate2(obj, name, t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, what);
    const char* p = v.c_str();
    check(H5Awrite(a.get(), t.get(), &p));
  }
  void attr_strings(hid_t obj, const char* name, const std::vector<const char*>& v) const {
    Id t(H5Tcopy(H5T_C_S1), H5Tclose, what);
    check(H5Tset_size(t.get(), H5T_VARIABLE));
    check(H5Tset_cset(t.get(), H5T_CSET_UTF8));
    const hsize_t n = v.size();
    Id s(H5Screate_simple(1, &n, nullptr), H5Sclose, what);
    Id a(H5Acreate2(obj, name, t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, what);
    check(H5Awrite(a.get(), t.get(), v.data()));
  }
  void attr_int(hid_t obj, const char* name, const std::vector<int>& v, bool scalar = false) const {
    const hsize_t n = v.size();
    Id s(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose, what);
    Id a(H5Acreate2(obj, name, H5T_STD_I32LE, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, what);
    check(H5Awrite(a.get(), H5T_NATIVE_INT, v.data()));
  }
  void dataset(hid_t loc, const char* name, hid_t ftype, hid_t mtype, const std::vector<hsize_t>& dims,
               const void* data, const char* unit = nullptr) const {
    Id s(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, what);
    Id d(H5Dcreate2(loc, name, ftype, s.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose, what);
    check(H5Dwrite(d.get(), mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data));
    if (unit) attr_string(d.get(), layout::attr::kUnit, unit);
  }
};

}  // namespace

void export_mdanalysis(const std::string& h5_path, const std::string& out_path) {
  refuse_existing_output(out_path);
  const H5mdReader r(h5_path);
  const RunMeta m = r.meta();
  const auto counts = r.counts();
  require_frames(h5_path, counts.frames);
  const auto F = static_cast<std::size_t>(counts.frames), N = m.n_particles;
  const std::vector<std::int64_t> steps = r.frame_steps();
  std::vector<double> times = r.frame_times();
  for (double& t : times) t *= kPs;
  const std::vector<double> tops = r.box_tops();

  std::vector<double> pos(F * N * 3, 0.0), vel(m.write_velocities ? F * N * 3 : 0, 0.0), radius(N);
  std::vector<std::uint32_t> id(N);
  std::vector<std::int32_t> species(N);
  double dmax = 0;
  for (std::size_t k = 0; k < F; ++k) {
    const Frame f = r.frame(static_cast<std::int64_t>(k));
    for (std::size_t i = 0; i < N; ++i) {
      pos[(k * N + i) * 3] = f.x[i] * kNm;
      pos[(k * N + i) * 3 + 1] = f.y[i] * kNm;
      if (!vel.empty()) {
        vel[(k * N + i) * 3] = f.vx[i] * kNmPs;
        vel[(k * N + i) * 3 + 1] = f.vy[i] * kNmPs;
      }
      if (k == 0) {
        radius[i] = f.radius[i] * kNm;
        id[i] = f.id[i];
        species[i] = f.material[i];
        dmax = std::max(dmax, 2 * f.radius[i]);
      }
    }
  }
  std::vector<double> edges(F * 9, 0.0);
  for (std::size_t k = 0; k < F; ++k) {
    edges[k * 9 + 0] = m.box_width * kNm;
    edges[k * 9 + 4] = tops[k] * kNm;
    edges[k * 9 + 8] = dmax * kNm;
  }

  const std::string what = out_path + ": cannot write the MDAnalysis export";
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  try {
    Id file(H5Fcreate(out_path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, what);
    const Writer w{file.get(), what};
    using namespace layout;
    {
      Id h5md = w.group(file.get(), kH5md);
      w.attr_int(h5md.get(), attr::kVersion, {1, 1});
      Id author = w.group(h5md.get(), kAuthor);
      w.attr_string(author.get(), attr::kName, kAuthorName);
      Id creator = w.group(h5md.get(), kCreator);
      w.attr_string(creator.get(), attr::kName, kCreatorName);
      w.attr_string(creator.get(), attr::kVersion, m.code_version);
    }
    Id particles = w.group(file.get(), kParticles);
    Id traj = w.group(particles.get(), "trajectory");
    auto element = [&](hid_t loc, const char* name, const std::vector<double>& value, const std::vector<hsize_t>& dims,
                       const char* unit) {
      Id g = w.group(loc, name);
      w.dataset(g.get(), kStep, H5T_STD_I64LE, H5T_NATIVE_INT64, {F}, steps.data());
      w.dataset(g.get(), kTime, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {F}, times.data(), "ps");
      w.dataset(g.get(), kValue, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, value.data(), unit);
    };
    {
      Id box = w.group(traj.get(), kBox);
      w.attr_int(box.get(), attr::kDimension, {3}, true);
      w.attr_strings(box.get(), attr::kBoundary, {"none", "none", "none"});
      element(box.get(), kEdges, edges, {F, 3, 3}, "nm");
    }
    element(traj.get(), kPosition, pos, {F, N, 3}, "nm");
    if (!vel.empty()) element(traj.get(), kVelocity, vel, {F, N, 3}, "nm ps-1");
    w.dataset(traj.get(), kRadius, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {N}, radius.data(), "nm");
    w.dataset(traj.get(), kId, H5T_STD_U32LE, H5T_NATIVE_UINT32, {N}, id.data());
    w.dataset(traj.get(), kSpecies, H5T_STD_I32LE, H5T_NATIVE_INT32, {N}, species.data());
  } catch (...) {
    H5Eset_auto2(H5E_DEFAULT, func, data);
    std::error_code ec;
    std::filesystem::remove(out_path, ec);
    throw;
  }
  H5Eset_auto2(H5E_DEFAULT, func, data);
}

}  // namespace qs
