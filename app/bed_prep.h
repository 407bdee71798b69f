#pragma once
// Bed preparation: generation, sedimentation, and the cache of settled beds.
//
// Design note: a bed is identified by everything that shapes its packing (count, sizes, box,
// seed, materials' stiffness, restitution and friction, contact law, step rule and the settling
// recipe) but not by the bed density rho_p. Every bed is sedimented once at settle.density and
// saved under settle.cache/<key>.bed; a run at another density loads it, sets the new density
// and re-equilibrates it under the new weight (damped, until the same speed criterion), saved
// as <key>-rho<rho>-t<reequilibrate_time>.bed, so every run at a given density starts from bitwise the same bed and
// the packing is the same for every density, as in the paper.
//
// A bed from a LAMMPS / LIGGGHTS data file (bed.file, app/lammps_data.h) takes the place of the
// sedimented one: the file is checked (read_lammps_bed) and sets the scene's bed.count, diameter,
// spread and width (apply_bed_file, before the scene is validated); the bed is then re-equilibrated
// under quicksand's contact law at the run's density, whatever the file's density (the file comes
// from another code's law), and cached as <key>-rho<rho>-t<time>.bed with the file's content in
// the key.

#include <functional>
#include <string>
#include <vector>

#include "app/scene.h"
#include "sim/bed.h"
#include "sim/world.h"

namespace qs {

struct PreparedBed {
  std::vector<ParticleSpec<2>> particles;  // ids 0..N-1 in this order, at rest
  std::vector<World<2, double>::PairHistory> pairs;
  std::vector<World<2, double>::WallHistory> walls;
  double density = 0;   // kg/m^3 this state is in equilibrium at
  SettleReport report;  // of the sedimentation (or re-equilibration) that made it
  std::string key;      // cache key (hex), density excluded
  std::string path;     // the cache file
  bool from_cache = false;
  double surface_shift = 0;  // m, release-height change of the re-equilibration (0 if none)
};

using Log = std::function<void(const std::string&)>;

/// The simulator's input for a scene: materials [bed, intruder, wall], box walls, options.
WorldSpec<2> scene_world_spec(const Scene& s, std::vector<ParticleSpec<2>> particles, double bed_density,
                              double background_damping);

std::string bed_key(const Scene& s);

/// For a scene with bed.file (called by the key's setter): reads and checks the file (every
/// refusal names the file and line) and sets bed.count, bed.diameter (the mean), bed.spread (the
/// largest deviation) and bed.width from it. Those keys are not marked as given, so the resolved
/// scene.toml re-reads the same; validate_scene refuses them (and bed.seed) given with bed.file.
/// No-op without bed.file.
void apply_bed_file(Scene& s);
/// Loads the scene's bed at its density from the cache, or makes (and caches) it. The cache is
/// locked per bed (settle.cache/<key>.lock): a second process preparing the same bed waits for
/// the first and then loads its result. Damaged cache files are named and prepared again. A
/// SIGINT / SIGTERM saves the settling in progress (<bed file>.settling) and throws Interrupted;
/// the next call with the same scene continues it, ending in bitwise the same bed.
/// `stop_after_steps` (tests): each settling is interrupted, as by a signal, at that step.
/// The lattice a scene's bed is generated on (bed.count, diameter, spread, width, seed,
/// settle.lattice_gap; material 0).
BedGenSpec bed_gen_spec(const Scene& s);
PreparedBed prepare_bed(const Scene& s, const Log& log, std::int64_t stop_after_steps = -1);

/// Which of the scene's cache files exist (not whether they are valid): the bed sedimented at
/// settle.density, and the bed at the scene's density (the same file when the densities agree).
struct BedCacheState {
  bool base = false, at_density = false;
  bool reequilibrate = false;  // a re-equilibration is ahead (not cached at the scene's density)
};
BedCacheState bed_cache_state(const Scene& s);

}  // namespace qs
