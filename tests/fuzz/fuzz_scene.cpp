// libFuzzer target: the scene parser with --set. Input: TOML text, optionally followed by a line
// "--set" and one key=value assignment per line. Refusals (ParameterError) are the expected
// outcome of bad input; anything else (a crash, a sanitizer report, another exception) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "app/scene.h"
#include "sim/core.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const auto cut = in.find("\n--set\n");
  const std::string toml = in.substr(0, cut);
  try {
    qs::Scene s = qs::parse_scene(toml, "fuzz.toml");
    if (cut != std::string::npos) {
      std::size_t p = cut + 7;
      while (p < in.size()) {
        const auto e = in.find('\n', p);
        qs::apply_setting(s, in.substr(p, e == std::string::npos ? std::string::npos : e - p));
        if (e == std::string::npos) break;
        p = e + 1;
      }
    }
    qs::validate_scene(s, "fuzz.toml");
    (void)qs::scene_parameters(s);
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
