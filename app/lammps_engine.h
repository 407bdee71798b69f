#pragma once
// LAMMPS as the engine for beds too big for quicksand: `export-scene` writes a LAMMPS input deck
// and data file of a scene (its settled bed and the intruder at its release point), and
// `import-lammps` reads the LAMMPS text dumps back into quicksand's H5MD layout, so that render,
// plot, fit, info and imgdiff work on a LAMMPS run as on a quicksand one.
//
// Design note: the deck reproduces quicksand's contact law term by term (docs/lammps-engine.md):
//   normal   Hertz: pair granular hertz/material, F = 4/3 E* sqrt(R*) delta^3/2, E* mixed by
//            LAMMPS with the same series rule (Johnson eq. 4.22) as sim/material.h;
//   damping  quicksand: eta_n = alpha sqrt(m* S_n), S_n = 2 E* a, alpha calibrated to e
//            (sim/restitution.h); LAMMPS tsuji: eta_n = alpha_T sqrt(m* k_n), k_n = 4/3 E* a,
//            alpha_T = Tsuji's polynomial of the e given. So the deck gives each type the e_T
//            with alpha_T(e_T) = sqrt(3/2) alpha(e): the same eta_n at every overlap. The
//            bed-intruder pair is written out explicitly (its E, nu chosen to give quicksand's E*
//            and G*, its e from the mixed restitution): LAMMPS 2022's own mixing of it ran
//            nondeterministically here;
//   tangential Mindlin k_t = 8 G* a (mindlin NULL; the same G* rule), eta_t = tdr eta_n, Coulomb
//            cap mu F_n with mu mixed geometrically; limit_damping clamps F_n >= 0 as quicksand
//            does. LAMMPS resets the spring on slip to -(F_t + eta_t v_t)/k_t, quicksand
//            to -F_t/k_t (its slip rule): the one modelled difference;
//   walls    fix wall/gran with the bed's wall material, R* = R_i, m* = m_i as in quicksand; every
//            particle type meets the walls with the wall-bed E* (the intruder-wall E* differs);
//   the rest the same time step, gravity, 2D (enforce2d) with sphere masses and inertia, skin,
//            neighbor multi (Debian's LAMMPS 2022 drops intruder-bed contacts with 'bin'); the
//            tangential history of the cached bed is not carried over (LAMMPS starts with none).
// Rolling resistance and the linear law have no exact LAMMPS counterpart here and are refused.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "app/lammps_dump.h"
#include "app/scene.h"
#include "sim/frame.h"

namespace qs {

/// Tsuji et al. (1992)'s damping coefficient of restitution e as LAMMPS evaluates it:
/// alpha = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4 - 18.022 e^5 + 4.8218 e^6.
double tsuji_alpha(double e);
/// The e in [0, 1] with tsuji_alpha(e) = alpha (bisection to the last bit; alpha_T decreases
/// monotonically on [0, 1] from 1.2728 to 0.0005). ParameterError outside that range.
double tsuji_restitution_for(double alpha);

struct ExportSceneOptions {
  std::string scene;              // scene file; "" = the built-in quick scene
  std::vector<std::string> sets;  // key=value
  std::string format = "lammps";
  std::string outdir;  // the folder to write
  bool overwrite = false;
};

/// Prepares (or reuses) the scene's bed and writes OUTDIR/{in.quicksand.lmp, bed.data,
/// scene.toml, export.txt}. Refuses (ParameterError) a 3D scene, rolling resistance, the linear
/// law, or an existing OUTDIR without overwrite. Prints how to run and import.
int cmd_export_scene(const ExportSceneOptions& o);

/// The contact law as LAMMPS deck lines, matched to quicksand's (the table in
/// docs/lammps-engine.md): the three pair_coeff lines and the fix wall/gran law; the e each type
/// is given for Tsuji's damping. ParameterError (naming source) when no (E, nu) reproduces the
/// mixed moduli.
struct DeckLaw {
  std::string pairs;  // "pair_coeff 1 1 ...\npair_coeff 2 2 ...\npair_coeff 1 2 ...\n"
  std::string wall;   // the law after "fix ID all wall/gran granular"
  double e_bed = 0, e_int = 0, e_wall = 0;
};
DeckLaw deck_law(const Scene& s, const std::string& source);
/// Round-trip text of a number for a deck (%.17g).
std::string deck_number(double v);

/// export-scene of a 3D scene (bed.dimension = 3, app/lammps_deck3d.cpp): quicksand generates
/// the loose 3D lattice (bed.data); the deck sediments it in LAMMPS, places the intruder and runs.
int export_scene_3d(const Scene& s, const std::string& source, const std::filesystem::path& dir, const DeckLaw& law);

struct ImportLammpsOptions {
  std::string dump;      // particles.dump of an exported deck's run
  std::string contacts;  // contacts.dump ("" = none)
  std::string out;       // run.h5 to write
  bool overwrite = false;
};

/// What export-scene wrote into export.txt that the import needs.
struct LammpsExportFacts {
  double dt = 0, release_y = 0;   // s, m
  std::size_t bed_particles = 0;  // the intruder is atom bed_particles + 1
};

/// A LAMMPS run converted to quicksand's frames and samples (no files written).
struct LammpsRun {
  std::vector<KinematicsSample> samples;  // up to the stop rules' end
  std::vector<Frame> frames;              // up to the last sample
  bool arrested = false, bottom = false;
  double t_end = 0;  // s, the last sample
  double top = 0;    // m, the highest particle top of any frame
};

/// The conversion of import-lammps, on the kinematics text (the deck's intruder.txt) and the
/// parsed dumps; every id, type, count and number checked (ParameterError naming the file).
LammpsRun convert_lammps_run(const Scene& s, const LammpsExportFacts& ex, const std::string& kin_text,
                             const std::string& kin_name, const std::vector<DumpBlock>& frames,
                             const std::string& dump_name, const std::vector<DumpBlock>& contacts,
                             const std::string& contacts_name);

/// Reads the dumps and the kinematics (intruder.txt), with scene.toml and export.txt from the
/// dump's folder, applies quicksand's stop rules (arrest, floor) and regime classifier to the
/// kinematics, and writes OUT in quicksand's H5MD layout. ParameterError naming the file and line
/// for malformed or inconsistent input.
int cmd_import_lammps(const ImportLammpsOptions& o);

}  // namespace qs
