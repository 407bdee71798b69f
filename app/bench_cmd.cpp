// `quicksand bench`: step the benchmark bed with the intruder released and print particle-steps/s
// per thread count (medians over repeats, the counts alternating within each repeat).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "app/cmd_util.h"
#include "app/commands.h"
#include "app/lammps_data.h"
#include "render/bundled.h"
#include "sim/bed.h"
#include "sim/core.h"
#include "sim/forces.h"
#include "sim/timestep.h"
#include "sim/world.h"

namespace qs {

namespace {

// the thread counts of --threads ("1,2"); empty: all cores
std::vector<int> thread_counts(const std::string& list) {
  if (list.empty()) return {hardware_threads()};
  std::vector<int> counts;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long t = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || t < 1 || t > 1024)
      throw ParameterError("--threads '" + list + "': '" + item +
                           "' is not a thread count; allowed: a comma-separated list of integers 1 .. 1024");
    counts.push_back(static_cast<int>(t));
  }
  return counts;
}

}  // namespace

int cmd_bench(const BenchOptions& o) {
  if (o.tile < 1) throw ParameterError("--tile = " + std::to_string(o.tile) + " is out of range; allowed: >= 1");
  if (o.steps < 1) throw ParameterError("--steps must be >= 1");
  if (o.repeat < 1) throw ParameterError("--repeat must be >= 1");
  if (!(o.rho_p > 0)) throw ParameterError("--bed.material.rho must be > 0 (kg/m^3)");
  if (!(o.friction >= 0) || !std::isfinite(o.friction))
    throw ParameterError("--friction = " + std::to_string(o.friction) + " is out of range; allowed: >= 0");
  const std::string bed = o.bed.empty() ? bundled_path("examples/beds/bed8k_settled.data") : o.bed;
  const LammpsData data = read_lammps_data(bed);
  const double W0 = data.xhi - data.xlo, W = W0 * o.tile;

  // the benchmark scene: bed, intruder, walls, Hertz-Mindlin e = 0.5
  const double E_bed = 3.37e9, nu_bed = 0.15;
  WorldSpec<2> spec;
  spec.materials = {Material{"bed", E_bed, nu_bed, o.rho_p, 0.5, o.friction, 0.0},
                    Material{"intruder", 210e9, 0.3, 4900.0, 0.5, o.friction, 0.0}};
  for (int t = 0; t < o.tile; ++t)
    for (const LammpsAtom& a : data.atoms) {
      ParticleSpec<2> ps;
      ps.x = {a.x - data.xlo + t * W0, a.y - data.ylo};
      ps.radius = 0.5 * a.diameter;
      ps.material = 0;
      spec.particles.push_back(ps);
    }
  if (!o.write_data.empty()) write_lammps_data(o.write_data, spec.particles, W, data.yhi - data.ylo, o.rho_p);

  // intruder touching the free surface above x = W/2
  const double Ri = 0.005, xc = 0.5 * W;
  const double y0 = intruder_release_height(spec.particles, xc, Ri);
  ParticleSpec<2> intr;
  intr.x = {xc, y0};
  intr.radius = Ri;
  intr.material = 1;
  spec.particles.push_back(intr);
  spec.walls = box_walls(W, 0.0, 0);
  spec.config.normal = o.law == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  spec.config.rolling = o.rolling;
  spec.config.skip_frictionless = !o.full_work;
  spec.config.skin = 1e-3;
  spec.config.dt.mode = TimeStepMode::fixed;
  // the bench step is LAMMPS' (0.2 t_R at R = 2.5 mm and rho = 49 kg/m^3, whatever
  // --bed.material.rho), above
  // our 0.2 t_R(r_min)
  spec.config.dt.value = 0.2 * rayleigh_time(0.0025, 49.0, E_bed, nu_bed);
  spec.config.dt.allow_unstable = true;
  if (o.frozen) {  // as numerics.frozen_far_field with its defaults
    spec.config.sleep.enabled = true;
    spec.config.sleep.anchor_material = 1;
    spec.config.sleep.awake_distance = 4 * 2 * Ri;
    spec.config.sleep.speed = 1e-4;
  }

  // the thread counts to measure, each in turn within a repeat (alternating, so drift on a
  // shared machine spreads over all of them)
  const std::vector<int> counts = thread_counts(o.threads);
  const std::size_t n = spec.particles.size();
  std::printf(
      "bench: %zu particles (%s x %d, W = %.3f m), dt = %.5g s, %lld steps, %s%s, friction %g%s, %s, threads %s, %d "
      "repeats, pair kernel %s\n",
      n, bed.c_str(), o.tile, W, spec.config.dt.value, static_cast<long long>(o.steps), o.law.c_str(),
      o.rolling ? "+rolling" : "", o.friction,
      o.friction == 0
          ? (o.full_work ? " (tangential pieces evaluated anyway)" : " (tangential pieces and spin skipped)")
          : "",
      o.single ? "float" : "double", o.threads.empty() ? "all" : o.threads.c_str(), o.repeat,
      o.single || o.frozen ? "scalar" : pair_kernel_name());
  std::vector<std::vector<double>> rates(counts.size()), cpu_rates(counts.size());
  auto one = [&](auto tag, int r, std::size_t c) {
    using Real = decltype(tag);
    spec.config.threads = counts[c];
    World<2, Real> world(spec);
    const auto t0 = Clock::now();
    const double cpu0 = process_cpu_seconds();
    world.run(o.steps);
    const double wall = seconds_since(t0);
    const double cpu = process_cpu_seconds() - cpu0;
    const double rate = n * static_cast<double>(o.steps) / wall;
    rates[c].push_back(rate);
    // per CPU-second of all threads: on a shared machine it leaves out the time other processes
    // held the cores (with 1 thread it is the rate an idle core would give, cache sharing aside)
    cpu_rates[c].push_back(n * static_cast<double>(o.steps) / cpu);
    const auto& p = world.particles();
    const std::size_t ii = world.slot_of(static_cast<std::uint32_t>(n - 1));
    std::printf(
        "run %d threads=%d: %.3f s, particle_steps_per_s=%.4g; neighbour builds %lld, pairs %zu, contacts %zu, "
        "intruder depth %.6g mm, state bytes/particle %.0f%s\n",
        r + 1, counts[c], wall, rate, static_cast<long long>(world.neighbour_builds()), world.neighbour_pairs(),
        world.contact_count(), 1e3 * (y0 - p.x[1][ii]), static_cast<double>(world.memory_bytes()) / n,
        o.frozen ? (", asleep at the end " + std::to_string(world.asleep_count()) + ", integrated particle-steps " +
                    std::to_string(world.awake_particle_steps() / (n * static_cast<double>(o.steps))))
                       .c_str()
                 : "");
    if (r == o.repeat - 1) print_stages(world, wall);
  };
  for (int r = 0; r < o.repeat; ++r)
    for (std::size_t c = 0; c < counts.size(); ++c) {
      if (o.single)
        one(float{}, r, c);
      else
        one(double{}, r, c);
    }
  double base = 0;
  for (std::size_t c = 0; c < counts.size(); ++c) {
    auto& v = rates[c];
    auto& u = cpu_rates[c];
    std::sort(v.begin(), v.end());
    std::sort(u.begin(), u.end());
    const double med = v[v.size() / 2];
    if (c == 0) base = med;
    std::printf(
        "quicksand threads=%d particles=%zu steps=%lld %s median particle_steps_per_s=%.4g (min %.4g, max %.4g) "
        "speedup_vs_threads_%d=%.3f per_cpu_second=%.4g\n",
        counts[c], n, static_cast<long long>(o.steps), o.single ? "float" : "double", med, v.front(), v.back(),
        counts[0], med / base, u[u.size() / 2]);
  }
  std::printf("peak_memory_MiB=%.1f\n", peak_rss_bytes() / 1048576.0);
  return 0;
}

}  // namespace qs
