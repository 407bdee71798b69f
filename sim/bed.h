#pragma once
// Bed generation: random, non-overlapping particles in a tall box, ready to sediment.
//
// Design note: particles are dropped onto a jittered lattice whose spacing exceeds the largest
// diameter, so no two overlap whatever the jitter; diameters are uniform in
// [d (1 - spread), d (1 + spread)]. Everything derives from the seed (random.h).

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "sim/world.h"

namespace qs {

struct BedGenSpec {
  int count = 600;           // number of particles
  double diameter = 5e-3;    // mean diameter d_p, m
  double spread = 0.1;       // relative half-width of the uniform size distribution, in [0, 0.5)
  double width = 0.1;        // inner box width, m (walls at x = 0 and x = width)
  double floor = 0.0;        // floor height, m
  double lattice_gap = 0.1;  // extra lattice spacing, fraction of the largest diameter
  double speed = 0.0;        // random initial speed scale, m/s (uniform components in [-s, s])
  std::uint64_t seed = 1;
  int material = 0;
};

/// Throws ParameterError naming the key if out of range: the ranges of sim/ranges.h (count,
/// diameter, spread, lattice_gap, speed; the scene key table shows the same ones), and a width of
/// at least one lattice pitch.
void validate_bed(const BedGenSpec& b);
std::vector<ParticleSpec<2>> generate_bed(const BedGenSpec& b);
/// A 3D bed for another engine to sediment (LAMMPS, through export-scene): the same jittered lattice
/// in x and in z, in the box [0, width] x [floor, inf) x [0, depth], layers stacked in y (vertical).
/// Throws ParameterError when depth holds no lattice column.
std::vector<ParticleSpec<3>> generate_bed_3d(const BedGenSpec& b, double depth);
/// Floor and two side walls of the box [0, width] x [floor, inf).
std::vector<WallSpec<2>> box_walls(double width, double floor, int material);

}  // namespace qs

namespace qs {

struct SettleReport {
  bool settled = false;      // every particle slower than the criterion at the last check (and see SettleControl)
  bool interrupted = false;  // SettleControl::stop ended the call between two checks (velocities kept)
  double max_speed = 0;      // m/s at the last check
  double mean_speed = 0;     // m/s at the last check
  double peak_speed = 0;     // m/s, the highest max_speed of all checks of this call
  double time = 0;           // s simulated since the settling began
  std::int64_t steps = 0;    // steps since the settling began
};

/// How a settling may be stopped and continued, and what "settled" requires beyond the speed.
struct SettleControl {
  const std::atomic<bool>* stop = nullptr;  // polled every step: when set the call returns, interrupted
  std::int64_t stop_at_step = -1;           // for tests: interrupted when the settling reaches this step
  /// The step and time at which this settling began (-1: now). A settling continued from a saved
  /// World state passes its origin, so the checks fall on the same steps as an uninterrupted one.
  std::int64_t start_step = -1;
  double start_time = 0;
  double peak_speed = 0;  // m/s, the peak max speed of the checks before the continuation
  /// Settled only once at least this much time has passed (s; e.g. the free fall across the
  /// lattice gap: a bed still at rest on its lattice is not settled) and the max speed has once
  /// reached the criterion (the kinetic energy peaked, then decayed), when require_motion.
  double min_time = 0;
  bool require_motion = false;
};

/// Steps `w` (whose config carries the background damping) until every particle is slower than
/// `speed`, checked every `check_steps` steps (at least one interval is run), or `max_steps` are done; then sets every
/// velocity to zero (the bed is at rest by the criterion; the contact history is kept).
/// `progress`, if given, is called after every check with the report so far. With `control.stop`
/// set the call returns at once with `interrupted` (velocities not zeroed, the state can be saved).
SettleReport settle(World<2, double>& w, double speed, std::int64_t check_steps, std::int64_t max_steps,
                    const std::function<void(const SettleReport&)>& progress = {}, const SettleControl& control = {});

/// Free-surface height at the centre as the intruder sees it: the height z_s of the intruder's
/// lowest point when it is lowered at x = x_c until it touches the first bed particle, i.e.
/// y0 - R with y0 = max over particles of y_j + sqrt((R + r_j)^2 - (x_j - x_c)^2) for
/// |x_j - x_c| < R + r_j. Returns y0 (the intruder centre's release height).
double intruder_release_height(const std::vector<ParticleSpec<2>>& bed, double x_c, double R);

/// Mean top of the particles within +- half_window of x_c: mean of y + r over the highest
/// particle in each bin of one mean diameter (a smoother surface measure, for reports).
double surface_top_mean(const std::vector<ParticleSpec<2>>& bed, double x_c, double half_window, double bin);

}  // namespace qs
