#pragma once
// Small binary files (settled beds, checkpoints): a magic tag, then raw little-endian values and
// length-prefixed vectors, written to a temporary name and renamed, so a file is whole or absent.
// SaveFields / LoadFields adapt a writer / reader to the owners' visit_state(v) (v(name, field)
// for each field of the state, sim/world.h): an owner lists its fields once, for both ways.

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "sim/core.h"

namespace qs {

class BinWriter {
 public:
  BinWriter(const std::string& path, const std::string& magic) : path_(path), tmp_(path + ".tmp") {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw ParameterError(path + ": cannot write");
    str(magic);
  }
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    if (!v.empty())
      out_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  /// Completes the file: flush, close, rename over the final name.
  void commit() {
    out_.flush();
    if (!out_) throw ParameterError(path_ + ": write failed");
    out_.close();
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) throw ParameterError(path_ + ": cannot rename the written file");
  }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
};

class BinReader {
 public:
  BinReader(const std::string& path, const std::string& magic) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw ParameterError(path + ": cannot open");
    if (str() != magic) throw ParameterError(path + ": not a '" + magic + "' file");
  }
  template <class T>
  T pod() {
    T v{};
    in_.read(reinterpret_cast<char*>(&v), sizeof v);
    if (!in_) throw ParameterError(path_ + ": truncated");
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (1ull << 34)) throw ParameterError(path_ + ": corrupt length");
    std::vector<T> v(n);
    if (n) in_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in_) throw ParameterError(path_ + ": truncated");
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (n > (1ull << 30)) throw ParameterError(path_ + ": corrupt length");
    std::string s(n, '\0');
    in_.read(s.data(), static_cast<std::streamsize>(n));
    if (!in_) throw ParameterError(path_ + ": truncated");
    return s;
  }

 private:
  std::string path_;
  std::ifstream in_;
};

/// v(name, field) that writes each field (vectors length-prefixed, bool as one byte).
struct SaveFields {
  BinWriter& w;
  template <class T>
  void operator()(const char*, const std::vector<T>& v) {
    w.vec(v);
  }
  void operator()(const char*, const bool& b) { w.pod<std::uint8_t>(b ? 1 : 0); }
  void operator()(const char*, const std::string& s) { w.str(s); }
  template <class T>
  void operator()(const char*, const T& v) {
    w.pod(v);
  }
};

/// v(name, field) that reads each field SaveFields wrote.
struct LoadFields {
  BinReader& r;
  template <class T>
  void operator()(const char*, std::vector<T>& v) {
    v = r.vec<T>();
  }
  void operator()(const char* name, bool& b) {
    const auto u = r.pod<std::uint8_t>();
    if (u > 1) throw ParameterError(std::string("corrupt flag '") + name + "'");
    b = u != 0;
  }
  void operator()(const char*, std::string& s) { s = r.str(); }
  template <class T>
  void operator()(const char*, T& v) {
    v = r.pod<T>();
  }
};

}  // namespace qs
