#include "app/h5md_layout.h"

#include <algorithm>
#include <array>

#include "app/h5md_hdf5.h"
#include "sim/core.h"

namespace qs::layout {

using namespace h5;

std::string join(std::initializer_list<std::string> parts, bool absolute) {
  std::string p;
  for (const auto& s : parts) {
    if (absolute || !p.empty()) p += '/';
    p += s;
  }
  return p;
}

const std::set<std::string>& reserved_parameter_names() {
  static const std::set<std::string> names{attr::kCodeVersion,    attr::kSeed, attr::kIntruderId,
                                           attr::kZSurface,       attr::kDt,   attr::kWriteContacts,
                                           attr::kWriteVelocities};
  return names;
}

namespace {

hsize_t frame_chunk(std::size_t bytes_per_frame) {
  const std::size_t target = 64 * 1024;
  return static_cast<hsize_t>(std::clamp<std::size_t>(target / std::max<std::size_t>(1, bytes_per_frame), 1, 1024));
}

/// Element groups (value's parent) that share a clock: they get hard links to its step/time.
std::string parent_of(const std::string& p) { return p.substr(0, p.rfind('/')); }

}  // namespace

std::vector<SeriesSpec> series_layout(const RunMeta& m) {
  using namespace path;
  const hsize_t n = m.n_particles;
  const hid_t f64 = H5T_IEEE_F64LE, i64 = H5T_STD_I64LE, d = H5T_NATIVE_DOUBLE, l = H5T_NATIVE_INT64;
  const auto F = Clock::frame, S = Clock::sample, C = Clock::contact;
  std::vector<SeriesSpec> v;
  v.push_back({frame_step, i64, l, {}, 1024, nullptr, F});
  v.push_back({frame_time, f64, d, {}, 1024, "s", F});
  v.push_back({value(position), f64, d, {n, 2}, frame_chunk(n * 16), "m", F});
  v.push_back({value(box_edges), f64, d, {2}, 1024, "m", F});
  if (m.write_velocities) {
    v.push_back({value(velocity), f64, d, {n, 2}, frame_chunk(n * 16), "m s-1", F});
    v.push_back({value(angular_velocity), f64, d, {n}, frame_chunk(n * 8), "rad s-1", F});
  }
  for (const auto& w : m.wall_names) v.push_back({value(wall_force(w)), f64, d, {2}, 1024, "N", F});
  v.push_back({value(coordination), f64, d, {}, 1024, nullptr, F});
  if (m.write_contacts) {
    v.push_back({value(contact_offset), i64, l, {}, 1024, nullptr, F});
    v.push_back({value(contact_count), i64, l, {}, 1024, nullptr, F});
  }
  v.push_back({sample_step, i64, l, {}, 1024, nullptr, S});
  v.push_back({sample_time, f64, d, {}, 1024, "s", S});
  v.push_back({value(intruder_element(kDepth)), f64, d, {}, 1024, "m", S});
  v.push_back({value(intruder_element(kVelocity)), f64, d, {}, 1024, "m s-1", S});
  v.push_back({value(intruder_element(kAcceleration)), f64, d, {}, 1024, "m s-2", S});
  v.push_back({value(intruder_element(kForce)), f64, d, {}, 1024, "N", S});
  v.push_back({value(intruder_element(kContacts)), H5T_STD_I32LE, H5T_NATIVE_INT32, {}, 1024, nullptr, S});
  if (m.write_contacts) {
    v.push_back({contact_pair, H5T_STD_U32LE, H5T_NATIVE_UINT32, {2}, 8192, nullptr, C});
    v.push_back({contact_wall, H5T_STD_U8LE, H5T_NATIVE_UINT8, {}, 8192, nullptr, C});
    v.push_back({contact_fn, f64, d, {}, 8192, "N", C});
    v.push_back({contact_ft, f64, d, {}, 8192, "N", C});
    v.push_back({contact_delta, f64, d, {}, 8192, "m", C});
  }
  return v;
}

void validate_meta(const std::string& file, const RunMeta& m) {
  auto bad = [&](const std::string& what) { throw ParameterError(file + ": " + what); };
  if (m.n_particles == 0) bad("n_particles must be > 0");
  if (m.n_particles > 0xffffffffu) bad("n_particles must fit in 32 bits");
  std::set<std::string> walls;
  for (const auto& w : m.wall_names) {
    if (w.empty() || w == "." || w == ".." || w.find('/') != std::string::npos)
      bad("wall name '" + w + "' is not usable as an HDF5 group name (empty, '.', '..' or containing '/')");
    if (!walls.insert(w).second) bad("wall name '" + w + "' appears twice");
  }
  std::set<std::string> keys;
  for (const auto& [k, value] : m.parameters) {
    if (k.empty()) bad("empty parameter key");
    if (reserved_parameter_names().count(k)) bad("parameter key '" + k + "' is reserved in /parameters");
    if (!keys.insert(k).second) bad("parameter key '" + k + "' appears twice");
  }
}

void create_layout(hid_t file, const RunMeta& m) {
  const hsize_t n = m.n_particles;
  {
    Handle h5md = make_group(file, path::h5md);
    attr_ints(h5md.get(), attr::kVersion, {1, 1});
    Handle author = make_group(h5md.get(), kAuthor);
    attr_string(author.get(), attr::kName, kAuthorName);
    Handle creator = make_group(h5md.get(), kCreator);
    attr_string(creator.get(), attr::kName, kCreatorName);
    attr_string(creator.get(), attr::kVersion, m.code_version);
    Handle modules = make_group(h5md.get(), kModules);
    Handle units = make_group(modules.get(), kUnits);
    attr_ints(units.get(), attr::kVersion, {1, 0});
    attr_string(units.get(), attr::kSystem, "SI");
  }
  {
    Handle particles = make_group(file, join({kParticles}));
    Handle all = make_group(particles.get(), kAll);
    Handle box = make_group(all.get(), kBox);
    attr_value<std::int32_t>(box.get(), attr::kDimension, H5T_STD_I32LE, H5T_NATIVE_INT32, 2);
    attr_strings(box.get(), attr::kBoundary, {"none", "none"});
    make_group(box.get(), kEdges);  // an element: the top grows to hold the highest particle (box_top)
    fixed_dataset(all.get(), kId, H5T_STD_U32LE, {n});
    fixed_dataset(all.get(), kSpecies, H5T_STD_I32LE, {n});
    fixed_dataset(all.get(), kRadius, H5T_IEEE_F64LE, {n}, "m");
    make_group(all.get(), kPosition);
    if (m.write_velocities) {
      make_group(all.get(), kVelocity);
      make_group(all.get(), kAngularVelocity);
    }
  }
  {
    Handle obs = make_group(file, path::observables);
    Handle intruder = make_group(obs.get(), kIntruder);
    for (const auto& e : path::intruder_elements) make_group(intruder.get(), e);
    if (!m.wall_names.empty()) {
      Handle walls = make_group(obs.get(), kWalls);
      for (const auto& w : m.wall_names) {
        Handle g = make_group(walls.get(), w);
        make_group(g.get(), kForce);
      }
    }
    make_group(obs.get(), kCoordination);
  }
  if (m.write_contacts) {
    Handle c = make_group(file, path::contacts);
    attr_string(c.get(), attr::kDescription,
                "quicksand ragged contact table (not H5MD): frame t is rows [offset[t], offset[t] + count[t]) of pair, "
                "wall, fn, ft, delta; pair = (i, j) particle ids, or (i, wall index) where wall = 1; forces on i; ft "
                "along perp(n)");
    make_group(c.get(), kOffset);
    make_group(c.get(), kCount);
  }
  {
    Handle p = make_group(file, path::parameters, true);
    for (const auto& [k, v] : m.parameters) attr_typed(p.get(), k, v, m.text_parameters.count(k) > 0);
    attr_string(p.get(), attr::kCodeVersion, m.code_version);
    attr_value<std::uint64_t>(p.get(), attr::kSeed, H5T_STD_U64LE, H5T_NATIVE_UINT64, m.seed);
    attr_value<std::uint32_t>(p.get(), attr::kIntruderId, H5T_STD_U32LE, H5T_NATIVE_UINT32, m.intruder_id);
    attr_value<double>(p.get(), attr::kZSurface, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m.z_surface);
    attr_value<double>(p.get(), attr::kDt, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m.dt);
    attr_value<std::uint8_t>(p.get(), attr::kWriteContacts, H5T_STD_U8LE, H5T_NATIVE_UINT8, m.write_contacts ? 1 : 0);
    attr_value<std::uint8_t>(p.get(), attr::kWriteVelocities, H5T_STD_U8LE, H5T_NATIVE_UINT8,
                             m.write_velocities ? 1 : 0);
    dataset_string(p.get(), kSceneText, m.scene_text);
    dataset_strings(p.get(), kMaterialNames, m.material_names);
    dataset_strings(p.get(), kWallNames, m.wall_names);
  }
  {
    Handle q = make_group(file, path::quicksand);
    attr_value<std::int32_t>(q.get(), attr::kFormatVersion, H5T_STD_I32LE, H5T_NATIVE_INT32, kFormatVersion);
    attr_doubles(q.get(), attr::kInitialBox, {m.box_width, m.box_height});
    attr_string(q.get(), attr::kDescription,
                "committed = {frames, samples, contacts} at the last flush; rows beyond are incomplete");
    Handle c = fixed_dataset(q.get(), kCommitted, H5T_STD_I64LE, {3});
    const std::array<std::int64_t, 3> zero{0, 0, 0};
    check(H5Dwrite(c.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, zero.data()), "write committed");
  }
  // The time series, then the hard links of each element to its clock's step/time.
  const std::string value_suffix = std::string("/") + kValue;
  for (const auto& s : series_layout(m)) {
    std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{s.chunk_rows};
    for (hsize_t r : s.row) {
      dims.push_back(r);
      maxdims.push_back(r);
      chunk.push_back(r);
    }
    Handle dcpl = creation_plist(H5P_DATASET_CREATE);
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk " + s.path);
    Handle sp = simple_space(dims, &maxdims);
    Handle d = own(H5Dcreate2(file, s.path.c_str(), s.file_type, sp.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                   H5Dclose, "cannot create dataset " + s.path);
    if (s.unit) attr_string(d.get(), attr::kUnit, s.unit);
    const bool element_value =
        s.path.size() > value_suffix.size() &&
        s.path.compare(s.path.size() - value_suffix.size(), value_suffix.size(), value_suffix) == 0;
    if (element_value && s.clock != Clock::contact) {
      const std::string g = parent_of(s.path);
      const std::string& step = s.clock == Clock::frame ? path::frame_step : path::sample_step;
      const std::string& time = s.clock == Clock::frame ? path::frame_time : path::sample_time;
      if (g != parent_of(step)) {
        check(H5Lcreate_hard(file, step.c_str(), file, path::step(g).c_str(), H5P_DEFAULT, H5P_DEFAULT), "link " + g);
        check(H5Lcreate_hard(file, time.c_str(), file, path::time(g).c_str(), H5P_DEFAULT, H5P_DEFAULT), "link " + g);
      }
    }
  }
}

std::string missing_object(hid_t file) {
  const std::string creator = join({kH5md, kCreator});
  if (!exists(file, path::h5md)) return path::h5md + " (not an H5MD file)";
  if (!exists(file, creator)) return creator;
  {
    Handle c = open_group(file, creator);
    if (H5Aexists(c.get(), attr::kName) <= 0) return creator + " " + attr::kName;
    const std::string name = read_attr_string(c.get(), attr::kName);
    if (name != kCreatorName) return "quicksand output (" + creator + " " + attr::kName + " is '" + name + "')";
  }
  for (const std::string* p : {&path::committed, &path::box_edges, &path::id, &path::species, &path::radius,
                               &path::parameters, &path::scene_text, &path::material_names, &path::wall_names,
                               &path::frame_step, &path::frame_time, &path::sample_step, &path::sample_time}) {
    const std::string want = p == &path::box_edges ? path::value(*p) : *p;
    if (!exists(file, want)) return want;
  }
  return "";
}

RunMeta read_meta(hid_t file) {
  RunMeta m;
  Handle p = open_group(file, path::parameters);
  const auto& reserved = reserved_parameter_names();
  for (const auto& name : attribute_names(p.get())) {
    if (reserved.count(name)) continue;
    m.parameters.emplace_back(name, read_attr_text(p.get(), name));
    if (attr_is_string(p.get(), name) && looks_typed(m.parameters.back().second)) m.text_parameters.insert(name);
  }
  m.code_version = read_attr_string(p.get(), attr::kCodeVersion);
  m.seed = read_attr_value<std::uint64_t>(p.get(), attr::kSeed, H5T_NATIVE_UINT64);
  m.intruder_id = read_attr_value<std::uint32_t>(p.get(), attr::kIntruderId, H5T_NATIVE_UINT32);
  m.z_surface = read_attr_value<double>(p.get(), attr::kZSurface, H5T_NATIVE_DOUBLE);
  m.dt = read_attr_value<double>(p.get(), attr::kDt, H5T_NATIVE_DOUBLE);
  m.write_contacts = read_attr_value<std::uint8_t>(p.get(), attr::kWriteContacts, H5T_NATIVE_UINT8) != 0;
  m.write_velocities = read_attr_value<std::uint8_t>(p.get(), attr::kWriteVelocities, H5T_NATIVE_UINT8) != 0;
  const auto scene = read_dataset_strings(p.get(), kSceneText);
  m.scene_text = scene.empty() ? "" : scene.front();
  m.material_names = read_dataset_strings(p.get(), kMaterialNames);
  m.wall_names = read_dataset_strings(p.get(), kWallNames);
  {
    const std::string what = path::quicksand + " " + attr::kInitialBox;
    Handle q = open_group(file, path::quicksand);
    Handle a = own(H5Aopen(q.get(), attr::kInitialBox, H5P_DEFAULT), H5Aclose, "missing attribute " + what);
    Handle sp = own(H5Aget_space(a.get()), H5Sclose, "H5Aget_space");
    if (H5Sget_simple_extent_npoints(sp.get()) != 2) throw H5Failure(what + " is not [2]");
    std::array<double, 2> v{};
    check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()), "read " + what);
    m.box_width = v[0];
    m.box_height = v[1];
  }
  {
    Handle id = open_dataset(file, path::id);
    const auto dims = dataset_dims(id.get());
    if (dims.size() != 1) throw H5Failure(path::id + " is not one-dimensional");
    m.n_particles = dims[0];
  }
  return m;
}

namespace {
std::string dims_text(const std::vector<hsize_t>& d, bool rows_free) {
  std::string t;
  for (std::size_t i = 0; i < d.size(); ++i) {
    t.push_back('[');
    if (i == 0 && rows_free) t.append("rows=");
    t.append(std::to_string(d[i]));
    t.push_back(']');
  }
  if (t.empty()) t = "scalar";
  return t;
}
}  // namespace

std::string shape_mismatch(hid_t file, const RunMeta& m) {
  auto type_class = [](hid_t d) {
    Handle t = own(H5Dget_type(d), H5Tclose, "H5Dget_type");
    return H5Tget_class(t.get());
  };
  const hsize_t n = m.n_particles;
  struct Fixed {
    const std::string& path;
    H5T_class_t cls;
  };
  for (const Fixed& f :
       {Fixed{path::species, H5T_INTEGER}, Fixed{path::radius, H5T_FLOAT}, Fixed{path::id, H5T_INTEGER}}) {
    Handle d = own(H5Dopen2(file, f.path.c_str(), H5P_DEFAULT), H5Dclose, "open " + f.path);
    const auto dims = dataset_dims(d.get());
    if (dims != std::vector<hsize_t>{n})
      return f.path + " has shape " + dims_text(dims, false) + ", expected [" + std::to_string(n) + "] (N from " +
             path::id + ")";
    if (type_class(d.get()) != f.cls) return f.path + " has the wrong type class";
  }
  for (const auto& sp : series_layout(m)) {
    if (!exists(file, sp.path)) return sp.path + " is missing";
    Handle d = own(H5Dopen2(file, sp.path.c_str(), H5P_DEFAULT), H5Dclose, "open " + sp.path);
    const auto dims = dataset_dims(d.get());
    std::vector<hsize_t> want{dims.empty() ? 0 : dims[0]};
    want.insert(want.end(), sp.row.begin(), sp.row.end());
    if (dims != want)
      return sp.path + " has shape " + dims_text(dims, true) + ", expected " + dims_text(want, true) +
             " (N = " + std::to_string(n) + " from " + path::id + ")";
    const H5T_class_t want_cls = H5Tget_class(sp.file_type);
    if (type_class(d.get()) != want_cls)
      return sp.path + " has the wrong type class (" +
             (want_cls == H5T_FLOAT ? "expected floating point" : "expected integer") + ")";
  }
  return "";
}

H5mdCounts read_counts(hid_t file, const RunMeta& m, bool refresh) {
  std::array<std::int64_t, 3> c{};
  {
    Handle d = open_dataset(file, path::committed);
    if (refresh) H5Drefresh(d.get());
    // its shape before reading it into 3 values (fuzz_h5md: a longer one overflowed the array)
    const auto dims = dataset_dims(d.get());
    Handle t = own(H5Dget_type(d.get()), H5Tclose, "H5Dget_type");
    if (dims != std::vector<hsize_t>{3} || H5Tget_class(t.get()) != H5T_INTEGER)
      throw H5Failure(path::committed + " has shape " + dims_text(dims, false) +
                      ", expected [3] integers (the frames, samples and contacts committed)");
    check(H5Dread(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data()), "read committed");
  }
  for (const auto& s : series_layout(m)) {
    Handle d = open_dataset(file, s.path);
    if (refresh) H5Drefresh(d.get());
    const auto dims = dataset_dims(d.get());
    if (dims.size() != s.row.size() + 1) throw H5Failure(s.path + " has the wrong rank");
    const auto rows = static_cast<std::int64_t>(dims[0]);
    std::int64_t& k = c[s.clock == Clock::frame ? 0 : s.clock == Clock::sample ? 1 : 2];
    k = std::min(k, rows);
  }
  if (!m.write_contacts) c[2] = 0;
  return {std::max<std::int64_t>(0, c[0]), std::max<std::int64_t>(0, c[1]), std::max<std::int64_t>(0, c[2])};
}

}  // namespace qs::layout
