// export-scene of a 3D scene (bed.dimension = 3): a deck LAMMPS prepares and runs by itself.
//
// quicksand steps quasi-2D beds only, so here it cannot hand over a settled bed. It writes the
// loose lattice its own sedimentation would start from, in 3D (sim/bed.h generate_bed_3d: the
// same seed, sizes and gap, a box bed.width x bed.depth), and the deck does the rest in LAMMPS:
// a damped sedimentation to settle.speed, the intruder placed touching the surface at the
// centre of the box, the release at rest, dumps of particles (with z, vz) and contacts, and the
// intruder's kinematics. import-lammps reads them back as a projection on the x-y plane.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "app/bed_prep.h"
#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/experiment.h"
#include "app/faults.h"
#include "app/lammps_engine.h"
#include "app/scene.h"
#include "sim/bed.h"
#include "sim/core.h"
#include "sim/material.h"

namespace qs {

namespace fs = std::filesystem;

int export_scene_3d(const Scene& s, const std::string& source, const fs::path& dir, const DeckLaw& law) {
  const BedGenSpec g = bed_gen_spec(s);
  const std::vector<ParticleSpec<3>> bed = generate_bed_3d(g, s.bed_depth);
  const std::size_t nbed = bed.size();
  const double rho_b = s.bed_density(), R = 0.5 * s.intruder_d(), W = s.bed_width, D = s.bed_depth;
  if (!(s.intruder_d() < D - s.bed_d_max()))
    throw ParameterError(source + ": the intruder (" + format_number(s.intruder_d()) +
                         " m) does not fit the box depth bed.depth = " + format_number(D) +
                         " m minus one particle; allowed: a deeper box");

  // The run's time step by quicksand's own rule (materials and sizes, not positions): a World of
  // the 2D lattice with these radii, as `quicksand run` would build it.
  double dt = 0;
  {
    PreparedBed flat;
    const double pitch = s.bed_d_max() * (1 + s.settle_lattice_gap);
    const auto per_row = static_cast<std::size_t>(std::max(1.0, std::floor(W / pitch)));
    for (std::size_t k = 0; k < nbed; ++k) {  // the lattice's centres, apart whatever the radii
      ParticleSpec<2> p;
      p.x = {(static_cast<double>(k % per_row) + 0.5) * pitch, (static_cast<double>(k / per_row) + 0.5) * pitch};
      p.radius = bed[k].radius;
      flat.particles.push_back(p);
    }
    flat.density = rho_b;
    dt = Experiment(s, flat).world().dt();
  }
  double top = 0, mass_sum = 0;
  for (const auto& p : bed) {
    top = std::max(top, p.x[1] + p.radius);
    mass_sum += sphere_mass(p.radius, rho_b);
  }
  const double m_mean = mass_sum / static_cast<double>(nbed);
  const double g0 = 9.81;
  // sedimentation: at least the free fall of the lattice's top onto the floor plus one damping
  // time (a lattice at rest is not settled), then until the max speed is below settle.speed,
  // checked every settle.check_interval, for at most settle.max_time in all
  const double t_min = std::min(s.settle_max_time, std::sqrt(2 * top / g0) + 1 / std::max(s.settle_damping, 1e-9));
  const auto steps_of = [dt](double t) { return std::max<std::int64_t>(1, std::llround(t / dt)); };
  const std::int64_t n_min = steps_of(t_min), n_max = std::max<std::int64_t>(0, steps_of(s.settle_max_time) - n_min);
  const std::int64_t n_check = steps_of(s.settle_check_interval), nsteps = steps_of(s.run_max_time);
  const std::int64_t every_k = steps_of(s.output_kinematics_interval), every_f = steps_of(s.output_frame_interval);
  const std::string N = deck_number(static_cast<double>(nbed + 1));

  fs::create_directories(dir);
  {
    std::ofstream d(dir / "bed.data");
    d << "LAMMPS data file: quicksand export-scene of '" << s.name << "' (3D), the loose lattice to sediment (" << nbed
      << " particles, seed " << s.bed_seed << ")\n\n"
      << nbed << " atoms\n2 atom types\n\n0 " << deck_number(W) << " xlo xhi\n0 " << deck_number(2 * top)
      << " ylo yhi\n0 " << deck_number(D) << " zlo zhi\n\nAtoms # sphere\n\n";
    for (std::size_t k = 0; k < nbed; ++k) {
      const auto& p = bed[k];
      d << k + 1 << " 1 " << deck_number(2 * p.radius) << " " << deck_number(rho_b) << " " << deck_number(p.x[0]) << " "
        << deck_number(p.x[1]) << " " << deck_number(p.x[2]) << "\n";
    }
    if (!d) throw IoError("cannot write " + (dir / "bed.data").string());
  }
  {
    std::ofstream l(dir / "in.quicksand.lmp");
    l << "# LAMMPS input written by `quicksand export-scene` from " << source << " (scene '" << s.name
      << "'), a 3D bed " << deck_number(W) << " x " << deck_number(D) << " m.\n"
      << "# Run: lmp -in in.quicksand.lmp   or   mpirun -np N lmp -in in.quicksand.lmp\n"
      << "# Then: quicksand import-lammps particles.dump contacts.dump -o run.h5 (a projection on x-y)\n"
      << "# Contact law as quicksand's (docs/lammps-engine.md): Hertz + Mindlin, viscous damping matched to\n"
      << "# quicksand's calibrated alpha through Tsuji's e (bed " << deck_number(law.e_bed) << ", intruder "
      << deck_number(law.e_int) << ", wall " << deck_number(law.e_wall) << ").\n"
      << "units si\ndimension 3\natom_style sphere\natom_modify map array\nboundary f fm f\ncomm_modify vel yes\n"
      << "processors * 1 *\n"
      << "read_data bed.data\n"
      << "pair_style granular\n"
      << law.pairs << "neighbor " << deck_number(s.contact_skin) << " multi\nneigh_modify delay 0 every 1 check yes\n"
      << "timestep " << deck_number(dt) << "\n"
      << "fix integ all nve/sphere\nfix grav all gravity 9.81 vector 0 -1 0\n"
      << "fix walls all wall/gran granular " << law.wall << " xplane 0.0 " << deck_number(W) << "\n"
      << "fix sides all wall/gran granular " << law.wall << " zplane 0.0 " << deck_number(D) << "\n"
      << "fix floor all wall/gran granular " << law.wall << " yplane 0.0 NULL\n"
      << "# ---- sedimentation: background damping c m v (settle.damping = " << deck_number(s.settle_damping)
      << " 1/s, with the mean particle mass), until the max speed is below settle.speed\n"
      << "fix visc all viscous " << deck_number(s.settle_damping * m_mean) << "\n"
      << "variable speed atom sqrt(vx*vx+vy*vy+vz*vz)\ncompute vmax all reduce max v_speed\n"
      << "variable vmax equal c_vmax\n"
      << "thermo_style custom step time atoms ke c_vmax\nthermo " << n_check << "\n"
      << "run " << n_min << "\n"
      << "fix settled all halt " << n_check << " v_vmax < " << deck_number(s.settle_speed) << " error continue\n"
      << "run " << n_max << "\n"
      << "unfix settled\nunfix visc\n"
      << "print \"sedimented: max speed $(c_vmax) m/s after $(time) s\"\n"
      << "velocity all set 0.0 0.0 0.0 units box\n"
      << "write_data settled.data\n"
      << "# ---- the intruder, touching the surface at the centre of the box, released at rest\n"
      << "variable xc equal " << deck_number(s.release_x()) << "\nvariable zc equal " << deck_number(0.5 * D) << "\n"
      << "variable Ri equal " << deck_number(R) << "\n"
      << "compute rad all property/atom radius\n"
      << "variable yt atom ((x-v_xc)^2+(z-v_zc)^2<(v_Ri+c_rad)^2)*(y+sqrt(abs((v_Ri+c_rad)^2-(x-v_xc)^2-(z-v_zc)^"
         "2)))\n"
      << "compute ytop all reduce max v_yt\n"
      << "thermo_style custom step c_ytop\n"  // run 0 makes c_ytop current for the immediate variable
      << "run 0\n"
      << "variable y0 equal $(c_ytop:%.17g)\n"
      << "create_atoms 2 single ${xc} ${y0} ${zc} units box\n"
      << "set atom " << N << " diameter " << deck_number(2 * R) << "\n"
      << "set atom " << N << " density " << deck_number(s.intruder_material.rho) << "\n"
      << "velocity all set 0.0 0.0 0.0 units box\n"
      << "print \"release_y = ${y0}\" file release.txt screen no\n"
      << "reset_timestep 0\n"
      << "compute cn all contact/atom\n"
      << "variable yi equal y[" << N << "]\nvariable vyi equal vy[" << N << "]\nvariable fyi equal fy[" << N << "]\n"
      << "# the intruder: step, time since the release, y, vy, total force fy (gravity included), contacts\n"
      << "fix kin all print " << every_k
      << " \"$(step) $(step*dt:%.17g) $(v_yi:%.17g) $(v_vyi:%.17g) $(v_fyi:%.17g) $(c_cn[" << N
      << "]:%.0f)\" file intruder.txt screen no\n"
      << "dump parts all custom " << every_f << " particles.dump id type radius x y vx vy omegaz z vz\n"
      << "dump_modify parts sort id format float %.17g\n"
      << "compute pl all pair/local dist force\ncompute pi all property/local patom1 patom2\n"
      << "dump cont all local " << every_f << " contacts.dump c_pi[1] c_pi[2] c_pl[1] c_pl[2]\n"
      << "dump_modify cont format float %.17g\n"
      << "thermo_style custom step time atoms ke v_yi v_vyi\n"
      << "thermo " << std::max<std::int64_t>(1, nsteps / 20) << "\n"
      << "run " << nsteps << "\n";
    if (!l) throw IoError("cannot write " + (dir / "in.quicksand.lmp").string());
  }
  std::ofstream(dir / "scene.toml") << scene_toml(s);
  std::ofstream(dir / "export.txt") << "dt = " << deck_number(dt) << "\ndimension = 3\nintruder_id = " << nbed
                                    << "\nbed_particles = " << nbed << "\nsteps = " << nsteps
                                    << "\nrelease_y_file = release.txt\n";
  std::printf(
      "wrote %s: in.quicksand.lmp (3D, %s x %s m; dt = %s s; sedimentation %lld steps at least, %lld more at most; "
      "then %lld steps), bed.data (%zu particles on a loose lattice), scene.toml, export.txt\n  run:    cd %s && "
      "mpirun -np N lmp -in in.quicksand.lmp\n  import: quicksand import-lammps %s -o %s\n",
      dir.string().c_str(), deck_number(W).c_str(), deck_number(D).c_str(), deck_number(dt).c_str(),
      static_cast<long long>(n_min), static_cast<long long>(n_max), static_cast<long long>(nsteps), nbed,
      dir.string().c_str(), ((dir / "particles.dump").string() + " " + (dir / "contacts.dump").string()).c_str(),
      (dir / "run.h5").string().c_str());
  return 0;
}

}  // namespace qs
