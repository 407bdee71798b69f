#include "sim/ranges.h"

#include <charconv>

#include "sim/core.h"

namespace qs {

namespace {
std::string shortest(double v) {
  char b[32];
  auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}
}  // namespace

std::string Range::text() const {
  const std::string sym = symbol;
  const std::string u = *unit ? std::string(" (") + unit + ")" : "";
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return shortest(lo) + (lo_closed ? " <= " : " < ") + (sym.empty() ? "x" : sym) + (hi_closed ? " <= " : " < ") +
           shortest(hi) + u;
  const std::string prefix = sym.empty() ? "" : sym + " ";
  if (has_lo) return prefix + (lo_closed ? ">= " : "> ") + shortest(lo) + u;
  if (has_hi) return prefix + (hi_closed ? "<= " : "< ") + shortest(hi) + u;
  return "finite" + u;
}

void check_range(const std::string& key, double v, const Range& r) {
  if (!r.contains(v)) refuse_range(key, v, r.text());
}

}  // namespace qs
