// export-scene (a LAMMPS deck of a scene) and import-lammps (its dumps back to H5MD); see
// lammps_engine.h for how the deck matches quicksand's contact law.
#include "app/lammps_engine.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "app/bed_prep.h"
#include "app/commands.h"
#include "app/experiment.h"
#include "app/h5md.h"
#include "app/scene.h"
#include "sim/core.h"
#include "sim/material.h"
#include "sim/regime.h"
#include "sim/restitution.h"

namespace qs {
namespace {

namespace fs = std::filesystem;

std::string num(double v) {  // round-trip text
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw ParameterError(where + ": " + what); }

// "key = value" lines (export.txt)
std::map<std::string, std::string> read_pairs(const fs::path& p) {
  std::ifstream in(p);
  if (!in) bad(p.string(), "cannot open (written by `quicksand export-scene` beside the deck)");
  std::map<std::string, std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 3);
  }
  return out;
}

double number(const std::map<std::string, std::string>& m, const std::string& key, const std::string& file) {
  const auto it = m.find(key);
  if (it == m.end()) bad(file, "no '" + key + "'");
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size() || !std::isfinite(v)) throw std::invalid_argument("x");
    return v;
  } catch (const std::exception&) {
    bad(file, "'" + key + "' = '" + it->second + "' is not a finite number");
  }
}

// One block of a LAMMPS text dump: its timestep, optional time, column names and rows.
struct DumpBlock {
  std::int64_t step = 0;
  double time = -1;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

std::vector<DumpBlock> read_dump(const std::string& path) {
  std::ifstream in(path);
  if (!in) bad(path, "cannot open the dump");
  std::vector<DumpBlock> out;
  std::string line;
  long ln = 0;
  DumpBlock cur;
  double pending_time = -1;
  long expect = -1;
  auto next = [&](std::string& l) {
    if (!std::getline(in, l)) bad(path + ":" + std::to_string(ln), "the dump ends inside a block");
    ++ln;
  };
  auto to_number = [&](const std::string& l) {
    try {
      return std::stod(l);
    } catch (const std::exception&) {
      bad(path + ":" + std::to_string(ln), "expected a number, found '" + l.substr(0, 40) + "'");
    }
  };
  while (std::getline(in, line)) {
    ++ln;
    if (line == "ITEM: TIME") {
      next(line);
      pending_time = to_number(line);
    } else if (line == "ITEM: TIMESTEP") {
      next(line);
      cur = {};
      cur.step = static_cast<std::int64_t>(to_number(line));
      cur.time = pending_time;
      pending_time = -1;
    } else if (line.rfind("ITEM: NUMBER OF", 0) == 0) {
      next(line);
      expect = static_cast<long>(to_number(line));
      if (expect < 0 || expect > 100000000) bad(path + ":" + std::to_string(ln), "a count of " + line);
    } else if (line.rfind("ITEM: BOX BOUNDS", 0) == 0) {
      for (int k = 0; k < 3; ++k) next(line);
    } else if (line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0) {
      if (expect < 0) bad(path + ":" + std::to_string(ln), "ITEM: ATOMS/ENTRIES before ITEM: NUMBER OF");
      std::stringstream ss(line.substr(line.find(':') + 1));
      std::string w;
      ss >> w;  // ATOMS / ENTRIES
      while (ss >> w) cur.columns.push_back(w);
      for (long r = 0; r < expect; ++r) {
        next(line);
        std::stringstream rs(line);
        std::vector<double> row;
        double v;
        while (rs >> v) row.push_back(v);
        if (row.size() != cur.columns.size())
          bad(path + ":" + std::to_string(ln), "a row of " + std::to_string(row.size()) + " values under " +
                                                   std::to_string(cur.columns.size()) + " columns");
        cur.rows.push_back(std::move(row));
      }
      out.push_back(std::move(cur));
      cur = {};
      expect = -1;
    } else if (!line.empty()) {
      bad(path + ":" + std::to_string(ln), "not a LAMMPS text dump line: '" + line.substr(0, 60) + "'");
    }
  }
  return out;
}

std::size_t column(const DumpBlock& b, const std::string& name, const std::string& file) {
  const auto it = std::find(b.columns.begin(), b.columns.end(), name);
  if (it == b.columns.end()) bad(file, "the dump has no column '" + name + "' (written by an exported deck?)");
  return static_cast<std::size_t>(it - b.columns.begin());
}

}  // namespace

double tsuji_alpha(double e) {
  return 1.2728 - 4.2783 * e + 11.087 * std::pow(e, 2) - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
         18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

double tsuji_restitution_for(double alpha) {
  if (!(alpha <= tsuji_alpha(0.0) && alpha >= tsuji_alpha(1.0)))
    throw ParameterError("damping coefficient " + format_number(alpha) + " is outside Tsuji's range [" +
                         format_number(tsuji_alpha(1.0)) + ", " + format_number(tsuji_alpha(0.0)) + "]");
  double lo = 0, hi = 1;  // tsuji_alpha decreases on [0, 1]
  for (int k = 0; k < 200 && hi - lo > 0; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (tsuji_alpha(mid) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

int cmd_export_scene(const ExportSceneOptions& o) {
  if (o.format != "lammps") throw ParameterError("export-scene --format " + o.format + ": allowed: lammps");
  if (o.outdir.empty()) throw ParameterError("export-scene: give the folder to write with -o DIR");
  RunOptions ro;
  ro.scene = o.scene;
  ro.sets = o.sets;
  std::string source, text;
  const Scene s = resolve_scene(ro, source, text);
  if (s.law != "hertz")
    throw ParameterError(source + ": contact.law = " + s.law +
                         " has no exact LAMMPS counterpart in export-scene (its damping form differs); use hertz");
  if (s.rolling)
    throw ParameterError(source +
                         ": contact.rolling = true: quicksand's rolling spring k_r = k_t varies with the "
                         "contact radius, LAMMPS' rolling sds has a constant k_r; not exported");
  const fs::path dir = o.outdir;
  if (fs::exists(dir) && !fs::is_empty(dir) && !o.overwrite)
    throw ParameterError("output folder " + dir.string() + " exists; refusing to overwrite it (--overwrite)");

  const PreparedBed bed = prepare_bed(s, [](const std::string& m) {
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  });
  const Experiment exp(s, bed);  // the release and the time step exactly as `quicksand run` has them
  const double dt = exp.world().dt(), y0 = exp.release_y(), R = 0.5 * s.intruder_d(), W = s.bed_width;
  const std::size_t nbed = bed.particles.size();

  // damping: each type's e for LAMMPS, with alpha_T(e_T) = sqrt(3/2) alpha(e) (see the header)
  const Material& mb = s.bed_material;
  const Material& mi = s.intruder_material;
  const Material& mw = s.wall_material;
  auto e_lammps = [](double e) {
    return tsuji_restitution_for(std::sqrt(1.5) * alpha_for_restitution(NormalLaw::hertz, e));
  };
  const double e_bed = e_lammps(mb.restitution), e_int = e_lammps(mi.restitution);
  const double e_wall = e_lammps(std::sqrt(mb.restitution * mw.restitution));
  const double mu_wall = std::sqrt(mb.friction * mw.friction);
  const double rho_b = s.bed_density();
  const std::int64_t nsteps = std::llround(s.max_time / dt);
  const std::int64_t every_k = std::max<std::int64_t>(1, std::llround(s.kinematics_interval / dt));
  const std::int64_t every_f = std::max<std::int64_t>(1, std::llround(s.frame_interval / dt));

  fs::create_directories(dir);
  double top = y0 + R;
  {
    std::ofstream d(dir / "bed.data");
    d << "LAMMPS data file: quicksand export-scene of '" << s.name << "' (bed key " << bed.key
      << "), the settled bed and the intruder at its release, at rest\n\n"
      << nbed + 1 << " atoms\n2 atom types\n\n0 " << num(W) << " xlo xhi\n0 " << num(2 * top) << " ylo yhi\n"
      << num(-s.bed_diameter) << " " << num(s.bed_diameter) << " zlo zhi\n\nAtoms # sphere\n\n";
    for (std::size_t k = 0; k < nbed; ++k) {
      const auto& p = bed.particles[k];
      top = std::max(top, p.x[1] + p.radius);
      d << k + 1 << " 1 " << num(2 * p.radius) << " " << num(rho_b) << " " << num(p.x[0]) << " " << num(p.x[1])
        << " 0\n";
    }
    d << nbed + 1 << " 2 " << num(2 * R) << " " << num(mi.rho) << " " << num(0.5 * W) << " " << num(y0) << " 0\n";
    if (!d) throw std::runtime_error("cannot write " + (dir / "bed.data").string());
  }
  const std::string tdr = num(s.tangential_damping_ratio);
  // limit_damping: F_n >= 0, as quicksand clamps it
  auto law = [&](double E, double nu, double e, double mu) {
    return "hertz/material " + num(E) + " " + num(e) + " " + num(nu) + " tangential mindlin NULL " + tdr + " " +
           num(mu) + " damping tsuji limit_damping";
  };
  // The bed-intruder pair is written explicitly, not left to LAMMPS' mixing: with mixed 1-2
  // coefficients Debian's LAMMPS 2022 ran nondeterministically (identical inputs: 1 run in 3
  // stable, 2 shooting the intruder out within 0.4 ms). For an explicit pair hertz/material takes
  // E* = E / (2 (1 - nu^2)) and G* = E / (4 (2 - nu)(1 + nu)) of the one (E, nu) given, so the
  // (E, nu) giving quicksand's E* and G* are nu = (1 - 4 r) / (1 - 2 r), r = G*/E*, and
  // E = 2 (1 - nu^2) E*.
  const double Es = effective_modulus(mb, mi), r = effective_shear_modulus(mb, mi) / Es;
  const double nu12 = (1 - 4 * r) / (1 - 2 * r), E12 = 2 * (1 - nu12 * nu12) * Es;
  if (!(nu12 > -1 && nu12 < 0.5))
    throw ParameterError(source + ": the bed-intruder G*/E* = " + format_number(r) +
                         " has no (E, nu) for an explicit LAMMPS pair (nu would be " + format_number(nu12) + ")");
  const double e12 = e_lammps(std::sqrt(mb.restitution * mi.restitution));
  // fix wall/gran treats wall and particle as one (E, nu) too: the same solution for bed-wall
  const double Ebw = effective_modulus(mb, mw), rw = effective_shear_modulus(mb, mw) / Ebw;
  const double nuw = (1 - 4 * rw) / (1 - 2 * rw), Ew = 2 * (1 - nuw * nuw) * Ebw;
  if (!(nuw > -1 && nuw < 0.5))
    throw ParameterError(source + ": the bed-wall G*/E* = " + format_number(rw) + " has no (E, nu) for fix wall/gran");
  const double mu12 = std::sqrt(mb.friction * mi.friction);
  {
    std::ofstream l(dir / "in.quicksand.lmp");
    l << "# LAMMPS input written by `quicksand export-scene` from " << source << " (scene '" << s.name << "').\n"
      << "# Run: lmp -in in.quicksand.lmp   or   mpirun -np N lmp -in in.quicksand.lmp\n"
      << "# Then: quicksand import-lammps particles.dump contacts.dump -o run.h5\n"
      << "# Contact law as quicksand's (docs/lammps-engine.md): Hertz + Mindlin, viscous damping matched to\n"
      << "# quicksand's calibrated alpha through Tsuji's e (bed e " << num(mb.restitution) << " -> " << num(e_bed)
      << ", intruder " << num(mi.restitution) << " -> " << num(e_int) << ", wall " << num(e_wall) << ").\n"
      << "units si\ndimension 2\natom_style sphere\natom_modify map array\nboundary f fm p\ncomm_modify vel yes\n"
      << "processors * 1 1\n"
      << "read_data bed.data\n"
      << "pair_style granular\n"
      << "pair_coeff 1 1 " << law(mb.E, mb.nu, e_bed, mb.friction) << "\n"
      << "pair_coeff 2 2 " << law(mi.E, mi.nu, e_int, mi.friction) << "\n"
      << "pair_coeff 1 2 " << law(E12, nu12, e12, mu12) << "\n"
      << "neighbor " << num(s.skin) << " multi\nneigh_modify delay 0 every 1 check yes\n"
      << "timestep " << num(dt) << "\n"
      << "fix integ all nve/sphere\nfix grav all gravity 9.81 vector 0 -1 0\n"
      << "fix walls all wall/gran granular " << law(Ew, nuw, e_wall, mu_wall) << " xplane 0.0 " << num(W) << "\n"
      << "fix floor all wall/gran granular " << law(Ew, nuw, e_wall, mu_wall) << " yplane 0.0 NULL\n"
      << "fix 2d all enforce2d\n"
      << "compute cn all contact/atom\n"
      << "variable yi equal y[" << nbed + 1 << "]\nvariable vyi equal vy[" << nbed + 1 << "]\n"
      << "variable fyi equal fy[" << nbed + 1 << "]\n"
      << "# the intruder: time, y, vy, total force fy (gravity included), contacts\n"
      << "fix kin all print " << every_k
      << " \"$(step) $(time:%.17g) $(v_yi:%.17g) $(v_vyi:%.17g) $(v_fyi:%.17g) $(c_cn[" << nbed + 1
      << "]:%.0f)\" file intruder.txt screen no\n"
      << "dump parts all custom " << every_f << " particles.dump id type radius x y vx vy omegaz\n"
      << "dump_modify parts sort id format float %.17g time yes\n"
      << "compute pl all pair/local dist force\ncompute pi all property/local patom1 patom2\n"
      << "dump cont all local " << every_f << " contacts.dump c_pi[1] c_pi[2] c_pl[1] c_pl[2]\n"
      << "dump_modify cont format float %.17g\n"
      << "thermo " << std::max<std::int64_t>(1, nsteps / 20) << "\n"
      << "run " << nsteps << "\n";
    if (!l) throw std::runtime_error("cannot write " + (dir / "in.quicksand.lmp").string());
  }
  std::ofstream(dir / "scene.toml") << scene_toml(s);
  std::ofstream(dir / "export.txt") << "dt = " << num(dt) << "\nrelease_y = " << num(y0) << "\nintruder_id = " << nbed
                                    << "\nbed_particles = " << nbed << "\nsteps = " << nsteps
                                    << "\nbed_key = " << bed.key << "\n";
  std::printf(
      "wrote %s: in.quicksand.lmp (dt = %s s, %lld steps, kinematics every %lld, frames every %lld), bed.data "
      "(%zu particles + the intruder at y0 = %s m), scene.toml, export.txt\n  run:    cd %s && lmp -in "
      "in.quicksand.lmp\n  import: quicksand import-lammps %s -o %s\n",
      dir.string().c_str(), num(dt).c_str(), static_cast<long long>(nsteps), static_cast<long long>(every_k),
      static_cast<long long>(every_f), nbed, num(y0).c_str(), dir.string().c_str(),
      ((dir / "particles.dump").string() + " " + (dir / "contacts.dump").string()).c_str(),
      (dir / "run.h5").string().c_str());
  return 0;
}

int cmd_import_lammps(const ImportLammpsOptions& o) {
  if (o.out.empty()) throw ParameterError("import-lammps: give the file to write with -o run.h5");
  if (fs::exists(o.out) && !o.overwrite)
    throw ParameterError("output file " + o.out + " exists; refusing to overwrite it (--overwrite)");
  const fs::path dir = fs::path(o.dump).parent_path();
  const Scene s = load_scene((dir / "scene.toml").string());
  const auto ex = read_pairs(dir / "export.txt");
  const std::string exf = (dir / "export.txt").string();
  const double dt = number(ex, "dt", exf), y0 = number(ex, "release_y", exf);
  const auto nbed = static_cast<std::size_t>(number(ex, "bed_particles", exf));
  const double R = 0.5 * s.intruder_d();
  const double m_i = s.intruder_material.rho * 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const double gravity = 9.81;

  // kinematics, with quicksand's stop rules applied afterwards (LAMMPS ran to run.max_time)
  std::vector<KinematicsSample> samples;
  bool moved = false, arrested = false, bottom = false;
  double below_since = -1;
  {
    const fs::path kp = dir / "intruder.txt";
    std::ifstream in(kp);
    if (!in) bad(kp.string(), "cannot open (the deck's fix print writes it)");
    std::string line;
    long ln = 0;
    while (std::getline(in, line)) {
      ++ln;
      if (line.empty() || line[0] == '#') continue;
      std::stringstream ss(line);
      double step, t, y, vy, fy, nc;
      if (!(ss >> step >> t >> y >> vy >> fy >> nc)) bad(kp.string() + ":" + std::to_string(ln), "expected 6 numbers");
      KinematicsSample k;
      k.step = static_cast<std::int64_t>(step);
      k.time = t, k.depth = y0 - y, k.velocity = -vy, k.acceleration = -fy / m_i, k.force = fy + m_i * gravity;
      k.contacts = static_cast<std::int32_t>(nc);
      if (!samples.empty() && k.time <= samples.back().time) continue;  // a restart repeats its first line
      samples.push_back(k);
      if (std::abs(k.velocity) >= s.arrest_speed) {
        moved = true, below_since = -1;
      } else if (moved) {
        if (below_since < 0) below_since = k.time;
        if (k.time - below_since >= s.arrest_time) arrested = true;
      }
      if (y - R < s.bed_diameter * (1 + s.bed_spread)) bottom = true;
      if (arrested || (bottom && s.stop_at_bottom)) break;
    }
  }
  if (samples.size() < 2) bad((dir / "intruder.txt").string(), "fewer than 2 kinematics samples");
  const double t_end = samples.back().time;

  const auto frames = read_dump(o.dump);
  if (frames.empty()) bad(o.dump, "no frames");
  std::map<std::int64_t, const DumpBlock*> contact_at;
  std::vector<DumpBlock> cblocks;
  if (!o.contacts.empty()) {
    cblocks = read_dump(o.contacts);
    for (const auto& b : cblocks) contact_at[b.step] = &b;
  }
  const DumpBlock& f0 = frames.front();
  const std::size_t c_id = column(f0, "id", o.dump), c_type = column(f0, "type", o.dump),
                    c_r = column(f0, "radius", o.dump), c_x = column(f0, "x", o.dump), c_y = column(f0, "y", o.dump),
                    c_vx = column(f0, "vx", o.dump), c_vy = column(f0, "vy", o.dump),
                    c_w = column(f0, "omegaz", o.dump);
  double top = 0;
  for (const auto& b : frames)
    for (const auto& r : b.rows) top = std::max(top, r[c_y] + r[c_r]);

  RunMeta m;
  m.parameters = scene_parameters(s);
  m.scene_text = scene_toml(s);
  m.code_version = "LAMMPS run imported by " + version_text();
  m.seed = s.seed;
  m.box_width = s.bed_width;
  m.box_height = top;
  m.material_names = {"bed", "intruder", "wall"};
  m.intruder_id = static_cast<std::uint32_t>(nbed);
  m.n_particles = nbed + 1;
  m.write_contacts = !o.contacts.empty();
  m.z_surface = y0 - R;
  m.dt = dt;
  if (!fs::path(o.out).parent_path().empty()) fs::create_directories(fs::path(o.out).parent_path());
  if (fs::exists(o.out)) fs::remove(o.out);
  H5mdWriter w = H5mdWriter::create(o.out, m);
  for (const auto& k : samples) w.write_sample(k);
  std::size_t nframes = 0, ncontacts = 0;
  for (const auto& b : frames) {
    const double t = b.time >= 0 ? b.time : b.step * dt;
    if (t > t_end + 0.5 * dt) break;
    if (b.rows.size() != nbed + 1)
      bad(o.dump, "step " + std::to_string(b.step) + " holds " + std::to_string(b.rows.size()) +
                      " atoms; the deck has " + std::to_string(nbed + 1));
    Frame f;
    f.step = b.step, f.time = t;
    std::vector<const std::vector<double>*> by_id(nbed + 1, nullptr);
    for (const auto& r : b.rows) {
      const long id = std::lround(r[c_id]);
      if (id < 1 || id > static_cast<long>(nbed + 1) || by_id[static_cast<std::size_t>(id - 1)])
        bad(o.dump, "step " + std::to_string(b.step) + ": atom id " + std::to_string(id) + " out of range or twice");
      by_id[static_cast<std::size_t>(id - 1)] = &r;
    }
    for (std::size_t i = 0; i <= nbed; ++i) {
      const auto& r = *by_id[i];
      f.id.push_back(static_cast<std::uint32_t>(i));
      f.material.push_back(static_cast<std::uint8_t>(std::lround(r[c_type]) - 1));
      f.radius.push_back(r[c_r]), f.x.push_back(r[c_x]), f.y.push_back(r[c_y]);
      f.vx.push_back(r[c_vx]), f.vy.push_back(r[c_vy]), f.w.push_back(r[c_w]);
    }
    if (const auto it = contact_at.find(b.step); it != contact_at.end()) {
      const DumpBlock& cb = *it->second;
      for (const auto& r : cb.rows) {
        if (r.size() < 4) bad(o.contacts, "step " + std::to_string(b.step) + ": a contact row of fewer than 4 values");
        const long i = std::lround(r[0]) - 1, j = std::lround(r[1]) - 1;
        if (i < 0 || j < 0 || i > static_cast<long>(nbed) || j > static_cast<long>(nbed))
          bad(o.contacts, "step " + std::to_string(b.step) + ": contact of atoms out of range");
        const double delta = f.radius[static_cast<std::size_t>(i)] + f.radius[static_cast<std::size_t>(j)] - r[2];
        if (delta <= 0) continue;  // a neighbour pair, not a contact
        f.contacts.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), false, r[3], 0.0, delta});
      }
    }
    // the intruder sample nearest to the frame
    const auto it = std::lower_bound(samples.begin(), samples.end(), t,
                                     [](const KinematicsSample& k, double v) { return k.time < v; });
    f.intruder = it == samples.end() ? samples.back() : *it;
    ncontacts += f.contacts.size();
    w.write_frame(f);
    ++nframes;
  }
  w.close();
  RegimeCriteria rc = s.regime;
  rc.bottom_exclusion = s.bed_diameter;
  const RegimeResult r = classify(samples, m.z_surface, arrested, bottom, rc);
  auto g = [](double v) { return format_number(v, 4); };
  H5mdWriter::write_result(
      o.out, std::vector<std::pair<std::string, std::string>>{{"regime", regime_name(r.regime)},
                                                              {"reason", r.reason},
                                                              {"z_max", g(r.z_max)},
                                                              {"v_peak", g(r.v_peak)},
                                                              {"v_terminal", g(r.v_terminal)},
                                                              {"arrested", arrested ? "true" : "false"},
                                                              {"reached_bottom", bottom ? "true" : "false"},
                                                              {"interrupted", "false"},
                                                              {"steps", std::to_string(samples.back().step)},
                                                              {"time", g(t_end)},
                                                              {"bed_depth", g(m.z_surface)},
                                                              {"dt", g(dt)},
                                                              {"engine", "LAMMPS"}});
  std::printf("wrote %s: %zu frames (%zu contacts), %zu kinematics samples to t = %s s; regime %s, Z_max = %s mm\n",
              o.out.c_str(), nframes, ncontacts, samples.size(), g(t_end).c_str(), regime_name(r.regime),
              g(1e3 * r.z_max).c_str());
  return 0;
}

}  // namespace qs
