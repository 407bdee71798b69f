#include "app/lammps_data.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include "sim/core.h"

namespace qs {

namespace {

std::string g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::vector<std::string> tokens(const std::string& s) {
  std::vector<std::string> t;
  std::istringstream in(s);
  for (std::string w; in >> w;) t.push_back(w);
  return t;
}

bool to_num(const std::string& s, double& v) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
}
bool to_num(const std::string& s, long& v) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

// header keywords LAMMPS' read_data knows that a sphere bed does not use (their counts are ignored)
bool ignored_header(const std::vector<std::string>& t) {
  static const char* const kw[] = {"bonds", "angles",    "dihedrals", "impropers", "ellipsoids",
                                   "lines", "triangles", "bodies",    "types",     "atom"};
  for (const char* k : kw)
    if (t.back() == k) return true;
  return false;
}

bool section_name(const std::string& first) {
  return !first.empty() && std::isalpha(static_cast<unsigned char>(first[0]));
}

std::string read_data_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw ParameterError(path + ": is a folder, not a LAMMPS data file");
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec))
    throw ParameterError(path + ": not a regular file (a device or a pipe?); expected a LAMMPS data file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParameterError(path + ": cannot open the LAMMPS data file");
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxDataFileBytes)
    throw ParameterError(path + ": " + std::to_string(size) + " bytes; a LAMMPS data file is read up to " +
                         std::to_string(kMaxDataFileBytes) + " bytes (10,000,000 atoms)");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw ParameterError(path + ": read error");
  return text;
}

}  // namespace

LammpsData read_lammps_data(const std::string& path) { return parse_lammps_data(read_data_file(path), path); }

LammpsData parse_lammps_data(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  LammpsData d;
  long natoms = -1;
  bool box[3] = {false, false, false};
  std::string line;
  long lineno = 0;
  auto bad = [&](const std::string& what) -> void {
    throw ParameterError(path + ":" + std::to_string(lineno) + ": " + what);
  };
  if (text.empty() || !std::getline(in, line)) throw ParameterError(path + ": empty file, not a LAMMPS data file");
  ++lineno;  // the title line
  enum { header, atoms, other } part = header;
  long atoms_line = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    const std::vector<std::string> t = tokens(line.substr(0, hash));
    if (t.empty()) continue;
    if (section_name(t[0])) {
      if (part == header && natoms < 0) bad("section '" + t[0] + "' before the 'N atoms' header line");
      if (t[0] == "Atoms") {
        if (atoms_line) bad("a second Atoms section (the first is at line " + std::to_string(atoms_line) + ")");
        if (t.size() != 1) bad("expected 'Atoms' or 'Atoms # sphere'");
        if (hash != std::string::npos) {
          const auto style = tokens(line.substr(hash + 1));
          if (style.empty() || style[0] != "sphere")
            bad("Atoms section of style '" + (style.empty() ? std::string() : style[0]) +
                "': only atom_style sphere is supported ('Atoms # sphere')");
        }
        atoms_line = lineno;
        part = atoms;
      } else {
        part = other;  // Velocities, Masses, Bonds, ... Coeffs: not needed for a bed
      }
      continue;
    }
    if (part == header) {
      if (t.size() >= 4 && t[t.size() - 2].size() == 3 && t.back().size() == 3 && t.back().substr(1) == "hi" &&
          t[t.size() - 2].substr(1) == "lo") {
        if (t.size() != 4) bad("expected 'lo hi " + t[2] + " " + t[3] + "'");
        const int axis = t[2][0] - 'x';
        if (axis < 0 || axis > 2 || t[3][0] != t[2][0]) bad("unknown box line '" + t[2] + " " + t[3] + "'");
        double lo = 0, hi = 0;
        if (!to_num(t[0], lo) || !to_num(t[1], hi) || !(lo < hi))
          bad(std::string(1, t[2][0]) + "lo " + t[2][0] + "hi must be finite numbers with lo < hi");
        (axis == 0 ? d.xlo : axis == 1 ? d.ylo : d.zlo) = lo;
        (axis == 0 ? d.xhi : axis == 1 ? d.yhi : d.zhi) = hi;
        box[axis] = true;
      } else if (t.size() == 6 && t[3] == "xy" && t[4] == "xz" && t[5] == "yz") {
        bad("a triclinic box (xy xz yz) is not supported: quicksand's box is rectangular");
      } else if (t.size() == 2 && t[1] == "atoms") {
        if (!to_num(t[0], natoms) || natoms < 0 || natoms > 100000000)
          bad("expected 'N atoms' with 0 <= N <= 100000000");
      } else if (t.size() >= 2 && ignored_header(t)) {
        long n = 0;
        if (!to_num(t[0], n) || n < 0) bad("expected a count >= 0 before '" + t[1] + "'");
      } else {
        bad("unexpected header line (expected 'N atoms', 'lo hi xlo xhi', ...: LAMMPS' read_data header)");
      }
      continue;
    }
    if (part == other) continue;
    // an Atoms line of atom_style sphere
    if (t.size() != 7 && t.size() != 10)
      bad("expected 'id type diameter density x y z [ix iy iz]' (atom_style sphere), found " +
          std::to_string(t.size()) + " values");
    if (static_cast<long>(d.atoms.size()) == natoms) bad("more atoms than the header's " + std::to_string(natoms));
    LammpsAtom a{};
    long type = 0;
    if (!to_num(t[0], a.id) || a.id < 1) bad("atom id '" + t[0] + "': expected an integer >= 1");
    if (!to_num(t[1], type) || type < 1 || type > 1000000) bad("atom type '" + t[1] + "': expected an integer >= 1");
    a.type = static_cast<int>(type);
    if (!to_num(t[2], a.diameter) || !(a.diameter > 0)) bad("diameter '" + t[2] + "': expected a finite number > 0");
    if (!to_num(t[3], a.density) || !(a.density > 0)) bad("density '" + t[3] + "': expected a finite number > 0");
    if (!to_num(t[4], a.x) || !to_num(t[5], a.y) || !to_num(t[6], a.z)) bad("x y z: expected finite numbers");
    for (std::size_t k = 7; k < t.size(); ++k) {
      long im = 0;
      if (!to_num(t[k], im)) bad("image flag '" + t[k] + "': expected an integer");
    }
    a.line = lineno;
    d.atoms.push_back(a);
  }
  lineno = 0;
  const auto whole = [&](const std::string& what) { throw ParameterError(path + ": " + what); };
  if (natoms < 0) whole("no 'N atoms' header line: not a LAMMPS data file");
  if (!box[0] || !box[1]) whole("no 'xlo xhi' and 'ylo yhi' header lines");
  if (natoms > 0 && !atoms_line) whole("no Atoms section (the header says " + std::to_string(natoms) + " atoms)");
  if (static_cast<long>(d.atoms.size()) != natoms)
    throw ParameterError(path + ":" + std::to_string(atoms_line) + ": the header says " + std::to_string(natoms) +
                         " atoms, the Atoms section holds " + std::to_string(d.atoms.size()));
  std::vector<std::pair<long, long>> ids;  // id, line
  ids.reserve(d.atoms.size());
  for (const LammpsAtom& a : d.atoms) {
    ids.emplace_back(a.id, a.line);
    if (a.x < d.xlo || a.x > d.xhi || a.y < d.ylo || a.y > d.yhi || (box[2] && (a.z < d.zlo || a.z > d.zhi)))
      throw ParameterError(path + ":" + std::to_string(a.line) + ": atom " + std::to_string(a.id) + " at (" + g(a.x) +
                           ", " + g(a.y) + ", " + g(a.z) + ") is outside the box [" + g(d.xlo) + ", " + g(d.xhi) +
                           "] x [" + g(d.ylo) + ", " + g(d.yhi) + "]" +
                           (box[2] ? " x [" + g(d.zlo) + ", " + g(d.zhi) + "]" : std::string()));
  }
  std::sort(ids.begin(), ids.end());
  for (std::size_t i = 1; i < ids.size(); ++i)
    if (ids[i].first == ids[i - 1].first)
      throw ParameterError(path + ":" + std::to_string(std::max(ids[i].second, ids[i - 1].second)) + ": atom id " +
                           std::to_string(ids[i].first) + " again (also at line " +
                           std::to_string(std::min(ids[i].second, ids[i - 1].second)) + ")");
  return d;
}

void write_lammps_data(const std::string& path, const std::vector<ParticleSpec<2>>& particles, double width,
                       double height, double rho) {
  if (std::ifstream(path)) throw ParameterError(path + ": exists; refusing to overwrite it");
  std::ofstream out(path);
  if (!out) throw ParameterError(path + ": cannot write");
  out.precision(17);
  out << "LAMMPS data file written by quicksand (atom type 2: for an intruder added by the deck)\n\n"
      << particles.size() << " atoms\n2 atom types\n\n0 " << width << " xlo xhi\n0 " << height
      << " ylo yhi\n-0.01 0.01 zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < particles.size(); ++i)
    out << i + 1 << " 1 " << 2 * particles[i].radius << ' ' << rho << ' ' << particles[i].x[0] << ' '
        << particles[i].x[1] << " 0 0 0 0\n";
  if (!out) throw ParameterError(path + ": write failed");
}

LammpsBed read_lammps_bed(const std::string& path) {
  const std::string text = read_data_file(path);
  LammpsBed b = lammps_bed(parse_lammps_data(text, path), path);
  b.content_hash = fnv1a(text);  // over the bytes
  return b;
}

LammpsBed lammps_bed(const LammpsData& d, const std::string& path) {
  const auto at = [&](const LammpsAtom& a) { return path + ":" + std::to_string(a.line) + ": "; };
  if (d.atoms.empty()) throw ParameterError(path + ": holds no atoms; a bed needs at least one");
  LammpsBed b;
  const LammpsAtom& first = d.atoms.front();
  double sum_d = 0;
  for (const LammpsAtom& a : d.atoms) {
    if (std::abs(a.z - first.z) > 1e-9 * first.diameter)
      throw ParameterError(at(a) + "atom " + std::to_string(a.id) + " has z = " + g(a.z) + ", line " +
                           std::to_string(first.line) + " z = " + g(first.z) +
                           ": a 3D bed; a quicksand bed is quasi-2D (every centre in one plane)");
    if (std::abs(a.density - first.density) > 1e-9 * first.density)
      throw ParameterError(at(a) + "atom " + std::to_string(a.id) + " has density " + g(a.density) + ", line " +
                           std::to_string(first.line) + " " + g(first.density) +
                           " kg/m^3: a quicksand bed is of one material (one density)");
    sum_d += a.diameter;
  }
  b.density = first.density;
  b.width = d.xhi - d.xlo;
  b.mean_diameter = sum_d / static_cast<double>(d.atoms.size());
  const LammpsAtom* widest = &first;
  for (const LammpsAtom& a : d.atoms) {
    const double dev = std::abs(a.diameter / b.mean_diameter - 1);
    if (dev > b.spread) b.spread = dev, widest = &a;
  }
  if (!(b.spread < 0.5))
    throw ParameterError(at(*widest) + "atom " + std::to_string(widest->id) + " has diameter " + g(widest->diameter) +
                         " m, " + g(100 * b.spread) + " % from the mean " + g(b.mean_diameter) +
                         " m; allowed: a size spread below 50 % (bed.spread < 0.5)");
  // inside the side walls and above the floor, within the overlap tolerance
  for (const LammpsAtom& a : d.atoms) {
    const double r = 0.5 * a.diameter, tol = kBedOverlapTolerance * r;
    const double over = std::max({d.xlo - (a.x - r), (a.x + r) - d.xhi, d.ylo - (a.y - r)});
    if (over > tol)
      throw ParameterError(at(a) + "atom " + std::to_string(a.id) + " at (" + g(a.x) + ", " + g(a.y) + "), radius " +
                           g(r) + " m, reaches " + g(over / r) +
                           " radii into a wall (xlo, xhi or the floor ylo); allowed: " + g(kBedOverlapTolerance));
  }
  // no two particles overlapping beyond the tolerance: a grid of cells of the largest diameter
  double dmax = 0;
  for (const LammpsAtom& a : d.atoms) dmax = std::max(dmax, a.diameter);
  const auto cell = [&](double v, double lo) {
    return static_cast<long long>(std::min(std::floor((v - lo) / dmax), 1e15));
  };
  std::vector<std::tuple<long long, long long, std::size_t>> cells;  // (cy, cx, atom)
  cells.reserve(d.atoms.size());
  for (std::size_t i = 0; i < d.atoms.size(); ++i)
    cells.emplace_back(cell(d.atoms[i].y, d.ylo), cell(d.atoms[i].x, d.xlo), i);
  std::sort(cells.begin(), cells.end());
  for (const auto& [cy, cx, i] : cells) {
    const LammpsAtom& a = d.atoms[i];
    for (long long dy = -1; dy <= 1; ++dy)
      for (long long dx = -1; dx <= 1; ++dx) {
        const auto lo = std::lower_bound(cells.begin(), cells.end(), std::make_tuple(cy + dy, cx + dx, std::size_t{0}));
        for (auto it = lo; it != cells.end() && std::get<0>(*it) == cy + dy && std::get<1>(*it) == cx + dx; ++it) {
          const std::size_t j = std::get<2>(*it);
          if (j <= i) continue;
          const LammpsAtom& c = d.atoms[j];
          const double ra = 0.5 * a.diameter, rc = 0.5 * c.diameter;
          const double dist = std::hypot(a.x - c.x, a.y - c.y), overlap = ra + rc - dist;
          if (overlap > kBedOverlapTolerance * std::min(ra, rc))
            throw ParameterError(at(c) + "atom " + std::to_string(c.id) + " overlaps atom " + std::to_string(a.id) +
                                 " (line " + std::to_string(a.line) + ") by " + g(overlap / std::min(ra, rc)) +
                                 " of the smaller radius; allowed: " + g(kBedOverlapTolerance) +
                                 " (a settled bed: about 1e-4)");
        }
      }
  }
  std::vector<const LammpsAtom*> order;
  for (const LammpsAtom& a : d.atoms) order.push_back(&a);
  std::sort(order.begin(), order.end(), [](const LammpsAtom* p, const LammpsAtom* q) { return p->id < q->id; });
  for (const LammpsAtom* a : order) {
    ParticleSpec<2> p;
    p.x = {a->x - d.xlo, a->y - d.ylo};
    p.v = {0.0, 0.0};
    p.w = {0.0};
    p.radius = 0.5 * a->diameter;
    p.material = 0;
    b.particles.push_back(p);
  }
  return b;
}

}  // namespace qs
