// libFuzzer target: the LAMMPS dump importer (import-lammps: app/lammps_dump.h, app/lammps_engine.h)
// on arbitrary text. The input is three texts separated by a byte 0x01: the deck's intruder.txt,
// the particle dump and the contact dump; they are parsed and converted to frames and samples for
// a two-grain deck (atoms 1, 2 the bed, 3 the intruder). Refusals (ParameterError) are the
// expected outcome; a crash, a sanitizer report or a broken promise (trap) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "app/lammps_dump.h"
#include "app/lammps_engine.h"
#include "app/scene.h"
#include "sim/core.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const qs::Scene scene = [] {
    qs::Scene s = qs::quick_scene();
    s.bed_count = 2;
    return s;
  }();
  const std::string in(reinterpret_cast<const char*>(data), size);
  std::string part[3];
  for (std::size_t k = 0, p = 0; k < 3 && p <= in.size(); ++k) {
    const auto e = in.find('\x01', p);
    part[k] = in.substr(p, e == std::string::npos ? std::string::npos : e - p);
    if (e == std::string::npos) break;
    p = e + 1;
  }
  qs::LammpsExportFacts ex;
  ex.dt = 1e-5;
  ex.release_y = 0.05;  // the intruder (R = 5 mm) well above the floor zone
  ex.bed_particles = 2;
  try {
    const auto frames = qs::parse_dump(part[1], "particles.dump");
    const auto contacts = qs::parse_dump(part[2], "contacts.dump");
    const qs::LammpsRun run =
        qs::convert_lammps_run(scene, ex, part[0], "intruder.txt", frames, "particles.dump", contacts, "contacts.dump");
    for (const auto& f : run.frames) {  // what the import promises the H5MD writer
      if (f.x.size() != 3 || f.material.size() != 3) __builtin_trap();
      for (const auto m : f.material)
        if (m > 1) __builtin_trap();
      for (const auto& c : f.contacts)
        if (c.i > 2 || c.j > 2 || c.i == c.j) __builtin_trap();
    }
  } catch (const qs::ParameterError&) {
  }
  return 0;
}
