#include "app/estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "app/bed_prep.h"
#include "app/faults.h"
#include "app/scene.h"
#include "render/gl_build.h"
#include "sim/world.h"
#if QS_WITH_GL
#include "render/frame_scene.h"
#endif

namespace qs {

namespace {

std::string g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string duration(double s) {
  if (s < 120) return g(s) + " s";
  if (s < 7200) return g(s / 60) + " min";
  if (s < 2 * 86400) return g(s / 3600) + " h";
  return g(s / 86400) + " days";
}

// the step the simulator would choose for this scene's particles at `density`: probe particles
// of the smallest, mean and largest bed size (and the intruder), apart, in the scene's box
double probe_dt(const Scene& s, double density, double damping, bool with_intruder) {
  std::vector<ParticleSpec<2>> p;
  const double d = s.bed_diameter, dmax = s.bed_d_max();
  double y = dmax;
  for (const double f : {1 - s.bed_spread, 1.0, 1 + s.bed_spread}) {
    ParticleSpec<2> q;
    q.radius = 0.5 * d * f;
    q.x = {0.5 * dmax, y};
    q.material = 0;
    p.push_back(q);
    y += 2 * dmax;
  }
  if (with_intruder) {
    ParticleSpec<2> q;
    q.radius = 0.5 * s.intruder_d();
    q.x = {0.5 * s.bed_width, y + q.radius};
    q.material = 1;
    p.push_back(q);
  }
  const World<2, double> w(scene_world_spec(s, std::move(p), density, damping));
  return w.dt();
}

}  // namespace

int estimated_render_width(const Scene& s) {
  if (s.render_width > 0) return s.render_width;
#if QS_WITH_GL
  // width 0: the renderer fits the picture to the bed (fitted_size) when it starts, on the settled
  // bed's top; before the bed exists, its depth at a random close packing (2D discs 0.82, 3D
  // spheres 0.64) stands for it
  const double d = s.bed_diameter, spread2 = s.bed_spread * s.bed_spread;
  const double depth =
      s.bed_dimension == 3 && s.bed_depth > 0
          ? s.bed_count * std::numbers::pi / 6 * d * d * d * (1 + spread2) / (0.64 * s.bed_width * s.bed_depth)
          : s.bed_count * std::numbers::pi * 0.25 * d * d * (1 + spread2 / 3) / (0.82 * s.bed_width);
  return fitted_size(render_options(s), s.bed_width, std::max(depth, d)).width;
#else
  return static_cast<int>(std::lround(s.render_height * 16.0 / 9.0));  // no pictures in this build
#endif
}

std::string WorkEstimate::text() const {
  std::string t = "estimate: ";
  if (settle_steps > 0) t += "sedimentation <= " + g(double(settle_steps)) + " steps (dt = " + g(dt_settle) + " s), ";
  if (reequilibrate_steps > 0) t += "re-equilibration <= " + g(double(reequilibrate_steps)) + " steps, ";
  if (run_steps > 0) t += "run <= " + g(double(run_steps)) + " steps (dt = " + g(dt_run) + " s), ";
  t += std::to_string(particles) + " particles, memory ~" + g(memory_bytes / 1048576.0) +
       " MiB, wall <= " + duration(wall_seconds) + " (at " + g(kParticleStepsPerSecond) + " particle-steps/s)";
  return t;
}

WorkEstimate estimate_work(const Scene& s, bool run, const std::string& source) {
  WorkEstimate e;
  e.particles = s.bed_count + (run ? 1 : 0);
  auto where = [&](const std::string& m) { return source.empty() ? m : source + ": " + m; };
  try {
    e.dt_settle = probe_dt(s, s.settle_density, s.settle_damping, false);
    e.dt_run = probe_dt(s, s.bed_density(), 0.0, true);
  } catch (const ParameterError& err) {
    throw ParameterError(where(std::string("the time step: ") + err.what()));
  }
  const double steps_check = s.settle_check_interval / e.dt_settle;
  e.check_steps = std::llround(steps_check);
  if (steps_check < kMinCheckSteps)
    throw ParameterError(where("key 'settle.check_interval' = " + g(s.settle_check_interval) + " s is " +
                               g(steps_check) + " steps of dt = " + g(e.dt_settle) + " s; allowed: >= " +
                               std::to_string(kMinCheckSteps) + " steps (" + g(kMinCheckSteps * e.dt_settle) +
                               " s): a bed checked sooner can pass for settled before it has started falling"));
  const BedCacheState c = bed_cache_state(s);
  auto steps = [](double t, double dt) {
    const double n = std::ceil(t / dt);
    return n > 9e18 ? std::int64_t(9e18) : static_cast<std::int64_t>(n);
  };
  if (!c.base) e.settle_steps = steps(s.settle_max_time, e.dt_settle);
  if (c.reequilibrate)
    e.reequilibrate_steps = steps(s.settle_reequilibrate_time, probe_dt(s, s.bed_density(), s.settle_damping, false));
  if (run) e.run_steps = steps(s.run_max_time, e.dt_run);
  const double ps = double(s.bed_count) * (double(e.settle_steps) + double(e.reequilibrate_steps)) +
                    double(e.particles) * double(e.run_steps);
  e.wall_seconds = ps / kParticleStepsPerSecond;
  e.memory_bytes = kBytesPerParticle * double(e.particles) + 64.0 * 1048576.0;
  if (run && s.render_enabled)  // a queue of 8 RGBA frames of the size the renderer will choose
    e.memory_bytes += 8.0 * 4.0 * estimated_render_width(s) * s.render_height;
  return e;
}

void check_work(const WorkEstimate& e, bool force) {
  const double mem = static_cast<double>(physical_memory_bytes());
  if (mem > 0 && e.memory_bytes > 0.8 * mem)
    throw ParameterError("this scene needs about " + g(e.memory_bytes / 1073741824.0) +
                         " GiB of memory; the machine has " + g(mem / 1073741824.0) +
                         " GiB (80 % usable): reduce bed.count (" + e.text() + ")");
  if (e.wall_seconds > kWeekSeconds && !force)
    throw ParameterError("this scene would take up to " + duration(e.wall_seconds) +
                         " of wall time, more than a week: check the keys that set the step and the step count "
                         "(bed.diameter, the materials' E and rho, intruder.psi, bed.count, settle.max_time, "
                         "run.max_time), or give --force (" +
                         e.text() + ")");
}

}  // namespace qs
