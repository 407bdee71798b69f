#pragma once
// Text helpers shared by the scene's key table (app/scene_keys.cpp) and its reader and validator
// (app/scene.cpp); not part of the interface.

#include <charconv>
#include <sstream>
#include <string>

namespace qs::scene_text {

/// A number for messages (10 significant digits).
inline std::string num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

/// A key's value as text: the shortest form that reads back as the same double (full precision
/// in /parameters and in the scene.toml of --resume).
inline std::string exact(double v) {
  char b[32];
  auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

/// "key 'K' = v is out of range; allowed: ...", the scene's wording.
inline std::string range_complaint(const std::string& key, double v, const std::string& allowed) {
  return "key '" + key + "' = " + num(v) + " is out of range; allowed: " + allowed;
}

}  // namespace qs::scene_text
