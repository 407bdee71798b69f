// libFuzzer target: the LAMMPS data reader (app/lammps_data.h) on arbitrary text.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "app/lammps_data.h"
#include "sim/core.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/qs-fuzz-lammps-" + std::to_string(getpid()) + ".data";
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  try {
    const qs::LammpsData d = qs::read_lammps_data(path);
    for (const auto& a : d.atoms)  // what the reader promises
      if (!(a.diameter > 0) || !std::isfinite(a.x) || a.x < d.xlo || a.x > d.xhi) __builtin_trap();
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
