#include "app/commands.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "app/lammps_data.h"
#include "app/scene.h"
#include "sim/core.h"
#include "sim/world.h"

namespace qs {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

template <class W>
double max_speed(const W& w) {
  const auto& p = w.particles();
  double v2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    v2 = std::max(v2, double(p.v[0][i]) * p.v[0][i] + double(p.v[1][i]) * p.v[1][i]);
  return std::sqrt(v2);
}

template <class W>
void print_stages(const W& w, double wall) {
  const auto& st = w.stage_times();
  std::printf("stage timings (s, share of stepping):");
  for (int s = 0; s < kNumStages; ++s)
    std::printf(" %s %.3f (%.0f%%)", kStageNames[s], st.seconds[s], 100.0 * st.seconds[s] / std::max(wall, 1e-12));
  std::printf("\n");
}

}  // namespace

std::int64_t peak_rss_bytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream ls(line.substr(6));
      std::int64_t kb = 0;
      ls >> kb;
      return kb * 1024;
    }
  return 0;
}

int cmd_keys() {
  for (const SceneKey& k : settle_scene_keys())
    std::printf("%-28s %-7s %s\n", k.key.c_str(), k.type.c_str(), k.help.c_str());
  return 0;
}

int cmd_run(const RunOptions& o) {
  SettleScene scene;
  for (const std::string& s : o.sets) apply_setting(scene, s);
  if (!(scene.max_time > 0))
    throw ParameterError("time.max = " + std::to_string(scene.max_time) + " is out of range; allowed: > 0 (s)");
  if (!(scene.settle_speed > 0))
    throw ParameterError("settle.speed = " + std::to_string(scene.settle_speed) +
                         " is out of range; allowed: > 0 (m/s)");
  World<2, double> world(make_world_spec(scene));
  const auto n = world.particles().size();
  if (!o.quiet) {
    std::printf("quicksand: default scene: %zu particles (d_p = %.3g m +- %.0f %%) settling in a %.3g m wide box\n", n,
                scene.bed.diameter, 100 * scene.bed.spread, scene.bed.width);
    std::printf(
        "contact law: %s%s; e = %.3g, mu = %.3g; time step dt = %.4g s (%s rule, fraction %.3g; Rayleigh time %.4g s, "
        "stability limit %.4g s)\n",
        scene.law == "hertz" ? "Hertz-Mindlin" : "linear spring-dashpot", scene.rolling ? " + rolling resistance" : "",
        scene.bed_material.restitution, scene.bed_material.friction, world.dt(), scene.dt_rule.c_str(),
        scene.dt_fraction, world.limits().rayleigh_min, world.limits().dt_limit);
  }
  const bool tty = isatty(STDOUT_FILENO);
  const auto t0 = Clock::now();
  auto last_report = t0;
  const std::int64_t check_every = 500;
  bool settled = false;
  while (world.time() < scene.max_time) {
    world.step();
    if (world.step_count() % check_every == 0) {
      if (max_speed(world) < scene.settle_speed) {
        settled = true;
        break;
      }
      if (!o.quiet && seconds_since(last_report) > (tty ? 0.5 : 5.0)) {
        last_report = Clock::now();
        const double wall = seconds_since(t0);
        const double rate = world.step_count() / wall;
        const double eta = (scene.max_time - world.time()) / world.dt() / rate;
        std::printf("%st = %.4f s  steps %lld  %.3g steps/s  max speed %.3g m/s  ETA <= %.0f s%s", tty ? "\r" : "",
                    world.time(), static_cast<long long>(world.step_count()), rate, max_speed(world), eta,
                    tty ? "   " : "\n");
        std::fflush(stdout);
      }
    }
  }
  const double wall = seconds_since(t0);
  if (!o.quiet && tty) std::printf("\n");

  // summary
  const auto& p = world.particles();
  double top = 0;
  for (std::size_t i = 0; i < n; ++i) top = std::max(top, double(p.x[1][i] + p.radius[i]));
  const auto e = world.energy();
  std::printf("%s after %.4f s simulated (%lld steps, max speed %.3g m/s, criterion %.3g m/s)\n",
              settled ? "settled" : "NOT settled (time limit)", world.time(),
              static_cast<long long>(world.step_count()), max_speed(world), scene.settle_speed);
  std::printf("bed top %.4f m; contacts %zu (coordination %.2f incl. walls); neighbour builds %lld\n", top,
              world.contact_count(), 2.0 * world.contact_count() / n, static_cast<long long>(world.neighbour_builds()));
  std::printf("energy: kinetic %.4g J, rotational %.4g J, gravitational %.4g J, elastic %.4g J\n", e.kinetic,
              e.rotational, e.gravitational, e.elastic);
  std::printf("wall time %.2f s, %.3g particle-steps/s, peak memory %.1f MiB\n", wall, n * world.step_count() / wall,
              peak_rss_bytes() / 1048576.0);
  print_stages(world, world.stage_times().total());
  return 0;
}

int cmd_bench(const BenchOptions& o) {
  if (o.tile < 1) throw ParameterError("--tile = " + std::to_string(o.tile) + " is out of range; allowed: >= 1");
  if (o.steps < 1) throw ParameterError("--steps must be >= 1");
  if (o.repeat < 1) throw ParameterError("--repeat must be >= 1");
  if (!(o.rho_p > 0)) throw ParameterError("--rho-p must be > 0 (kg/m^3)");
  const LammpsData data = read_lammps_data(o.bed);
  const double W0 = data.xhi - data.xlo, W = W0 * o.tile;

  // the benchmark scene (../shared/bench/README.md): bed, intruder, walls, Hertz-Mindlin e = 0.5
  WorldSpec<2> spec;
  spec.materials = {Material{"bed", 3.37e9, 0.15, o.rho_p, 0.5, 0.5, 0.0},
                    Material{"intruder", 210e9, 0.3, 4900.0, 0.5, 0.5, 0.0}};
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
  double y0 = 0;
  for (const auto& ps : spec.particles) {
    const double reach = Ri + ps.radius, dx = ps.x[0] - xc;
    if (std::abs(dx) < reach) y0 = std::max(y0, ps.x[1] + std::sqrt(reach * reach - dx * dx));
  }
  ParticleSpec<2> intr;
  intr.x = {xc, y0};
  intr.radius = Ri;
  intr.material = 1;
  spec.particles.push_back(intr);
  spec.walls = box_walls(W, 0.0, 0);
  spec.config.normal = o.law == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  spec.config.rolling = o.rolling;
  spec.config.skin = 1e-3;
  spec.config.dt.mode = TimeStepMode::fixed;
  const double G = 3.37e9 / (2 * 1.15);
  spec.config.dt.value = 0.2 * std::numbers::pi * 0.0025 * std::sqrt(49.0 / G) / (0.1631 * 0.15 + 0.8766);
  spec.config.dt.allow_unstable = true;  // the bench step is LAMMPS' (0.2 t_R at R = 2.5 mm), above our 0.2 t_R(r_min)

  const std::size_t n = spec.particles.size();
  std::printf("bench: %zu particles (%s x %d, W = %.3f m), dt = %.5g s, %lld steps, %s%s, %d repeats\n", n,
              o.bed.c_str(), o.tile, W, spec.config.dt.value, static_cast<long long>(o.steps), o.law.c_str(),
              o.rolling ? "+rolling" : "", o.repeat);
  std::vector<double> rates;
  for (int r = 0; r < o.repeat; ++r) {
    World<2, double> world(spec);
    const auto t0 = Clock::now();
    world.run(o.steps);
    const double wall = seconds_since(t0);
    const double rate = n * static_cast<double>(o.steps) / wall;
    rates.push_back(rate);
    const auto& p = world.particles();
    const std::size_t ii = world.slot_of(static_cast<std::uint32_t>(n - 1));
    std::printf(
        "run %d: %.3f s, particle_steps_per_s=%.4g; neighbour builds %lld, pairs %zu, contacts %zu, intruder depth "
        "%.3g mm\n",
        r + 1, wall, rate, static_cast<long long>(world.neighbour_builds()), world.neighbour_pairs(),
        world.contact_count(), 1e3 * (y0 - p.x[1][ii]));
    if (r == o.repeat - 1) print_stages(world, wall);
  }
  std::sort(rates.begin(), rates.end());
  std::printf(
      "quicksand threads=1 particles=%zu steps=%lld median particle_steps_per_s=%.4g (min %.4g, max %.4g) "
      "peak_memory_MiB=%.1f\n",
      n, static_cast<long long>(o.steps), rates[rates.size() / 2], rates.front(), rates.back(),
      peak_rss_bytes() / 1048576.0);
  return 0;
}

}  // namespace qs
