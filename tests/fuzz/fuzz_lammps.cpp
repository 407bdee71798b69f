// libFuzzer target: the LAMMPS data reader and the bed checks of bed.file (app/lammps_data.h) on
// arbitrary text, in memory (the file reader only adds the folder / device / size checks).
// Refusals (ParameterError) are the expected outcome; a crash, a sanitizer report or a broken
// promise (trap) is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "app/lammps_data.h"
#include "sim/core.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::LammpsData d = qs::parse_lammps_data(text, "fuzz.data");
    for (const auto& a : d.atoms)  // what the reader promises
      if (!(a.diameter > 0) || !std::isfinite(a.x) || a.x < d.xlo || a.x > d.xhi || a.y < d.ylo || a.y > d.yhi)
        __builtin_trap();
    const qs::LammpsBed b = qs::lammps_bed(d, "fuzz.data");
    if (b.particles.size() != d.atoms.size() || !(b.width > 0) || !(b.spread < 0.5)) __builtin_trap();
    for (const auto& p : b.particles)
      if (!(p.radius > 0) || p.x[0] < 0 || p.x[0] > b.width || p.x[1] < 0) __builtin_trap();
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
