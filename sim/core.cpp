#include "sim/core.h"

#include <sstream>

namespace qs {

std::string format_number(double v, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

void refuse_range(const std::string& key, double value, const std::string& allowed) {
  throw ParameterError(key + " = " + format_number(value) + " is out of range; allowed: " + allowed);
}

}  // namespace qs
