#include "app/h5md.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <stdexcept>
#include <system_error>

#include "app/faults.h"
#include "app/xdmf.h"
#include "sim/core.h"

namespace qs {

namespace {

// ---------------------------------------------------------------------------------------------
// Errors and handles

/// An HDF5 call failed; the message carries HDF5's own innermost description.
struct H5Failure : IoError {  // exit code 4 (app/faults.h)
  using IoError::IoError;
};

herr_t collect_error(unsigned n, const H5E_error2_t* e, void* data) {
  auto* msgs = static_cast<std::vector<std::string>*>(data);
  (void)n;
  msgs->push_back(std::string(e->func_name ? e->func_name : "?") + ": " + (e->desc ? e->desc : "?"));
  return 0;
}

/// The deepest message of the current HDF5 error stack (then cleared).
std::string hdf5_message() {
  std::vector<std::string> msgs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &msgs);
  H5Eclear2(H5E_DEFAULT);
  if (msgs.empty()) return "unknown HDF5 error";
  return msgs.back();
}

[[noreturn]] void fail(const std::string& what) { throw H5Failure(what + " (" + hdf5_message() + ")"); }

void check(herr_t r, const std::string& what) {
  if (r < 0) fail(what);
}

/// Turns off HDF5's automatic printing of error stacks while one of our calls runs (failures
/// become exceptions with the message instead); restores the caller's setting.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// Owns one hid_t.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer c) : id_(id), close_(c) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      close_ = o.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = H5I_INVALID_HID;
  }
  /// Closes, reporting a failure (reset() ignores it).
  void close(const std::string& what) {
    if (id_ < 0) return;
    const herr_t r = close_ ? close_(id_) : 0;
    id_ = H5I_INVALID_HID;
    check(r, what);
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer close_ = nullptr;
};

Handle own(hid_t id, Handle::Closer c, const std::string& what) {
  if (id < 0) fail(what);
  return Handle(id, c);
}

Handle plist(hid_t cls) { return own(H5Pcreate(cls), H5Pclose, "H5Pcreate"); }

/// Creation property lists for groups, datasets and the file, without object modification times:
/// the same run gives a byte-identical file.
Handle creation_plist(hid_t cls) {
  Handle p = plist(cls);
  check(H5Pset_obj_track_times(p.get(), false), "H5Pset_obj_track_times");
  return p;
}

Handle latest_fapl() {
  Handle fapl = plist(H5P_FILE_ACCESS);
  check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), "H5Pset_libver_bounds");
  return fapl;
}

// ---------------------------------------------------------------------------------------------
// Small HDF5 helpers

/// Does the absolute path exist (every component checked, so no error for missing parents)?
bool exists(hid_t file, const std::string& path) {
  std::string part;
  std::size_t pos = 1;
  while (pos <= path.size()) {
    const std::size_t next = std::min(path.find('/', pos), path.size());
    part = path.substr(0, next);
    const htri_t e = H5Lexists(file, part.c_str(), H5P_DEFAULT);
    if (e <= 0) return false;
    pos = next + 1;
  }
  return true;
}

Handle make_group(hid_t loc, const std::string& name, bool track_order = false) {
  Handle gcpl = creation_plist(H5P_GROUP_CREATE);
  if (track_order)
    check(H5Pset_attr_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
          "H5Pset_attr_creation_order");
  return own(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
             "cannot create group " + name);
}

Handle open_group(hid_t loc, const std::string& name) {
  return own(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose, "cannot open group " + name);
}

Handle open_dataset(hid_t loc, const std::string& name) {
  return own(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + name);
}

/// Variable-length UTF-8 strings (what H5MD asks for, and what h5py gives back as str).
Handle string_type() {
  Handle t = own(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
  check(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}

Handle scalar_space() { return own(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate"); }

Handle simple_space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>* maxdims = nullptr) {
  return own(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims ? maxdims->data() : nullptr),
             H5Sclose, "H5Screate_simple");
}

void attr_string(hid_t obj, const std::string& name, const std::string& value) {
  Handle t = string_type();
  Handle s = scalar_space();
  Handle a = own(H5Acreate2(obj, name.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  const char* p = value.c_str();
  check(H5Awrite(a.get(), t.get(), &p), "cannot write attribute '" + name + "'");
}

/// Pointers to the strings, for writing them as variable-length strings.
std::vector<const char*> string_pointers(const std::vector<std::string>& v) {
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  if (p.empty()) p.push_back("");
  return p;
}

void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  Handle t = string_type();
  const auto p = string_pointers(v);
  Handle s = simple_space({v.size()});
  Handle a = own(H5Acreate2(obj, name.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  check(H5Awrite(a.get(), t.get(), p.data()), "cannot write attribute '" + name + "'");
}

template <class T>
void attr_value(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, const T& value) {
  Handle s = scalar_space();
  Handle a = own(H5Acreate2(obj, name.c_str(), file_type, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  check(H5Awrite(a.get(), mem_type, &value), "cannot write attribute '" + name + "'");
}

void attr_doubles(hid_t obj, const std::string& name, const std::vector<double>& v) {
  Handle s = simple_space({v.size()});
  Handle a = own(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, v.data()), "cannot write attribute '" + name + "'");
}

void attr_ints(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v) {
  Handle s = simple_space({v.size()});
  Handle a = own(H5Acreate2(obj, name.c_str(), H5T_STD_I32LE, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  check(H5Awrite(a.get(), H5T_NATIVE_INT32, v.data()), "cannot write attribute '" + name + "'");
}

/// Reads a string attribute or dataset value stored with file type `ft` into strings.
std::vector<std::string> decode_strings(hid_t ft, hssize_t n, const std::function<herr_t(hid_t, void*)>& read) {
  std::vector<std::string> out;
  if (H5Tget_class(ft) != H5T_STRING) throw H5Failure("not a string");
  if (n <= 0) return out;
  if (H5Tis_variable_str(ft) > 0) {
    Handle mt = own(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
    check(H5Tset_size(mt.get(), H5T_VARIABLE), "H5Tset_size");
    check(H5Tset_cset(mt.get(), H5Tget_cset(ft)), "H5Tset_cset");
    std::vector<char*> ptrs(static_cast<std::size_t>(n), nullptr);
    check(read(mt.get(), ptrs.data()), "cannot read strings");
    for (char* p : ptrs) {
      out.emplace_back(p ? p : "");
      H5free_memory(p);
    }
    return out;
  }
  const std::size_t len = H5Tget_size(ft);
  Handle mt = own(H5Tcopy(ft), H5Tclose, "H5Tcopy");
  std::vector<char> buf(static_cast<std::size_t>(n) * len + 1, '\0');
  check(read(mt.get(), buf.data()), "cannot read strings");
  for (hssize_t i = 0; i < n; ++i) {
    const char* p = buf.data() + static_cast<std::size_t>(i) * len;
    out.emplace_back(p, strnlen(p, len));
  }
  return out;
}

std::string read_attr_string(hid_t obj, const std::string& name) {
  Handle a = own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute '" + name + "'");
  Handle ft = own(H5Aget_type(a.get()), H5Tclose, "H5Aget_type");
  Handle sp = own(H5Aget_space(a.get()), H5Sclose, "H5Aget_space");
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  auto v = decode_strings(ft.get(), n, [&](hid_t mt, void* buf) { return H5Aread(a.get(), mt, buf); });
  if (v.empty()) throw H5Failure("attribute '" + name + "' is empty");
  return v.front();
}

std::vector<std::string> read_dataset_strings(hid_t loc, const std::string& name) {
  Handle d = open_dataset(loc, name);
  Handle ft = own(H5Dget_type(d.get()), H5Tclose, "H5Dget_type");
  Handle sp = own(H5Dget_space(d.get()), H5Sclose, "H5Dget_space");
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  return decode_strings(ft.get(), n,
                        [&](hid_t mt, void* buf) { return H5Dread(d.get(), mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); });
}

template <class T>
T read_attr_value(hid_t obj, const std::string& name, hid_t mem_type) {
  Handle a = own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute '" + name + "'");
  T v{};
  check(H5Aread(a.get(), mem_type, &v), "cannot read attribute '" + name + "'");
  return v;
}

std::string shortest(double v) {
  std::array<char, 64> buf{};
  auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

/// A scalar attribute written by attr_typed, as text again: booleans "true"/"false", integers in
/// decimal, floats in their shortest round-trip form, strings as they are.
std::string read_attr_text(hid_t obj, const std::string& name) {
  Handle a = own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute '" + name + "'");
  Handle ft = own(H5Aget_type(a.get()), H5Tclose, "H5Aget_type");
  switch (H5Tget_class(ft.get())) {
    case H5T_ENUM: {
      std::int8_t x = 0;
      check(H5Aread(a.get(), H5T_NATIVE_INT8, &x), "cannot read attribute '" + name + "'");
      return x ? "true" : "false";
    }
    case H5T_INTEGER: {
      std::int64_t x = 0;
      check(H5Aread(a.get(), H5T_NATIVE_INT64, &x), "cannot read attribute '" + name + "'");
      return std::to_string(x);
    }
    case H5T_FLOAT: {
      double x = 0;
      check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, &x), "cannot read attribute '" + name + "'");
      return shortest(x);
    }
    default:
      return read_attr_string(obj, name);
  }
}

bool attr_is_string(hid_t obj, const std::string& name) {
  Handle a = own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute '" + name + "'");
  Handle ft = own(H5Aget_type(a.get()), H5Tclose, "H5Aget_type");
  return H5Tget_class(ft.get()) == H5T_STRING;
}

/// Would attr_typed store this text as a number or a boolean (unless told to keep it text)?
bool looks_typed(const std::string& v) {
  if (v == "true" || v == "false") return true;
  double d = 0;
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
  return !v.empty() && ec == std::errc() && p == v.data() + v.size();
}

/// Attribute names of `obj` in creation order (name order if creation order is not tracked).
std::vector<std::string> attribute_names(hid_t obj) {
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  hsize_t idx = 0;
  if (H5Aiterate2(obj, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, cb, &names) < 0) {
    H5Eclear2(H5E_DEFAULT);
    names.clear();
    idx = 0;
    check(H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, cb, &names), "cannot list attributes");
  }
  return names;
}

void dataset_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v) {
  Handle t = string_type();
  const auto p = string_pointers(v);
  Handle s = simple_space({v.size()});
  Handle dcpl = creation_plist(H5P_DATASET_CREATE);
  Handle d = own(H5Dcreate2(loc, name.c_str(), t.get(), s.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose,
                 "cannot create dataset " + name);
  if (!v.empty()) check(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), "write " + name);
}

void dataset_string(hid_t loc, const std::string& name, const std::string& v) {
  Handle t = string_type();
  Handle s = scalar_space();
  Handle dcpl = creation_plist(H5P_DATASET_CREATE);
  Handle d = own(H5Dcreate2(loc, name.c_str(), t.get(), s.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose,
                 "cannot create dataset " + name);
  const char* p = v.c_str();
  check(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), "write " + name);
}

/// The boolean type h5py reads as numpy bool: an enum of int8 {FALSE = 0, TRUE = 1}.
Handle bool_type() {
  Handle t = own(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose, "H5Tenum_create");
  const std::int8_t f = 0, tr = 1;
  check(H5Tenum_insert(t.get(), "FALSE", &f), "H5Tenum_insert");
  check(H5Tenum_insert(t.get(), "TRUE", &tr), "H5Tenum_insert");
  return t;
}

/// Writes a value given as text by its kind: "true"/"false" as a boolean, an integer as int64, a
/// number as float64 (the text is the shortest round-trip form, so nothing is lost), anything
/// else, and every key in `as_text`, as a string.
void attr_typed(hid_t obj, const std::string& name, const std::string& v, bool as_text) {
  Handle s = scalar_space();
  auto make = [&](hid_t type) {
    return own(H5Acreate2(obj, name.c_str(), type, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
               "cannot create attribute '" + name + "'");
  };
  const char* b = v.data();
  const char* e = b + v.size();
  if (!as_text && (v == "true" || v == "false")) {
    Handle t = bool_type();
    Handle a = make(t.get());
    const std::int8_t x = v == "true" ? 1 : 0;
    check(H5Awrite(a.get(), t.get(), &x), "cannot write attribute '" + name + "'");
    return;
  }
  std::int64_t i = 0;
  if (auto [p, ec] = std::from_chars(b, e, i); !as_text && !v.empty() && ec == std::errc() && p == e) {
    Handle a = make(H5T_STD_I64LE);
    check(H5Awrite(a.get(), H5T_NATIVE_INT64, &i), "cannot write attribute '" + name + "'");
    return;
  }
  double d = 0;
  if (auto [p, ec] = std::from_chars(b, e, d); !as_text && !v.empty() && ec == std::errc() && p == e) {
    Handle a = make(H5T_IEEE_F64LE);
    check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &d), "cannot write attribute '" + name + "'");
    return;
  }
  attr_string(obj, name, v);
}

/// A fixed-size dataset, space allocated at creation (so writing it later in SWMR mode changes no metadata).
Handle fixed_dataset(hid_t loc, const std::string& name, hid_t file_type, const std::vector<hsize_t>& dims,
                     const char* unit = nullptr) {
  Handle dcpl = creation_plist(H5P_DATASET_CREATE);
  check(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY), "H5Pset_alloc_time");
  Handle s = simple_space(dims);
  Handle d = own(H5Dcreate2(loc, name.c_str(), file_type, s.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose,
                 "cannot create dataset " + name);
  if (unit) attr_string(d.get(), "unit", unit);
  return d;
}

std::vector<hsize_t> dataset_dims(hid_t d) {
  Handle sp = own(H5Dget_space(d), H5Sclose, "H5Dget_space");
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  if (rank < 0) fail("H5Sget_simple_extent_ndims");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) check(H5Sget_simple_extent_dims(sp.get(), dims.data(), nullptr), "H5Sget_simple_extent_dims");
  return dims;
}

/// Reads rows [row0, row0 + n) of a dataset whose other dimensions are read whole.
void read_rows(hid_t d, hid_t mem_type, hsize_t row0, hsize_t n, void* buf) {
  if (n == 0) return;
  std::vector<hsize_t> dims = dataset_dims(d);
  if (dims.empty() || row0 + n > dims[0]) throw H5Failure("rows out of range");
  Handle fs = own(H5Dget_space(d), H5Sclose, "H5Dget_space");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = row0;
  count[0] = n;
  check(H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
        "H5Sselect_hyperslab");
  Handle ms = simple_space(count);
  check(H5Dread(d, mem_type, ms.get(), fs.get(), H5P_DEFAULT, buf), "H5Dread");
}

template <class T>
std::vector<T> read_rows(hid_t d, hid_t mem_type, hsize_t row0, hsize_t n) {
  std::vector<hsize_t> dims = dataset_dims(d);
  std::size_t per_row = 1;
  for (std::size_t i = 1; i < dims.size(); ++i) per_row *= dims[i];
  std::vector<T> v(static_cast<std::size_t>(n) * per_row);
  read_rows(d, mem_type, row0, n, v.data());
  return v;
}

// ---------------------------------------------------------------------------------------------
// The layout

constexpr const char* kFrameStep = "/particles/all/position/step";
constexpr const char* kFrameTime = "/particles/all/position/time";
constexpr const char* kSampleStep = "/observables/intruder/depth/step";
constexpr const char* kSampleTime = "/observables/intruder/depth/time";
constexpr const char* kCommitted = "/quicksand/committed";
constexpr const char* kBoxEdges = "/particles/all/box/edges/value";
constexpr std::size_t kSampleBuffer = 1024;

/// Reserved attribute names of /parameters (scene keys must differ).
const std::set<std::string>& reserved_parameter_names() {
  static const std::set<std::string> names{"code_version", "seed",           "intruder_id",     "z_surface",
                                           "dt",           "write_contacts", "write_velocities"};
  return names;
}

enum class Clock { frame, sample, contact };

/// One extendible dataset: rows along the first (unlimited) axis, each of shape `row`.
struct SeriesSpec {
  std::string path;
  hid_t file_type;
  hid_t mem_type;
  std::vector<hsize_t> row;
  hsize_t chunk_rows;
  const char* unit;  // nullptr: none
  Clock clock;
};

hsize_t frame_chunk(std::size_t bytes_per_frame) {
  const std::size_t target = 64 * 1024;
  return static_cast<hsize_t>(std::clamp<std::size_t>(target / std::max<std::size_t>(1, bytes_per_frame), 1, 1024));
}

/// Every value dataset of the file (the step/time clocks are listed first), derived from the metadata.
std::vector<SeriesSpec> series_layout(const RunMeta& m) {
  const hsize_t n = m.n_particles;
  std::vector<SeriesSpec> v;
  v.push_back({kFrameStep, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, 1024, nullptr, Clock::frame});
  v.push_back({kFrameTime, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 1024, "s", Clock::frame});
  v.push_back({"/particles/all/position/value",
               H5T_IEEE_F64LE,
               H5T_NATIVE_DOUBLE,
               {n, 2},
               frame_chunk(n * 16),
               "m",
               Clock::frame});
  v.push_back({kBoxEdges, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {2}, 1024, "m", Clock::frame});
  if (m.write_velocities) {
    v.push_back({"/particles/all/velocity/value",
                 H5T_IEEE_F64LE,
                 H5T_NATIVE_DOUBLE,
                 {n, 2},
                 frame_chunk(n * 16),
                 "m s-1",
                 Clock::frame});
    v.push_back({"/particles/all/angular_velocity/value",
                 H5T_IEEE_F64LE,
                 H5T_NATIVE_DOUBLE,
                 {n},
                 frame_chunk(n * 8),
                 "rad s-1",
                 Clock::frame});
  }
  for (const auto& w : m.wall_names)
    v.push_back(
        {"/observables/walls/" + w + "/force/value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {2}, 1024, "N", Clock::frame});
  v.push_back(
      {"/observables/coordination_number/value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 1024, nullptr, Clock::frame});
  if (m.write_contacts) {
    v.push_back({"/contacts/offset/value", H5T_STD_I64LE, H5T_NATIVE_INT64, {}, 1024, nullptr, Clock::frame});
    v.push_back({"/contacts/count/value", H5T_STD_I64LE, H5T_NATIVE_INT64, {}, 1024, nullptr, Clock::frame});
  }
  v.push_back({kSampleStep, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, 1024, nullptr, Clock::sample});
  v.push_back({kSampleTime, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 1024, "s", Clock::sample});
  v.push_back({"/observables/intruder/depth/value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 1024, "m", Clock::sample});
  v.push_back(
      {"/observables/intruder/velocity/value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 1024, "m s-1", Clock::sample});
  v.push_back({"/observables/intruder/acceleration/value",
               H5T_IEEE_F64LE,
               H5T_NATIVE_DOUBLE,
               {},
               1024,
               "m s-2",
               Clock::sample});
  v.push_back({"/observables/intruder/force/value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 1024, "N", Clock::sample});
  v.push_back(
      {"/observables/intruder/contacts/value", H5T_STD_I32LE, H5T_NATIVE_INT32, {}, 1024, nullptr, Clock::sample});
  if (m.write_contacts) {
    v.push_back({"/contacts/pair", H5T_STD_U32LE, H5T_NATIVE_UINT32, {2}, 8192, nullptr, Clock::contact});
    v.push_back({"/contacts/wall", H5T_STD_U8LE, H5T_NATIVE_UINT8, {}, 8192, nullptr, Clock::contact});
    v.push_back({"/contacts/fn", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 8192, "N", Clock::contact});
    v.push_back({"/contacts/ft", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 8192, "N", Clock::contact});
    v.push_back({"/contacts/delta", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, 8192, "m", Clock::contact});
  }
  return v;
}

/// Element groups (value's parent) that share a clock: they get hard links to its step/time.
std::string parent_of(const std::string& path) { return path.substr(0, path.rfind('/')); }

void validate_meta(const std::string& path, const RunMeta& m) {
  auto bad = [&](const std::string& what) { throw ParameterError(path + ": " + what); };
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

/// Creates every group, dataset and attribute of the layout (before SWMR starts).
void create_layout(hid_t file, const RunMeta& m) {
  const hsize_t n = m.n_particles;
  {
    Handle h5md = make_group(file, "/h5md");
    attr_ints(h5md.get(), "version", {1, 1});
    Handle author = make_group(h5md.get(), "author");
    attr_string(author.get(), "name", "quicksand user");
    Handle creator = make_group(h5md.get(), "creator");
    attr_string(creator.get(), "name", "quicksand");
    attr_string(creator.get(), "version", m.code_version);
    Handle modules = make_group(h5md.get(), "modules");
    Handle units = make_group(modules.get(), "units");
    attr_ints(units.get(), "version", {1, 0});
    attr_string(units.get(), "system", "SI");
  }
  {
    Handle particles = make_group(file, "/particles");
    Handle all = make_group(particles.get(), "all");
    Handle box = make_group(all.get(), "box");
    attr_value<std::int32_t>(box.get(), "dimension", H5T_STD_I32LE, H5T_NATIVE_INT32, 2);
    attr_strings(box.get(), "boundary", {"none", "none"});
    make_group(box.get(), "edges");  // an element: the top grows to hold the highest particle (box_top)
    fixed_dataset(all.get(), "id", H5T_STD_U32LE, {n});
    fixed_dataset(all.get(), "species", H5T_STD_I32LE, {n});
    fixed_dataset(all.get(), "radius", H5T_IEEE_F64LE, {n}, "m");
    make_group(all.get(), "position");
    if (m.write_velocities) {
      make_group(all.get(), "velocity");
      make_group(all.get(), "angular_velocity");
    }
  }
  {
    Handle obs = make_group(file, "/observables");
    Handle intruder = make_group(obs.get(), "intruder");
    for (const char* e : {"depth", "velocity", "acceleration", "force", "contacts"}) make_group(intruder.get(), e);
    if (!m.wall_names.empty()) {
      Handle walls = make_group(obs.get(), "walls");
      for (const auto& w : m.wall_names) {
        Handle g = make_group(walls.get(), w);
        make_group(g.get(), "force");
      }
    }
    make_group(obs.get(), "coordination_number");
  }
  if (m.write_contacts) {
    Handle c = make_group(file, "/contacts");
    attr_string(c.get(), "description",
                "quicksand ragged contact table (not H5MD): frame t is rows [offset[t], offset[t] + count[t]) of pair, "
                "wall, fn, ft, delta; pair = (i, j) particle ids, or (i, wall index) where wall = 1; forces on i; ft "
                "along perp(n)");
    make_group(c.get(), "offset");
    make_group(c.get(), "count");
  }
  {
    Handle p = make_group(file, "/parameters", true);
    for (const auto& [k, v] : m.parameters) attr_typed(p.get(), k, v, m.text_parameters.count(k) > 0);
    attr_string(p.get(), "code_version", m.code_version);
    attr_value<std::uint64_t>(p.get(), "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, m.seed);
    attr_value<std::uint32_t>(p.get(), "intruder_id", H5T_STD_U32LE, H5T_NATIVE_UINT32, m.intruder_id);
    attr_value<double>(p.get(), "z_surface", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m.z_surface);
    attr_value<double>(p.get(), "dt", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, m.dt);
    attr_value<std::uint8_t>(p.get(), "write_contacts", H5T_STD_U8LE, H5T_NATIVE_UINT8, m.write_contacts ? 1 : 0);
    attr_value<std::uint8_t>(p.get(), "write_velocities", H5T_STD_U8LE, H5T_NATIVE_UINT8, m.write_velocities ? 1 : 0);
    dataset_string(p.get(), "scene_text", m.scene_text);
    dataset_strings(p.get(), "material_names", m.material_names);
    dataset_strings(p.get(), "wall_names", m.wall_names);
  }
  {
    Handle q = make_group(file, "/quicksand");
    attr_value<std::int32_t>(q.get(), "format_version", H5T_STD_I32LE, H5T_NATIVE_INT32, 2);
    attr_doubles(q.get(), "initial_box", {m.box_width, m.box_height});
    attr_string(q.get(), "description",
                "committed = {frames, samples, contacts} at the last flush; rows beyond are incomplete");
    Handle c = fixed_dataset(q.get(), "committed", H5T_STD_I64LE, {3});
    const std::array<std::int64_t, 3> zero{0, 0, 0};
    check(H5Dwrite(c.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, zero.data()), "write committed");
  }
  // The time series, then the hard links of each element to its clock's step/time.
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
    if (s.unit) attr_string(d.get(), "unit", s.unit);
    const bool element_value = s.path.size() > 6 && s.path.compare(s.path.size() - 6, 6, "/value") == 0;
    if (element_value && s.clock != Clock::contact) {
      const std::string g = parent_of(s.path);
      const std::string clock_group = parent_of(s.clock == Clock::frame ? kFrameStep : kSampleStep);
      if (g != clock_group) {
        const char* step = s.clock == Clock::frame ? kFrameStep : kSampleStep;
        const char* time = s.clock == Clock::frame ? kFrameTime : kSampleTime;
        check(H5Lcreate_hard(file, step, file, (g + "/step").c_str(), H5P_DEFAULT, H5P_DEFAULT), "link " + g);
        check(H5Lcreate_hard(file, time, file, (g + "/time").c_str(), H5P_DEFAULT, H5P_DEFAULT), "link " + g);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Reading the metadata and the counts of an open file (shared by the reader and reopen())

/// Which required object is missing, or "" if the file looks like quicksand output.
std::string missing_object(hid_t file) {
  if (!exists(file, "/h5md")) return "/h5md (not an H5MD file)";
  if (!exists(file, "/h5md/creator")) return "/h5md/creator";
  {
    Handle c = open_group(file, "/h5md/creator");
    if (H5Aexists(c.get(), "name") <= 0) return "/h5md/creator name";
    const std::string name = read_attr_string(c.get(), "name");
    if (name != "quicksand") return "quicksand output (/h5md/creator name is '" + name + "')";
  }
  for (const char* p : {kCommitted, kBoxEdges, "/particles/all/id", "/particles/all/species", "/particles/all/radius",
                        "/parameters", "/parameters/scene_text", "/parameters/material_names", "/parameters/wall_names",
                        kFrameStep, kFrameTime, kSampleStep, kSampleTime})
    if (!exists(file, p)) return p;
  return "";
}

RunMeta read_meta(hid_t file) {
  RunMeta m;
  Handle p = open_group(file, "/parameters");
  const auto& reserved = reserved_parameter_names();
  for (const auto& name : attribute_names(p.get())) {
    if (reserved.count(name)) continue;
    m.parameters.emplace_back(name, read_attr_text(p.get(), name));
    if (attr_is_string(p.get(), name) && looks_typed(m.parameters.back().second)) m.text_parameters.insert(name);
  }
  m.code_version = read_attr_string(p.get(), "code_version");
  m.seed = read_attr_value<std::uint64_t>(p.get(), "seed", H5T_NATIVE_UINT64);
  m.intruder_id = read_attr_value<std::uint32_t>(p.get(), "intruder_id", H5T_NATIVE_UINT32);
  m.z_surface = read_attr_value<double>(p.get(), "z_surface", H5T_NATIVE_DOUBLE);
  m.dt = read_attr_value<double>(p.get(), "dt", H5T_NATIVE_DOUBLE);
  m.write_contacts = read_attr_value<std::uint8_t>(p.get(), "write_contacts", H5T_NATIVE_UINT8) != 0;
  m.write_velocities = read_attr_value<std::uint8_t>(p.get(), "write_velocities", H5T_NATIVE_UINT8) != 0;
  const auto scene = read_dataset_strings(p.get(), "scene_text");
  m.scene_text = scene.empty() ? "" : scene.front();
  m.material_names = read_dataset_strings(p.get(), "material_names");
  m.wall_names = read_dataset_strings(p.get(), "wall_names");
  {
    Handle q = open_group(file, "/quicksand");
    Handle a = own(H5Aopen(q.get(), "initial_box", H5P_DEFAULT), H5Aclose, "missing attribute /quicksand initial_box");
    Handle sp = own(H5Aget_space(a.get()), H5Sclose, "H5Aget_space");
    if (H5Sget_simple_extent_npoints(sp.get()) != 2) throw H5Failure("/quicksand initial_box is not [2]");
    std::array<double, 2> v{};
    check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()), "read /quicksand initial_box");
    m.box_width = v[0];
    m.box_height = v[1];
  }
  {
    Handle id = open_dataset(file, "/particles/all/id");
    const auto dims = dataset_dims(id.get());
    if (dims.size() != 1) throw H5Failure("/particles/all/id is not one-dimensional");
    m.n_particles = dims[0];
  }
  return m;
}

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

/// Every dataset's shape and type class against the metadata (N from /particles/all/id), before
/// anything is read: a mismatch names the dataset and both shapes (ParameterError via unreadable).
std::string shape_mismatch(hid_t file, const RunMeta& m) {
  auto type_class = [](hid_t d) {
    Handle t = own(H5Dget_type(d), H5Tclose, "H5Dget_type");
    return H5Tget_class(t.get());
  };
  const hsize_t n = m.n_particles;
  struct Fixed {
    const char* path;
    H5T_class_t cls;
  };
  for (const Fixed& f : {Fixed{"/particles/all/species", H5T_INTEGER}, Fixed{"/particles/all/radius", H5T_FLOAT},
                         Fixed{"/particles/all/id", H5T_INTEGER}}) {
    Handle d = own(H5Dopen2(file, f.path, H5P_DEFAULT), H5Dclose, std::string("open ") + f.path);
    const auto dims = dataset_dims(d.get());
    if (dims != std::vector<hsize_t>{n})
      return std::string(f.path) + " has shape " + dims_text(dims, false) + ", expected [" + std::to_string(n) +
             "] (N from /particles/all/id)";
    if (type_class(d.get()) != f.cls) return std::string(f.path) + " has the wrong type class";
  }
  for (const auto& sp : series_layout(m)) {
    if (!exists(file, sp.path)) return sp.path + " is missing";
    Handle d = own(H5Dopen2(file, sp.path.c_str(), H5P_DEFAULT), H5Dclose, "open " + sp.path);
    const auto dims = dataset_dims(d.get());
    std::vector<hsize_t> want{dims.empty() ? 0 : dims[0]};
    want.insert(want.end(), sp.row.begin(), sp.row.end());
    if (dims != want)
      return sp.path + " has shape " + dims_text(dims, true) + ", expected " + dims_text(want, true) +
             " (N = " + std::to_string(n) + " from /particles/all/id)";
    const H5T_class_t want_cls = H5Tget_class(sp.file_type);
    if (type_class(d.get()) != want_cls)
      return sp.path + " has the wrong type class (" +
             (want_cls == H5T_FLOAT ? "expected floating point" : "expected integer") + ")";
  }
  return "";
}

/// Committed counts, limited by what the datasets hold.
H5mdCounts read_counts(hid_t file, const RunMeta& m, bool refresh) {
  std::array<std::int64_t, 3> c{};
  {
    Handle d = open_dataset(file, kCommitted);
    if (refresh) H5Drefresh(d.get());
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

// ---------------------------------------------------------------------------------------------
// XDMF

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

// =============================================================================================
// H5mdWriter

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
    f_step = find(kFrameStep);
    f_time = find(kFrameTime);
    box = find(kBoxEdges);
    pos = find("/particles/all/position/value");
    vel = find("/particles/all/velocity/value");
    angvel = find("/particles/all/angular_velocity/value");
    for (const auto& w : meta.wall_names) walls.push_back(find("/observables/walls/" + w + "/force/value"));
    coord = find("/observables/coordination_number/value");
    c_offset = find("/contacts/offset/value");
    c_count = find("/contacts/count/value");
    s_step = find(kSampleStep);
    s_time = find(kSampleTime);
    s_depth = find("/observables/intruder/depth/value");
    s_vel = find("/observables/intruder/velocity/value");
    s_acc = find("/observables/intruder/acceleration/value");
    s_force = find("/observables/intruder/force/value");
    s_contacts = find("/observables/intruder/contacts/value");
    c_pair = find("/contacts/pair");
    c_wall = find("/contacts/wall");
    c_fn = find("/contacts/fn");
    c_ft = find("/contacts/ft");
    c_delta = find("/contacts/delta");
    id = open_dataset(file.get(), "/particles/all/id");
    species = open_dataset(file.get(), "/particles/all/species");
    radius = open_dataset(file.get(), "/particles/all/radius");
    committed = open_dataset(file.get(), kCommitted);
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
  if (f < 0) throw ParameterError(path + ": cannot open for resuming (" + hdf5_message() + ")");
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
        Handle off = open_dataset(f, "/contacts/offset/value");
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
      Handle c = open_dataset(f, kCommitted);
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
    if (!exists(f, "/h5md")) throw ParameterError(path + ": not an H5MD file: missing /h5md");
    Handle g = exists(f, "/result") ? open_group(f, "/result") : make_group(f, "/result", true);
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

// =============================================================================================
// H5mdReader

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
  m.guard([&] {
    const std::string missing = missing_object(f);
    if (!missing.empty()) m.unreadable("not a quicksand output file: missing " + missing);
    m.meta = read_meta(f);
    const std::string bad_shape = shape_mismatch(f, m.meta);
    if (!bad_shape.empty()) m.unreadable(bad_shape);
    return 0;
  });
}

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
    Handle d = impl_->dataset(kFrameStep);
    return read_rows<std::int64_t>(d.get(), H5T_NATIVE_INT64, 0, static_cast<hsize_t>(c.frames));
  });
}

std::vector<double> H5mdReader::frame_times() const {
  const auto c = counts();
  return impl_->guard([&] {
    Handle d = impl_->dataset(kFrameTime);
    return read_rows<double>(d.get(), H5T_NATIVE_DOUBLE, 0, static_cast<hsize_t>(c.frames));
  });
}

std::vector<double> H5mdReader::box_tops() const {
  const auto c = counts();
  return impl_->guard([&] {
    Handle d = impl_->dataset(kBoxEdges);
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
    f.step = read_rows<std::int64_t>(m.dataset(kFrameStep).get(), H5T_NATIVE_INT64, row, 1).at(0);
    f.time = read_rows<double>(m.dataset(kFrameTime).get(), H5T_NATIVE_DOUBLE, row, 1).at(0);
    f.id = read_rows<std::uint32_t>(m.dataset("/particles/all/id").get(), H5T_NATIVE_UINT32, 0, n);
    const auto sp = read_rows<std::int32_t>(m.dataset("/particles/all/species").get(), H5T_NATIVE_INT32, 0, n);
    f.material.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (sp[i] < 0 || sp[i] > 255) m.unreadable("species " + std::to_string(sp[i]) + " out of range");
      f.material[i] = static_cast<std::uint8_t>(sp[i]);
    }
    f.radius = read_rows<double>(m.dataset("/particles/all/radius").get(), H5T_NATIVE_DOUBLE, 0, n);
    auto xy = read_rows<double>(m.dataset("/particles/all/position/value").get(), H5T_NATIVE_DOUBLE, row, 1);
    f.x.resize(n);
    f.y.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      f.x[i] = xy[2 * i];
      f.y[i] = xy[2 * i + 1];
    }
    if (m.meta.write_velocities) {
      xy = read_rows<double>(m.dataset("/particles/all/velocity/value").get(), H5T_NATIVE_DOUBLE, row, 1);
      f.vx.resize(n);
      f.vy.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        f.vx[i] = xy[2 * i];
        f.vy[i] = xy[2 * i + 1];
      }
      f.w = read_rows<double>(m.dataset("/particles/all/angular_velocity/value").get(), H5T_NATIVE_DOUBLE, row, 1);
    }
    for (const auto& w : m.meta.wall_names) {
      const auto v =
          read_rows<double>(m.dataset("/observables/walls/" + w + "/force/value").get(), H5T_NATIVE_DOUBLE, row, 1);
      f.wall_fx.push_back(v.at(0));
      f.wall_fy.push_back(v.at(1));
    }
    if (m.meta.write_contacts) {
      const auto off = read_rows<std::int64_t>(m.dataset("/contacts/offset/value").get(), H5T_NATIVE_INT64, row, 1)[0];
      const auto cnt = read_rows<std::int64_t>(m.dataset("/contacts/count/value").get(), H5T_NATIVE_INT64, row, 1)[0];
      if (off < 0 || cnt < 0 || off + cnt > c.contacts)
        m.unreadable("frame " + std::to_string(k) + ": contact rows [" + std::to_string(off) + ", " +
                     std::to_string(off + cnt) + ") beyond the " + std::to_string(c.contacts) + " contacts");
      const auto r0 = static_cast<hsize_t>(off), nc = static_cast<hsize_t>(cnt);
      const auto pair = read_rows<std::uint32_t>(m.dataset("/contacts/pair").get(), H5T_NATIVE_UINT32, r0, nc);
      const auto wall = read_rows<std::uint8_t>(m.dataset("/contacts/wall").get(), H5T_NATIVE_UINT8, r0, nc);
      const auto fn = read_rows<double>(m.dataset("/contacts/fn").get(), H5T_NATIVE_DOUBLE, r0, nc);
      const auto ft = read_rows<double>(m.dataset("/contacts/ft").get(), H5T_NATIVE_DOUBLE, r0, nc);
      const auto delta = read_rows<double>(m.dataset("/contacts/delta").get(), H5T_NATIVE_DOUBLE, r0, nc);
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
    const auto step = read_rows<std::int64_t>(m.dataset(kSampleStep).get(), H5T_NATIVE_INT64, 0, n);
    const auto time = read_rows<double>(m.dataset(kSampleTime).get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto depth = read_rows<double>(m.dataset("/observables/intruder/depth/value").get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto v = read_rows<double>(m.dataset("/observables/intruder/velocity/value").get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto a =
        read_rows<double>(m.dataset("/observables/intruder/acceleration/value").get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto f = read_rows<double>(m.dataset("/observables/intruder/force/value").get(), H5T_NATIVE_DOUBLE, 0, n);
    const auto nc =
        read_rows<std::int32_t>(m.dataset("/observables/intruder/contacts/value").get(), H5T_NATIVE_INT32, 0, n);
    std::vector<KinematicsSample> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = {step[i], time[i], depth[i], v[i], a[i], f[i], nc[i]};
    return out;
  });
}

std::vector<std::pair<std::string, std::string>> H5mdReader::result() const {
  const Impl& m = *impl_;
  return m.guard([&] {
    std::vector<std::pair<std::string, std::string>> out;
    if (!exists(m.file.get(), "/result")) return out;
    Handle g = open_group(m.file.get(), "/result");
    for (const auto& name : attribute_names(g.get())) out.emplace_back(name, read_attr_text(g.get(), name));
    return out;
  });
}

// =============================================================================================

void write_xdmf(const std::string& h5_path, const std::string& xdmf_path) {
  H5mdReader r(h5_path);
  const RunMeta m = r.meta();
  const std::vector<double> times = r.frame_times();
  // The HDF5 dimensions the sidecar declares are the dataset's own (a killed run may hold rows
  // beyond its last flush); the grids are the flushed frames.
  const auto rows = r.impl_->guard([&] {
    Handle d = r.impl_->dataset("/particles/all/position/value");
    return static_cast<std::size_t>(dataset_dims(d.get()).at(0));
  });
  QuietErrors q;
  write_xdmf_files(h5_path, xdmf_path, m.n_particles, times, rows, m.write_velocities);
}

}  // namespace qs
