// export-scene (a LAMMPS deck of a scene) and import-lammps (its dumps back to H5MD); see
// lammps_engine.h for how the deck matches quicksand's contact law.
#include "app/lammps_engine.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "app/bed_prep.h"
#include "app/commands.h"
#include "app/experiment.h"
#include "app/h5md.h"
#include "app/lammps_dump.h"
#include "app/scene.h"
#include "sim/core.h"
#include "sim/material.h"
#include "sim/numerics/roots.h"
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

}  // namespace

double tsuji_alpha(double e) {
  return 1.2728 - 4.2783 * e + 11.087 * std::pow(e, 2) - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
         18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

double tsuji_restitution_for(double alpha) {
  if (!(alpha <= tsuji_alpha(0.0) && alpha >= tsuji_alpha(1.0)))
    throw ParameterError("damping coefficient " + format_number(alpha) + " is outside Tsuji's range [" +
                         format_number(tsuji_alpha(1.0)) + ", " + format_number(tsuji_alpha(0.0)) + "]");
  // tsuji_alpha decreases on [0, 1]: bisection to the last bit (sim's one root finder)
  return numerics::bisect([&](double e) { return tsuji_alpha(e) > alpha; }, 0.0, 1.0, {.max_iterations = 200});
}

DeckLaw deck_law(const Scene& s, const std::string& source) {
  // damping: each type's e for LAMMPS, with alpha_T(e_T) = sqrt(3/2) alpha(e) (see the header)
  const Material& mb = s.bed_material;
  const Material& mi = s.intruder_material;
  const Material& mw = s.wall_material;
  auto e_lammps = [](double e) {
    return tsuji_restitution_for(std::sqrt(1.5) * alpha_for_restitution(NormalLaw::hertz, e));
  };
  DeckLaw out;
  out.e_bed = e_lammps(mb.restitution), out.e_int = e_lammps(mi.restitution);
  out.e_wall = e_lammps(std::sqrt(mb.restitution * mw.restitution));
  const double mu_wall = std::sqrt(mb.friction * mw.friction);
  const std::string tdr = num(s.contact_tangential_damping_ratio);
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
  out.pairs = "pair_coeff 1 1 " + law(mb.E, mb.nu, out.e_bed, mb.friction) + "\npair_coeff 2 2 " +
              law(mi.E, mi.nu, out.e_int, mi.friction) + "\npair_coeff 1 2 " + law(E12, nu12, e12, mu12) + "\n";
  out.wall = law(Ew, nuw, out.e_wall, mu_wall);
  return out;
}

std::string deck_number(double v) { return num(v); }

int cmd_export_scene(const ExportSceneOptions& o) {
  if (o.format != "lammps") throw ParameterError("export-scene --format " + o.format + ": allowed: lammps");
  if (o.outdir.empty()) throw ParameterError("export-scene: give the folder to write with -o DIR");
  RunOptions ro;
  ro.scene = o.scene;
  ro.sets = o.sets;
  std::string source, text;
  const Scene s = resolve_scene(ro, source, text, false);
  if (s.contact_law != "hertz")
    throw ParameterError(source + ": contact.law = " + s.contact_law +
                         " has no exact LAMMPS counterpart in export-scene (its damping form differs); use hertz");
  if (s.contact_rolling)
    throw ParameterError(source +
                         ": contact.rolling = true: quicksand's rolling spring k_r = k_t varies with the "
                         "contact radius, LAMMPS' rolling sds has a constant k_r; not exported");
  const fs::path dir = o.outdir;
  if (fs::exists(dir) && !fs::is_empty(dir) && !o.overwrite)
    throw ParameterError("output folder " + dir.string() + " exists; refusing to overwrite it (--overwrite)");

  if (s.bed_dimension == 3) return export_scene_3d(s, source, dir, deck_law(s, source));

  const PreparedBed bed = prepare_bed(s, [](const std::string& m) {
    std::printf("%s\n", m.c_str());
    std::fflush(stdout);
  });
  const Experiment exp(s, bed);  // the release and the time step exactly as `quicksand run` has them
  const double dt = exp.world().dt(), y0 = exp.release_y(), R = 0.5 * s.intruder_d(), W = s.bed_width;
  const std::size_t nbed = bed.particles.size();
  const Material& mb = s.bed_material;
  const Material& mi = s.intruder_material;

  const double rho_b = s.bed_density();
  const std::int64_t nsteps = std::llround(s.run_max_time / dt);
  const std::int64_t every_k = std::max<std::int64_t>(1, std::llround(s.output_kinematics_interval / dt));
  const std::int64_t every_f = std::max<std::int64_t>(1, std::llround(s.output_frame_interval / dt));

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
    d << nbed + 1 << " 2 " << num(2 * R) << " " << num(mi.rho) << " " << num(s.release_x()) << " " << num(y0) << " 0\n";
    if (!d) throw std::runtime_error("cannot write " + (dir / "bed.data").string());
  }
  const DeckLaw law = deck_law(s, source);
  {
    std::ofstream l(dir / "in.quicksand.lmp");
    l << "# LAMMPS input written by `quicksand export-scene` from " << source << " (scene '" << s.name << "').\n"
      << "# Run: lmp -in in.quicksand.lmp   or   mpirun -np N lmp -in in.quicksand.lmp\n"
      << "# Then: quicksand import-lammps particles.dump contacts.dump -o run.h5\n"
      << "# Contact law as quicksand's (docs/lammps-engine.md): Hertz + Mindlin, viscous damping matched to\n"
      << "# quicksand's calibrated alpha through Tsuji's e (bed e " << num(mb.restitution) << " -> " << num(law.e_bed)
      << ", intruder " << num(mi.restitution) << " -> " << num(law.e_int) << ", wall " << num(law.e_wall) << ").\n"
      << "units si\ndimension 2\natom_style sphere\natom_modify map array\nboundary f fm p\ncomm_modify vel yes\n"
      << "processors * 1 1\n"
      << "read_data bed.data\n"
      << "pair_style granular\n"
      << law.pairs << "neighbor " << num(s.contact_skin) << " multi\nneigh_modify delay 0 every 1 check yes\n"
      << "timestep " << num(dt) << "\n"
      << "fix integ all nve/sphere\nfix grav all gravity 9.81 vector 0 -1 0\n"
      << "fix walls all wall/gran granular " << law.wall << " xplane 0.0 " << num(W) << "\n"
      << "fix floor all wall/gran granular " << law.wall << " yplane 0.0 NULL\n"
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

LammpsRun convert_lammps_run(const Scene& s, const LammpsExportFacts& ex, const std::string& kin_text,
                             const std::string& kin_name, const std::vector<DumpBlock>& frames,
                             const std::string& dump_name, const std::vector<DumpBlock>& cblocks,
                             const std::string& contacts_name) {
  const double R = 0.5 * s.intruder_d();
  const double m_i = sphere_mass(R, s.intruder_material.rho);
  const double gravity = 9.81;
  const std::size_t nbed = ex.bed_particles;
  LammpsRun run;

  // kinematics, with quicksand's stop rules applied afterwards (LAMMPS ran to run.max_time)
  bool moved = false;
  {
    std::istringstream in(kin_text);
    std::string line;
    long ln = 0;
    while (std::getline(in, line)) {
      ++ln;
      if (line.empty() || line[0] == '#') continue;
      std::stringstream ss(line);
      double step, t, y, vy, fy, nc;
      const std::string where = kin_name + ":" + std::to_string(ln);
      if (!(ss >> step >> t >> y >> vy >> fy >> nc)) bad(where, "expected 6 numbers");
      if (!std::isfinite(t) || !std::isfinite(y) || !std::isfinite(vy) || !std::isfinite(fy))
        bad(where, "a number that is not finite");
      if (!(step >= 0 && step <= 9e15 && step == std::floor(step)) || !(nc >= 0 && nc <= 1e6 && nc == std::floor(nc)))
        bad(where, "the step and the contact count must be whole numbers >= 0");
      KinematicsSample k;
      k.step = static_cast<std::int64_t>(step);
      k.time = t, k.depth = ex.release_y - y, k.velocity = -vy, k.acceleration = -fy / m_i,
      k.force = fy + m_i * gravity;
      k.contacts = static_cast<std::int32_t>(nc);
      if (!run.samples.empty() && k.time <= run.samples.back().time) continue;  // a restart repeats its first line
      run.samples.push_back(k);
      // the run's arrest rule (sim/regime.h, at_rest), once the intruder moved
      if (std::abs(k.velocity) >= s.run_arrest_speed) moved = true;
      if (moved && at_rest(run.samples, s.run_arrest_speed, s.run_arrest_time)) run.arrested = true;
      if (y - R < s.bed_d_max()) run.bottom = true;
      if (run.arrested || (run.bottom && s.run_stop_at_bottom)) break;
    }
  }
  if (run.samples.size() < 2) bad(kin_name, "fewer than 2 kinematics samples");
  run.t_end = run.samples.back().time;

  if (frames.empty()) bad(dump_name, "no frames");
  std::map<std::int64_t, const DumpBlock*> contact_at;
  for (const auto& b : cblocks) contact_at[b.step] = &b;
  const DumpBlock& f0 = frames.front();
  const std::size_t c_id = dump_column(f0, "id", dump_name), c_type = dump_column(f0, "type", dump_name),
                    c_r = dump_column(f0, "radius", dump_name), c_x = dump_column(f0, "x", dump_name),
                    c_y = dump_column(f0, "y", dump_name), c_vx = dump_column(f0, "vx", dump_name),
                    c_vy = dump_column(f0, "vy", dump_name), c_w = dump_column(f0, "omegaz", dump_name);
  for (const auto& b : frames) {
    if (b.columns != f0.columns) bad(dump_name, "step " + std::to_string(b.step) + " has other columns than the first");
    for (const auto& r : b.rows) run.top = std::max(run.top, r[c_y] + r[c_r]);
  }
  const double dt = ex.dt;
  for (const auto& b : frames) {
    const double t = b.time >= 0 ? b.time : static_cast<double>(b.step) * dt;
    if (t > run.t_end + 0.5 * dt) break;
    if (b.rows.size() != nbed + 1)
      bad(dump_name, "step " + std::to_string(b.step) + " holds " + std::to_string(b.rows.size()) +
                         " atoms; the deck has " + std::to_string(nbed + 1));
    Frame f;
    f.step = b.step, f.time = t;
    std::vector<const std::vector<double>*> by_id(nbed + 1, nullptr);
    for (const auto& r : b.rows) {
      const double id = r[c_id], type = r[c_type];
      if (!(id >= 1 && id <= static_cast<double>(nbed + 1) && id == std::floor(id)) ||
          by_id[static_cast<std::size_t>(id - 1)])
        bad(dump_name, "step " + std::to_string(b.step) + ": atom id " + format_number(id) + " out of range or twice");
      if (type != (id == static_cast<double>(nbed + 1) ? 2.0 : 1.0))
        bad(dump_name, "step " + std::to_string(b.step) + ": atom " + format_number(id) + " has type " +
                           format_number(type) + " (the deck's bed is type 1, the intruder type 2)");
      if (!(r[c_r] > 0)) bad(dump_name, "step " + std::to_string(b.step) + ": atom " + format_number(id) + " radius");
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
        if (r.size() < 4)
          bad(contacts_name, "step " + std::to_string(b.step) + ": a contact row of fewer than 4 values");
        const double ai = r[0], aj = r[1];
        if (!(ai >= 1 && aj >= 1 && ai <= static_cast<double>(nbed + 1) && aj <= static_cast<double>(nbed + 1) &&
              ai == std::floor(ai) && aj == std::floor(aj) && ai != aj))
          bad(contacts_name, "step " + std::to_string(b.step) + ": a contact of atoms " + format_number(ai) + " and " +
                                 format_number(aj) + ": out of range, not whole or the same atom");
        const auto i = static_cast<std::size_t>(ai) - 1, j = static_cast<std::size_t>(aj) - 1;
        const double delta = f.radius[i] + f.radius[j] - r[2];
        if (delta <= 0) continue;  // a neighbour pair, not a contact
        f.contacts.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j), false, r[3], 0.0, delta});
      }
    }
    // the intruder sample nearest to the frame
    const auto it = std::lower_bound(run.samples.begin(), run.samples.end(), t,
                                     [](const KinematicsSample& k, double v) { return k.time < v; });
    f.intruder = it == run.samples.end() ? run.samples.back() : *it;
    run.frames.push_back(std::move(f));
  }
  return run;
}

int cmd_import_lammps(const ImportLammpsOptions& o) {
  if (o.out.empty()) throw ParameterError("import-lammps: give the file to write with -o run.h5");
  if (fs::exists(o.out) && !o.overwrite)
    throw ParameterError("output file " + o.out + " exists; refusing to overwrite it (--overwrite)");
  const fs::path dir = fs::path(o.dump).parent_path();
  const Scene s = load_scene((dir / "scene.toml").string());
  const auto exm = read_pairs(dir / "export.txt");
  const std::string exf = (dir / "export.txt").string();
  LammpsExportFacts ex;
  ex.dt = number(exm, "dt", exf);
  const bool three_d = exm.count("dimension") && exm.at("dimension") == "3";
  if (three_d) {  // the 3D deck places the intruder itself and says where (release.txt)
    const fs::path rp = dir / "release.txt";
    if (!fs::exists(rp)) bad(rp.string(), "missing: the 3D deck writes it when LAMMPS releases the intruder");
    ex.release_y = number(read_pairs(rp), "release_y", rp.string());
  } else {
    ex.release_y = number(exm, "release_y", exf);
  }
  const double nb = number(exm, "bed_particles", exf);
  if (!(nb >= 1 && nb <= 1e8 && nb == std::floor(nb))) bad(exf, "bed_particles must be a whole number >= 1");
  ex.bed_particles = static_cast<std::size_t>(nb);
  const fs::path kp = dir / "intruder.txt";
  std::ifstream kin(kp);
  if (!kin) bad(kp.string(), "cannot open (the deck's fix print writes it)");
  const std::string kin_text((std::istreambuf_iterator<char>(kin)), std::istreambuf_iterator<char>());
  const auto frames = read_dump(o.dump);
  const auto cblocks = o.contacts.empty() ? std::vector<DumpBlock>{} : read_dump(o.contacts);
  const LammpsRun run = convert_lammps_run(s, ex, kin_text, kp.string(), frames, o.dump, cblocks, o.contacts);
  const double R = 0.5 * s.intruder_d();

  RunMeta m;
  m.parameters = scene_parameters(s);
  m.scene_text = scene_toml(s);
  m.code_version = "LAMMPS run imported by " + version_text();
  m.seed = s.bed_seed;
  m.box_width = s.bed_width;
  m.box_height = run.top;
  m.material_names = {"bed", "intruder", "wall"};
  m.intruder_id = static_cast<std::uint32_t>(ex.bed_particles);
  m.n_particles = ex.bed_particles + 1;
  m.write_contacts = !o.contacts.empty();
  m.z_surface = ex.release_y - R;
  m.dt = ex.dt;
  if (!fs::path(o.out).parent_path().empty()) fs::create_directories(fs::path(o.out).parent_path());
  if (fs::exists(o.out)) fs::remove(o.out);
  H5mdWriter w = H5mdWriter::create(o.out, m);
  for (const auto& k : run.samples) w.write_sample(k);
  std::size_t ncontacts = 0;
  for (const auto& f : run.frames) {
    ncontacts += f.contacts.size();
    w.write_frame(f);
  }
  w.close();
  RegimeCriteria rc = s.regime;
  rc.bottom_exclusion = floor_zone(s.bed_d_max(), 0.5 * s.intruder_d());  // as the run's classifier
  const RegimeResult r = classify(run.samples, m.z_surface, run.arrested, run.bottom, rc);
  auto g = [](double v) { return format_number(v, 4); };  // for the message; the file gets every digit
  H5mdWriter::write_result(
      o.out, std::vector<std::pair<std::string, std::string>>{{"regime", regime_name(r.regime)},
                                                              {"reason", r.reason},
                                                              {"z_max", num(r.z_max)},
                                                              {"v_peak", num(r.v_peak)},
                                                              {"v_terminal", num(r.v_terminal)},
                                                              {"arrested", run.arrested ? "true" : "false"},
                                                              {"reached_bottom", run.bottom ? "true" : "false"},
                                                              {"interrupted", "false"},
                                                              {"steps", std::to_string(run.samples.back().step)},
                                                              {"time", num(run.t_end)},
                                                              {"bed_depth", num(m.z_surface)},
                                                              {"dt", num(ex.dt)},
                                                              {"engine", "LAMMPS"},
                                                              {"bed_dimension", three_d ? "3" : "2"}});
  std::printf("wrote %s: %zu frames (%zu contacts), %zu kinematics samples to t = %s s; regime %s, Z_max = %s mm\n",
              o.out.c_str(), run.frames.size(), ncontacts, run.samples.size(), g(run.t_end).c_str(),
              regime_name(r.regime), g(1e3 * r.z_max).c_str());
  return 0;
}

}  // namespace qs
