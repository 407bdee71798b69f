#include "app/export.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "app/faults.h"
#include "app/h5md.h"
#include "sim/core.h"

namespace qs {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

void refuse_existing_output(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) throw ParameterError(path + ": output file exists; refusing to overwrite it");
}
void require_frames(const std::string& h5_path, std::int64_t frames) {
  if (frames == 0) throw ParameterError(h5_path + ": has no frames to export");
}

namespace {

/// Creates `path` exclusively (never replacing an existing file).
File create_exclusive(const std::string& path) {
  File f(std::fopen(path.c_str(), "wx"));
  if (!f) {
    refuse_existing_output(path);
    throw ParameterError(path + ": cannot create the output file");
  }
  return f;
}

/// Buffered text output with the shortest round-trip formatting of doubles.
class Out {
 public:
  Out(File f, std::string path) : f_(std::move(f)), path_(std::move(path)) { buf_.reserve(1 << 20); }
  Out& operator<<(const char* s) {
    buf_ += s;
    return *this;
  }
  Out& operator<<(const std::string& s) {
    buf_ += s;
    return *this;
  }
  Out& operator<<(char c) {
    buf_ += c;
    return *this;
  }
  template <class T>
  Out& num(T v) {
    std::array<char, 64> b{};
    const auto r = std::to_chars(b.data(), b.data() + b.size(), v);
    buf_.append(b.data(), r.ptr);
    if (buf_.size() > (1u << 20)) drain();
    return *this;
  }
  void drain() {
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_.get()) != buf_.size())
      throw std::runtime_error(path_ + ": write failed");
    buf_.clear();
  }
  void close() {
    drain();
    std::FILE* f = f_.release();
    if (std::fclose(f) != 0) throw std::runtime_error(path_ + ": write failed");
  }

 private:
  File f_;
  std::string path_;
  std::string buf_;
};

void box(Out& o, const RunMeta& m, double top) {
  o << "ITEM: BOX BOUNDS ff ff pp\n";
  o.num(0.0) << ' ';
  o.num(m.box_width) << '\n';
  o.num(0.0) << ' ';
  o.num(top) << '\n';
  o << "-0.01 0.01\n";
}

/// Density of each species (material index) as the scene resolved it, kg/m^3.
double species_density(const RunMeta& m, int species, const std::string& h5_path) {
  const char* key = species == 0   ? "resolved.bed_density"
                    : species == 1 ? "intruder.material.rho"
                                   : "wall.material.rho";
  const std::string v = m.parameter(key);
  double rho = 0;
  const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), rho);
  if (ec != std::errc() || p != v.data() + v.size() || !(rho > 0))
    throw ParameterError(h5_path + ": /parameters has no usable '" + key + "' (the density of species " +
                         std::to_string(species) + "), needed for the LAMMPS data file");
  return rho;
}

}  // namespace

void export_lammps_dump(const std::string& h5_path, const std::string& out_prefix) {
  const std::string atoms_path = out_prefix + ".dump", contacts_path = out_prefix + ".contacts.dump";
  for (const auto& p : {atoms_path, contacts_path}) refuse_existing_output(p);

  const H5mdReader r(h5_path);
  const RunMeta m = r.meta();
  const auto counts = r.counts();

  Out atoms(create_exclusive(atoms_path), atoms_path);
  std::unique_ptr<Out> contacts;
  if (m.write_contacts) contacts = std::make_unique<Out>(create_exclusive(contacts_path), contacts_path);

  const std::vector<double> tops = r.box_tops();
  for (std::int64_t k = 0; k < counts.frames; ++k) {
    if (stop_requested()) {  // SIGINT / SIGTERM: the dumps end with whole frames 0 .. k-1
      atoms.close();
      if (contacts) contacts->close();
      throw Interrupted("export interrupted by " + signal_name() + " after " + std::to_string(k) + " of " +
                        std::to_string(counts.frames) + " frames (" + atoms_path + " holds them whole)");
    }
    const Frame f = r.frame(k);
    const std::size_t n = f.id.size();
    const double top = tops.at(static_cast<std::size_t>(k));
    atoms << "ITEM: TIME\n";
    atoms.num(f.time) << '\n';
    atoms << "ITEM: TIMESTEP\n";
    atoms.num(f.step) << "\nITEM: NUMBER OF ATOMS\n";
    atoms.num(n) << '\n';
    box(atoms, m, top);
    atoms << "ITEM: ATOMS id type x y z vx vy vz radius omegaz\n";
    const bool vel = f.vx.size() == n && f.vy.size() == n && f.w.size() == n;
    for (std::size_t i = 0; i < n; ++i) {
      atoms.num(static_cast<std::uint64_t>(f.id[i]) + 1) << ' ';
      atoms.num(static_cast<int>(f.material[i]) + 1) << ' ';
      atoms.num(f.x[i]) << ' ';
      atoms.num(f.y[i]) << " 0 ";
      atoms.num(vel ? f.vx[i] : 0.0) << ' ';
      atoms.num(vel ? f.vy[i] : 0.0) << " 0 ";
      atoms.num(f.radius[i]) << ' ';
      atoms.num(vel ? f.w[i] : 0.0) << '\n';
    }
    if (contacts) {
      Out& c = *contacts;
      c << "ITEM: TIME\n";
      c.num(f.time) << '\n';
      c << "ITEM: TIMESTEP\n";
      c.num(f.step) << "\nITEM: NUMBER OF ENTRIES\n";
      c.num(f.contacts.size()) << '\n';
      box(c, m, top);
      c << "ITEM: ENTRIES id1 id2 wall fn ft delta\n";
      for (const auto& e : f.contacts) {
        c.num(static_cast<std::uint64_t>(e.i) + 1) << ' ';
        c.num(static_cast<std::uint64_t>(e.j) + 1) << ' ';
        c << (e.wall ? "1 " : "0 ");
        c.num(e.fn) << ' ';
        c.num(e.ft) << ' ';
        c.num(e.delta) << '\n';
      }
    }
  }
  atoms.close();
  if (contacts) contacts->close();
}

std::int64_t export_lammps_data(const std::string& h5_path, const std::string& out_path, std::int64_t frame) {
  refuse_existing_output(out_path);
  const H5mdReader r(h5_path);
  const RunMeta m = r.meta();
  const auto counts = r.counts();
  require_frames(h5_path, counts.frames);
  const std::int64_t k = frame < 0 ? counts.frames + frame : frame;
  if (k < 0 || k >= counts.frames)
    throw ParameterError("--frame " + std::to_string(frame) + " is out of range; the file has " +
                         std::to_string(counts.frames) + " frames (0 .. " + std::to_string(counts.frames - 1) +
                         ", or -1 for the last)");
  const Frame f = r.frame(k);
  const std::size_t n = f.id.size();
  const std::size_t types = std::max<std::size_t>(1, m.material_names.size());
  std::vector<double> rho(types);
  std::vector<bool> used(types, false);
  for (std::size_t i = 0; i < n; ++i) {
    const auto sp = static_cast<std::size_t>(f.material[i]);
    if (sp >= types)
      throw ParameterError(h5_path + ": particle " + std::to_string(f.id[i]) + " has species " + std::to_string(sp) +
                           " beyond the file's " + std::to_string(types) + " materials");
    if (!used[sp]) rho[sp] = species_density(m, static_cast<int>(sp), h5_path), used[sp] = true;
  }
  const double top = r.box_tops().at(static_cast<std::size_t>(k));

  Out o(create_exclusive(out_path), out_path);
  o << "LAMMPS data file written by quicksand export from " << h5_path << ", frame ";
  o.num(k) << ", step ";
  o.num(f.step) << ", time ";
  o.num(f.time) << " s (units si, dimension 2, atom_style sphere)\n\n";
  o.num(n) << " atoms\n";
  o.num(types) << " atom types\n\n0 ";
  o.num(m.box_width) << " xlo xhi\n0 ";
  o.num(top) << " ylo yhi\n-0.01 0.01 zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < n; ++i) {
    o.num(static_cast<std::uint64_t>(f.id[i]) + 1) << ' ';
    o.num(static_cast<int>(f.material[i]) + 1) << ' ';
    o.num(2 * f.radius[i]) << ' ';
    o.num(rho[static_cast<std::size_t>(f.material[i])]) << ' ';
    o.num(f.x[i]) << ' ';
    o.num(f.y[i]) << " 0 0 0 0\n";
  }
  const bool vel = f.vx.size() == n && f.vy.size() == n && f.w.size() == n;
  if (vel) {
    o << "\nVelocities\n\n";
    for (std::size_t i = 0; i < n; ++i) {
      o.num(static_cast<std::uint64_t>(f.id[i]) + 1) << ' ';
      o.num(f.vx[i]) << ' ';
      o.num(f.vy[i]) << " 0 0 0 ";
      o.num(f.w[i]) << '\n';
    }
  }
  o.close();
  return k;
}

}  // namespace qs
