#include "sim/core.h"

#include <charconv>
#include <sstream>

namespace qs {

std::string format_number(double v, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

std::string exact_number(double v) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

void refuse_range(const std::string& key, double value, const std::string& allowed) {
  throw ParameterError(key + " = " + format_number(value) + " is out of range; allowed: " + allowed);
}

}  // namespace qs
