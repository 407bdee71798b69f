// libFuzzer target: the sweep file parser and the case expansion (app/sweep.h) on arbitrary
// text: parse_sweep, then expand_sweep (the Cartesian product, each case checked as a scene) and
// the case names. A base scene the text names is read like any scene (the seeds use none or an
// example). Refusals (ParameterError) are the expected outcome; a crash or a sanitizer report is a
// bug.
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include "app/sweep.h"
#include "sim/core.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::SweepSpec spec = qs::parse_sweep(text, "fuzz-sweep.toml");
    const auto cases = qs::expand_sweep(spec);
    std::set<std::string> names;
    for (const auto& c : cases)
      if (!names.insert(c.name).second || c.name.empty() || c.name.find('/') != std::string::npos)
        __builtin_trap();  // case names are unique folder names
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
