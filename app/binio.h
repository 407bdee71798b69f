#pragma once
// Small binary state files (settled beds, bed-preparation and run checkpoints): a checksummed
// container around a payload of raw little-endian values and length-prefixed vectors.
//
// Design note: the container is independent of the payload's layout (each owner of state writes
// its own fields with pod/vec/str). On disk:
//   "quicksnd"              8 bytes, the signature
//   u32 format version      kContainerVersion (files of version 1 had no container)
//   u64 kind length, kind   the payload's kind and version, e.g. "quicksand-bed-v1"
//   u64 payload length      bytes
//   u32 crc32(payload)      zlib's crc32
//   u32 crc32(header)       over everything above, so a damaged length is named as such
//   payload
// The file is written to <path>.tmp, fsync'ed and renamed, so it is whole or absent. The reader
// loads the whole file, checks signature, version, kind, length and both checksums before any
// field is parsed, and every field read is bounds-checked against the payload; any damage throws
// StateFileError naming the file and the reason.
//
// SaveFields / LoadFields adapt a writer / reader to the owners' visit_state(v) (v(name, field)
// for each field of the state, sim/world.h): an owner lists its fields once, for both ways.

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "app/faults.h"
#include "sim/core.h"

namespace qs {

inline constexpr char kContainerSignature[9] = "quicksnd";
inline constexpr std::uint32_t kContainerVersion = 2;

/// A state file that cannot be trusted: missing, truncated, damaged (checksum), of another kind
/// or format version. `reason` is the part after the path.
struct StateFileError : ParameterError {
  StateFileError(const std::string& path, const std::string& why) : ParameterError(path + ": " + why), reason(why) {}
  std::string reason;
};

inline std::uint32_t crc32_of(const void* data, std::size_t n) {
  uLong c = crc32(0L, Z_NULL, 0);
  const auto* b = static_cast<const Bytef*>(data);
  while (n > 0) {  // zlib's length is a uInt
    const uInt k = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    c = crc32(c, b, k);
    b += k;
    n -= k;
  }
  return static_cast<std::uint32_t>(c);
}

class BinWriter {
 public:
  BinWriter(const std::string& path, const std::string& kind) : path_(path), kind_(kind) {}
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    buf_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod<std::uint64_t>(v.size());
    if (!v.empty()) buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    buf_.append(s);
  }
  /// Completes the file: header and payload to <path>.tmp, fsync, rename over the final name.
  /// Throws IoError naming the path (disk full, permissions); the old file is then kept.
  void commit() {
    std::string head(kContainerSignature, 8);
    auto put = [&head](const auto& v) { head.append(reinterpret_cast<const char*>(&v), sizeof v); };
    put(kContainerVersion);
    put(static_cast<std::uint64_t>(kind_.size()));
    head += kind_;
    put(static_cast<std::uint64_t>(buf_.size()));
    put(crc32_of(buf_.data(), buf_.size()));
    put(crc32_of(head.data(), head.size()));
    const std::string tmp = path_ + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw IoError(path_ + ": cannot write (" + std::strerror(errno) + ")");
    auto write_all = [&](const std::string& s) {
      std::size_t off = 0;
      while (off < s.size()) {
        const ssize_t w = ::write(fd, s.data() + off, s.size() - off);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return false;
        off += static_cast<std::size_t>(w);
      }
      return true;
    };
    const bool ok = write_all(head) && write_all(buf_) && ::fsync(fd) == 0;
    const int e = errno;
    ::close(fd);
    if (!ok) {
      std::remove(tmp.c_str());
      throw IoError(path_ + ": write failed (" + std::strerror(e) + "); the previous file, if any, is kept");
    }
    if (std::rename(tmp.c_str(), path_.c_str()) != 0) {
      std::remove(tmp.c_str());
      throw IoError(path_ + ": cannot rename the written file (" + std::strerror(errno) + ")");
    }
  }

 private:
  std::string path_, kind_, buf_;
};

class BinReader {
 public:
  /// Reads and checks the whole file (see the design note); throws StateFileError.
  BinReader(const std::string& path, const std::string& kind) : path_(path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw StateFileError(path, "cannot open");
    const std::streamoff size = in.tellg();
    if (size < 0) throw StateFileError(path, "cannot read");
    in.seekg(0);
    std::string all(static_cast<std::size_t>(size), '\0');
    in.read(all.data(), size);
    if (in.gcount() != size) throw StateFileError(path, "cannot read");
    from_bytes(all, kind);
  }
  /// The same checks on bytes in memory (the fuzz targets feed this); `path` names them.
  BinReader(const std::string& bytes, const std::string& kind, const std::string& path) : path_(path) {
    from_bytes(bytes, kind);
  }

  template <class T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v{};
    need(sizeof v, "a value");
    std::memcpy(&v, data_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (data_.size() - pos_) / sizeof(T))
      throw StateFileError(path_, "damaged: a vector of " + std::to_string(n) + " elements of " +
                                      std::to_string(sizeof(T)) + " bytes does not fit the " +
                                      std::to_string(data_.size() - pos_) + " bytes left");
    std::vector<T> v(static_cast<std::size_t>(n));
    if (n) std::memcpy(v.data(), data_.data() + pos_, static_cast<std::size_t>(n) * sizeof(T));
    pos_ += static_cast<std::size_t>(n) * sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n, "a string");
    std::string s = data_.substr(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  /// Refuses trailing bytes (call after the last field).
  void finish() const {
    if (pos_ != data_.size())
      throw StateFileError(path_, "damaged: " + std::to_string(data_.size() - pos_) + " bytes after the last field");
  }
  const std::string& path() const { return path_; }

 private:
  void need(std::uint64_t n, const char* what) const {
    if (n > data_.size() - pos_)
      throw StateFileError(path_, std::string("damaged: ") + what + " of " + std::to_string(n) +
                                      " bytes runs past the end of the payload");
  }
  void from_bytes(const std::string& all, const std::string& kind) {
    std::size_t p = 0;
    auto take = [&](void* out, std::size_t n) {
      if (all.size() - p < n) return false;
      std::memcpy(out, all.data() + p, n);
      p += n;
      return true;
    };
    char sig[8];
    if (!take(sig, 8)) throw StateFileError(path_, "truncated: " + std::to_string(all.size()) + " bytes, no header");
    if (std::memcmp(sig, kContainerSignature, 8) != 0) {
      std::uint64_t n = 0;  // format version 1: a length-prefixed magic string, no checksum
      std::memcpy(&n, sig, 8);
      if (n == kind.size() && all.compare(8, kind.size(), kind) == 0)
        throw StateFileError(path_, "format version 1 (no checksum), this build reads version " +
                                        std::to_string(kContainerVersion) + "; not trusted");
      throw StateFileError(path_, "not a quicksand state file (no 'quicksnd' signature)");
    }
    std::uint32_t version = 0;
    std::uint64_t klen = 0, plen = 0;
    std::uint32_t pcrc = 0, hcrc = 0;
    if (!take(&version, 4)) throw StateFileError(path_, "truncated header");
    if (version != kContainerVersion)
      throw StateFileError(path_, "format version " + std::to_string(version) + ", this build reads version " +
                                      std::to_string(kContainerVersion));
    if (!take(&klen, 8) || klen > 256 || all.size() - p < klen) throw StateFileError(path_, "damaged header");
    const std::string k = all.substr(p, static_cast<std::size_t>(klen));
    p += static_cast<std::size_t>(klen);
    if (!take(&plen, 8) || !take(&pcrc, 4)) throw StateFileError(path_, "truncated header");
    const std::size_t head_len = p;
    if (!take(&hcrc, 4)) throw StateFileError(path_, "truncated header");
    if (crc32_of(all.data(), head_len) != hcrc) throw StateFileError(path_, "damaged header (checksum mismatch)");
    if (k != kind) throw StateFileError(path_, "holds '" + k + "', expected '" + kind + "'");
    if (all.size() - p != plen)
      throw StateFileError(path_, (all.size() - p < plen ? "truncated: " : "damaged: ") +
                                      std::to_string(all.size() - p) + " payload bytes, the header says " +
                                      std::to_string(plen));
    data_ = all.substr(p);
    const std::uint32_t got = crc32_of(data_.data(), data_.size());
    if (got != pcrc) {
      char b[96];
      std::snprintf(b, sizeof b, "damaged (crc32 %08x, the header says %08x)", got, pcrc);
      throw StateFileError(path_, b);
    }
  }

  std::string path_;
  std::string data_;
  std::size_t pos_ = 0;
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
