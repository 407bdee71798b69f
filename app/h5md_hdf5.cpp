#include "app/h5md_hdf5.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cstring>
#include <system_error>

namespace qs::h5 {

namespace {

herr_t collect_error(unsigned n, const H5E_error2_t* e, void* data) {
  auto* msgs = static_cast<std::vector<std::string>*>(data);
  (void)n;
  msgs->push_back(std::string(e->func_name ? e->func_name : "?") + ": " + (e->desc ? e->desc : "?"));
  return 0;
}

}  // namespace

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

Handle make_group(hid_t loc, const std::string& name, bool track_order) {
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

Handle simple_space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>* maxdims) {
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

namespace {
/// Pointers to the strings, for writing them as variable-length strings.
std::vector<const char*> string_pointers(const std::vector<std::string>& v) {
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  if (p.empty()) p.push_back("");
  return p;
}
}  // namespace

void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  Handle t = string_type();
  const auto p = string_pointers(v);
  Handle s = simple_space({v.size()});
  Handle a = own(H5Acreate2(obj, name.c_str(), t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  check(H5Awrite(a.get(), t.get(), p.data()), "cannot write attribute '" + name + "'");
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

namespace {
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
}  // namespace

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
                     const char* unit) {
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

}  // namespace qs::h5
