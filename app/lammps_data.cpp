#include "app/lammps_data.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "sim/core.h"

namespace qs {

LammpsData read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParameterError(path + ": cannot open the LAMMPS data file");
  LammpsData d;
  long natoms = -1;
  std::string line;
  long lineno = 0;
  auto bad = [&](const std::string& what) { throw ParameterError(path + ":" + std::to_string(lineno) + ": " + what); };
  std::getline(in, line);  // title line
  ++lineno;
  bool in_atoms = false;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    std::string body = line.substr(0, hash);
    std::istringstream ls(body);
    std::string first;
    if (!(ls >> first)) continue;
    if (in_atoms) {
      if (first == "Velocities" || first == "Bonds" || first == "Masses") break;
      LammpsAtom a{};
      std::istringstream as(body);
      double z = 0;
      if (!(as >> a.id >> a.type >> a.diameter >> a.density >> a.x >> a.y >> z))
        bad("expected 'id type diameter density x y z' (atom_style sphere)");
      if (!(a.diameter > 0) || !std::isfinite(a.diameter)) bad("diameter must be finite and > 0");
      if (!(a.density > 0) || !std::isfinite(a.density)) bad("density must be finite and > 0");
      if (!std::isfinite(a.x) || !std::isfinite(a.y)) bad("position must be finite");
      d.atoms.push_back(a);
      if (static_cast<long>(d.atoms.size()) == natoms) break;
      continue;
    }
    if (line.find("atoms") != std::string::npos && line.find("types") == std::string::npos) {
      const auto [p, ec] = std::from_chars(first.data(), first.data() + first.size(), natoms);
      if (ec != std::errc() || p != first.data() + first.size() || natoms < 0 || natoms > 100000000)
        bad("expected 'N atoms' with 0 <= N <= 100000000");
    } else if (line.find("xlo xhi") != std::string::npos) {
      std::istringstream(body) >> d.xlo >> d.xhi;
    } else if (line.find("ylo yhi") != std::string::npos) {
      std::istringstream(body) >> d.ylo >> d.yhi;
    } else if (first == "Atoms") {
      if (line.find("sphere") == std::string::npos && hash != std::string::npos)
        bad("only atom_style sphere is supported ('Atoms # sphere')");
      in_atoms = true;
    }
  }
  if (natoms < 0) throw ParameterError(path + ": no 'N atoms' header line");
  if (static_cast<long>(d.atoms.size()) != natoms)
    throw ParameterError(path + ": header says " + std::to_string(natoms) + " atoms, found " +
                         std::to_string(d.atoms.size()));
  if (!(d.xhi > d.xlo) || !std::isfinite(d.xlo) || !std::isfinite(d.xhi))
    throw ParameterError(path + ": xlo xhi must be finite with xlo < xhi");
  if (!(d.yhi > d.ylo) || !std::isfinite(d.ylo) || !std::isfinite(d.yhi))
    throw ParameterError(path + ": ylo yhi must be finite with ylo < yhi");
  for (const LammpsAtom& a : d.atoms)
    if (a.x < d.xlo || a.x > d.xhi || a.y < d.ylo || a.y > d.yhi)
      throw ParameterError(path + ": atom " + std::to_string(a.id) + " at (" + std::to_string(a.x) + ", " +
                           std::to_string(a.y) + ") is outside the box");
  return d;
}

void write_lammps_data(const std::string& path, const std::vector<ParticleSpec<2>>& particles, double width,
                       double height, double rho) {
  if (std::ifstream(path)) throw ParameterError(path + ": exists; refusing to overwrite it");
  std::ofstream out(path);
  if (!out) throw ParameterError(path + ": cannot write");
  out.precision(17);
  out << "LAMMPS data file written by quicksand bench\n\n"
      << particles.size() << " atoms\n2 atom types\n\n0 " << width << " xlo xhi\n0 " << height
      << " ylo yhi\n-0.01 0.01 zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < particles.size(); ++i)
    out << i + 1 << " 1 " << 2 * particles[i].radius << ' ' << rho << ' ' << particles[i].x[0] << ' '
        << particles[i].x[1] << " 0 0 0 0\n";
  if (!out) throw ParameterError(path + ": write failed");
}

}  // namespace qs
