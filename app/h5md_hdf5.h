#pragma once
// The HDF5 C API made safe to use from the H5MD writer, reader and XDMF sidecar: one owner per
// hid_t (Handle), failures as exceptions carrying HDF5's own message (H5Failure), HDF5's error
// printing silenced while our calls run (QuietErrors), and small typed helpers for groups,
// attributes and datasets. Nothing here knows the H5MD layout (app/h5md_layout.h does).
//
// Design note: every object is created with a creation property list that turns off object
// modification times (creation_plist), so the same calls give a byte-identical file.

#include <hdf5.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "app/faults.h"

namespace qs::h5 {

/// An HDF5 call failed; the message carries HDF5's own innermost description.
struct H5Failure : IoError {  // exit code 4 (app/faults.h)
  using IoError::IoError;
};

/// The deepest message of the current HDF5 error stack (then cleared).
std::string hdf5_message();
[[noreturn]] void fail(const std::string& what);
void check(herr_t r, const std::string& what);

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

/// Takes ownership of `id`, or fails with `what` if it is invalid.
Handle own(hid_t id, Handle::Closer c, const std::string& what);
Handle plist(hid_t cls);
/// Creation property lists for groups, datasets and the file, without object modification times.
Handle creation_plist(hid_t cls);
/// File access with the latest library format (needed for SWMR).
Handle latest_fapl();

/// Does the absolute path exist (every component checked, so no error for missing parents)?
bool exists(hid_t file, const std::string& path);
Handle make_group(hid_t loc, const std::string& name, bool track_order = false);
Handle open_group(hid_t loc, const std::string& name);
Handle open_dataset(hid_t loc, const std::string& name);
/// Variable-length UTF-8 strings (what H5MD asks for, and what h5py gives back as str).
Handle string_type();
/// The boolean type h5py reads as numpy bool: an enum of int8 {FALSE = 0, TRUE = 1}.
Handle bool_type();
Handle scalar_space();
Handle simple_space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>* maxdims = nullptr);

// Attributes
void attr_string(hid_t obj, const std::string& name, const std::string& value);
void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& v);
void attr_doubles(hid_t obj, const std::string& name, const std::vector<double>& v);
void attr_ints(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v);
template <class T>
void attr_value(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, const T& value) {
  Handle s = scalar_space();
  Handle a = own(H5Acreate2(obj, name.c_str(), file_type, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                 "cannot create attribute '" + name + "'");
  check(H5Awrite(a.get(), mem_type, &value), "cannot write attribute '" + name + "'");
}
/// Writes a value given as text by its kind: "true"/"false" as a boolean, an integer as int64, a
/// number as float64 (the text is the shortest round-trip form, so nothing is lost), anything
/// else, and every value with `as_text`, as a string.
void attr_typed(hid_t obj, const std::string& name, const std::string& v, bool as_text);
/// Would attr_typed store this text as a number or a boolean (unless told to keep it text)?
bool looks_typed(const std::string& v);

std::string read_attr_string(hid_t obj, const std::string& name);
template <class T>
T read_attr_value(hid_t obj, const std::string& name, hid_t mem_type) {
  Handle a = own(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "missing attribute '" + name + "'");
  T v{};
  check(H5Aread(a.get(), mem_type, &v), "cannot read attribute '" + name + "'");
  return v;
}
/// A scalar attribute written by attr_typed, as text again: booleans "true"/"false", integers in
/// decimal, floats in their shortest round-trip form, strings as they are.
std::string read_attr_text(hid_t obj, const std::string& name);
bool attr_is_string(hid_t obj, const std::string& name);
/// Attribute names of `obj` in creation order (name order if creation order is not tracked).
std::vector<std::string> attribute_names(hid_t obj);
/// The shortest text that reads back as the same double.
std::string shortest(double v);

// Datasets
void dataset_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v);
void dataset_string(hid_t loc, const std::string& name, const std::string& v);
std::vector<std::string> read_dataset_strings(hid_t loc, const std::string& name);
/// A fixed-size dataset, space allocated at creation (so writing it later in SWMR mode changes no metadata).
Handle fixed_dataset(hid_t loc, const std::string& name, hid_t file_type, const std::vector<hsize_t>& dims,
                     const char* unit = nullptr);
std::vector<hsize_t> dataset_dims(hid_t d);
/// Reads rows [row0, row0 + n) of a dataset whose other dimensions are read whole.
void read_rows(hid_t d, hid_t mem_type, hsize_t row0, hsize_t n, void* buf);
template <class T>
std::vector<T> read_rows(hid_t d, hid_t mem_type, hsize_t row0, hsize_t n) {
  std::vector<hsize_t> dims = dataset_dims(d);
  std::size_t per_row = 1;
  for (std::size_t i = 1; i < dims.size(); ++i) per_row *= dims[i];
  std::vector<T> v(static_cast<std::size_t>(n) * per_row);
  read_rows(d, mem_type, row0, n, v.data());
  return v;
}

}  // namespace qs::h5
