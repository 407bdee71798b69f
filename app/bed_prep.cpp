#include "app/bed_prep.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

#include "app/binio.h"
#include "app/faults.h"
#include "app/lammps_data.h"
#include "app/world_state.h"

namespace qs {

namespace {

constexpr const char* kMagic = "quicksand-bed-v1";
constexpr double kSettlingSaveSeconds = 120;  // wall time between saves of a settling in progress

// The wall time between saves of a settling in progress and between its progress lines (10 s,
// 0.5 s on a terminal). QS_TEST_SETTLE_SECONDS (tests only, tests/test_faults.cpp) sets both, so
// that a test sees a periodic save and progress lines within a second.
struct SettleIntervals {
  double save, progress;
};
SettleIntervals settle_intervals(bool tty) {
  if (const char* e = std::getenv("QS_TEST_SETTLE_SECONDS")) {
    const double v = std::strtod(e, nullptr);
    if (v > 0 && std::isfinite(v)) return {v, v};
  }
  return {kSettlingSaveSeconds, tty ? 0.5 : 10.0};
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// the bed file's fields, listed once for saving and loading
template <class Bed, class V>
void visit_bed(Bed& b, V& v) {
  v("key", b.key);
  v("density", b.density);
  v("report.settled", b.report.settled);
  v("report.max_speed", b.report.max_speed);
  v("report.mean_speed", b.report.mean_speed);
  v("report.time", b.report.time);
  v("report.steps", b.report.steps);
  v("particles", b.particles);
  v("contacts.pairs", b.pairs);
  v("contacts.walls", b.walls);
}

void save(const PreparedBed& b, const std::string& path) {
  BinWriter w(path, kMagic);
  SaveFields sf{w};
  visit_bed(b, sf);
  w.commit();
}

PreparedBed load(const std::string& path, const std::string& key, const Scene& s) {
  BinReader r(path, kMagic);
  PreparedBed b;
  LoadFields lf{r};
  visit_bed(b, lf);
  if (b.key != key) throw StateFileError(path, "holds bed " + b.key + ", expected " + key);
  r.finish();
  // every shape and value against the scene before the bed is trusted
  const std::size_t n = b.particles.size();
  if (n != static_cast<std::size_t>(s.bed_count))
    throw StateFileError(path,
                         "holds " + std::to_string(n) + " particles, the scene has " + std::to_string(s.bed_count));
  if (!(b.density > 0) || !std::isfinite(b.density)) throw StateFileError(path, "invalid density");
  const double rmax = 0.5 * s.bed_d_max() * (1 + 1e-9);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = b.particles[i];
    if (!(p.radius > 0 && p.radius <= rmax) || !std::isfinite(p.x[0]) || !std::isfinite(p.x[1]) || p.x[0] < 0 ||
        p.x[0] > s.bed_width || p.x[1] < 0 || p.material != 0)
      throw StateFileError(path, "particle " + std::to_string(i) + " is not a particle of this bed (radius " +
                                     fmt("%.6g", p.radius) + " m, at " + fmt("%.6g", p.x[0]) + ", " +
                                     fmt("%.6g", p.x[1]) + " m)");
  }
  for (const auto& h : b.pairs)
    if (h.id_a >= n || h.id_b >= n) throw StateFileError(path, "a contact history names a particle beyond the bed");
  for (const auto& h : b.walls)
    if (h.id >= n || h.wall > 2) throw StateFileError(path, "a wall history names a particle or wall beyond the bed");
  b.path = path;
  b.from_cache = true;
  return b;
}

// the bed's state from a world holding the bed only
void capture(const World<2, double>& w, PreparedBed& b) {
  const auto& p = w.particles();
  b.particles.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    auto& o = b.particles[p.id[i]];
    o.x = {p.x[0][i], p.x[1][i]};
    o.v = {0.0, 0.0};
    o.w = {0.0};
    o.radius = p.radius[i];
    o.material = p.type[i];
  }
  b.pairs = w.pair_histories();
  b.walls = w.wall_histories();
}

std::int64_t steps_of(double t, double dt) { return std::max<std::int64_t>(1, std::llround(t / dt)); }

constexpr const char* kSettlingMagic = "quicksand-settling-v1";

// A settling in progress (written when it is interrupted, and every few minutes of wall time):
// the bed key, the density, the peak speed so far and the World's full state.
void save_settling(const std::string& path, const std::string& key, double density, double peak,
                   const World<2, double>& w) {
  BinWriter out(path, kSettlingMagic);
  out.str(key);
  out.pod(density);
  out.pod(peak);
  write_world(out, w);
  out.commit();
}

std::unique_ptr<World<2, double>> load_settling(const std::string& path, const std::string& key, double density,
                                                double& peak, const Scene& s) {
  BinReader r(path, kSettlingMagic);
  if (r.str() != key) throw StateFileError(path, "belongs to another bed");
  if (r.pod<double>() != density) throw StateFileError(path, "was settling at another density");
  peak = r.pod<double>();
  auto w = std::make_unique<World<2, double>>(read_world(
      r,
      [&](std::vector<ParticleSpec<2>> specs) {
        return scene_world_spec(s, std::move(specs), density, s.settle_damping);
      },
      static_cast<std::size_t>(s.bed_count)));
  r.finish();
  return w;
}

// Settles `particles` at `density` (a sedimentation, or with `from` a re-equilibration of that
// bed), continuing the interrupted settling saved at `target`.settling if there is one. A
// SIGINT/SIGTERM saves the settling there and throws Interrupted.
PreparedBed settle_world(const Scene& s, std::vector<ParticleSpec<2>> particles, double density,
                         const PreparedBed* from, double max_time, const std::string& key, const std::string& target,
                         const Log& log, std::int64_t stop_after_steps) {
  namespace fs = std::filesystem;
  const std::string ck = target + ".settling";
  SettleControl ctl;
  ctl.stop = &stop_flag();
  ctl.start_step = 0;  // a World starts at step 0, time 0: checks fall on the same steps when continued
  ctl.start_time = 0;
  ctl.stop_at_step = stop_after_steps;
  std::unique_ptr<World<2, double>> wp;
  if (fs::exists(ck)) {
    try {
      wp = load_settling(ck, key, density, ctl.peak_speed, s);
      log("continuing the interrupted settling saved in " + ck + " (t = " + fmt("%.4g", wp->time()) + " s, " +
          std::to_string(wp->step_count()) + " steps)");
    } catch (const ParameterError& e) {
      log(std::string("ignoring the saved settling: ") + e.what() + "; settling from the start");
      std::error_code ec;
      fs::remove(ck, ec);
    }
  }
  if (!wp) {
    wp = std::make_unique<World<2, double>>(scene_world_spec(s, std::move(particles), density, s.settle_damping));
    if (from) {
      wp->set_pair_histories(from->pairs);
      wp->set_wall_histories(from->walls);
      wp->refresh_forces();
    }
  }
  World<2, double>& w = *wp;
  if (!from) {
    // a sedimentation is not settled before the particles fell across the lattice gap from rest
    // and moved at all: a lattice that has not started falling is at rest too
    const double pitch = s.bed_d_max() * (1 + s.settle_lattice_gap);
    ctl.min_time = std::sqrt(2 * pitch / 9.81);
    ctl.require_motion = true;
  }
  const auto t0 = std::chrono::steady_clock::now();
  // the rate and the ETA count from where this process began: a continued settling's report
  // counts its steps and time from the settling's start, its wall time from the continuation
  const std::int64_t steps0 = w.step_count();
  const double time0 = w.time();
  PreparedBed b;
  b.density = density;
  auto last = t0, last_save = t0;
  const bool tty = isatty(STDOUT_FILENO);
  const SettleIntervals every = settle_intervals(tty);
  const auto progress = [&](const SettleReport& r) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_save).count() > every.save) {
      save_settling(ck, key, density, r.peak_speed, w);  // a kill -9 loses at most this much
      last_save = now;
    }
    if (std::chrono::duration<double>(now - last).count() < every.progress) return;
    last = now;
    const double wall = std::chrono::duration<double>(last - t0).count();
    const double eta = (max_time - r.time) / std::max(r.time - time0, 1e-12) * wall;
    log(std::string(tty ? "\r" : "") + "  settling: t = " + fmt("%.4f", r.time) + " s (step " +
        std::to_string(r.steps) + "), max speed " + fmt("%.3g", r.max_speed) + " m/s, mean " +
        fmt("%.3g", r.mean_speed) + " m/s, " + fmt("%.3g", double(r.steps - steps0) / wall) +
        " steps/s, ETA <= " + fmt("%.0f", eta) + " s");
  };
  b.report =
      settle(w, s.settle_speed, steps_of(s.settle_check_interval, w.dt()), steps_of(max_time, w.dt()), progress, ctl);
  if (b.report.interrupted) {
    save_settling(ck, key, density, b.report.peak_speed, w);
    const std::string by = stop_requested() ? signal_name() : "a test stop";
    log("interrupted by " + by + " at t = " + fmt("%.4g", b.report.time) + " s of settling; saved in " + ck +
        ": `quicksand bed` or `quicksand run` with this scene continues it");
    throw Interrupted("bed preparation interrupted by " + by);
  }
  capture(w, b);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log(std::string(b.report.settled ? "settled"
                  : from           ? "NOT settled (settle.reequilibrate_time reached)"
                                   : "NOT settled (settle.max_time reached)") +
      " in " + fmt("%.4g", b.report.time) + " s simulated (" + std::to_string(b.report.steps) + " steps, " +
      fmt("%.1f", wall) + " s wall): max speed " + fmt("%.3g", b.report.max_speed) + " m/s, mean " +
      fmt("%.3g", b.report.mean_speed) + " m/s, criterion " + fmt("%.3g", s.settle_speed) + " m/s");
  return b;
}

// the cached bed at `path`, or nullopt (absent, or damaged: then it is removed and said)
std::optional<PreparedBed> load_cached(const std::string& path, const std::string& key, const Scene& s,
                                       const Log& log) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) return std::nullopt;
  try {
    return load(path, key, s);
  } catch (const ParameterError& e) {
    log(std::string("the cached bed is not usable: ") + e.what() + "; preparing it again");
    std::error_code ec;
    fs::remove(path, ec);
    return std::nullopt;
  }
}

}  // namespace

WorldSpec<2> scene_world_spec(const Scene& s, std::vector<ParticleSpec<2>> particles, double bed_density,
                              double background_damping) {
  WorldSpec<2> w;
  Material bed = s.bed_material, intr = s.intruder_material, wall = s.wall_material;
  bed.name = "bed";
  bed.rho = bed_density;
  intr.name = "intruder";
  wall.name = "wall";
  w.materials = {bed, intr, wall};
  w.particles = std::move(particles);
  w.walls = box_walls(s.bed_width, 0.0, 2);
  auto& c = w.config;
  c.normal = s.contact_law == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  c.rolling = s.contact_rolling;
  c.skin = s.contact_skin;
  c.tangential_damping_ratio = s.contact_tangential_damping_ratio;
  c.background_damping = background_damping;
  c.threads = s.run_threads > 0 ? s.run_threads : hardware_threads();
  c.parallel_grain = s.run_parallel_grain;
  if (s.time_rule == "fixed") {
    c.dt.mode = TimeStepMode::fixed;
    c.dt.value = s.time_dt;
  } else {
    c.dt.mode = s.time_rule == "contact" ? TimeStepMode::contact : TimeStepMode::rayleigh;
    c.dt.value = s.time_dt_fraction;
    c.dt.impact_speed = s.time_impact_speed;
  }
  c.dt.allow_unstable = s.time_allow_unstable;
  c.energy_check_every = s.numerics_energy_check_interval;
  return w;
}

std::string bed_key(const Scene& s) {
  // every parameter that shapes the packing, density excluded, in a canonical text form
  std::ostringstream os;
  os.precision(17);
  auto mat = [&](const Material& m) {
    os << m.E << ' ' << m.nu << ' ' << m.restitution << ' ' << m.friction << ' ' << m.rolling_friction << ';';
  };
  if (s.bed_file.empty()) {
    os << kMagic << ';' << s.bed_count << ' ' << s.bed_diameter << ' ' << s.bed_spread << ' ' << s.bed_width << ' '
       << s.bed_seed << ';';
  } else {  // the file's content instead of the generation, and only the re-equilibration's recipe
    os << "quicksand-bed-file-v1;" << read_lammps_bed(s.bed_file).content_hash << ';';
  }
  mat(s.bed_material);
  mat(s.wall_material);
  os << s.contact_law << ' ' << s.contact_rolling << ' ' << s.contact_skin << ' ' << s.contact_tangential_damping_ratio
     << ';' << s.time_rule << ' ' << s.time_dt_fraction << ' ' << s.time_dt << ' ' << s.time_impact_speed << ';'
     << s.settle_speed << ' ' << s.settle_damping << ' ';
  if (s.bed_file.empty())  // the text of every sedimented bed's key, unchanged since bed.file came
    os << s.settle_max_time << ' ' << s.settle_check_interval << ' ' << s.settle_density << ' ' << s.settle_lattice_gap;
  else
    os << s.settle_check_interval;
  const std::uint64_t h = fnv1a(os.str());
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {
// The run's contacts differ from the preparation's (numerics.stiffness_scale, numerics.law): the
// bed is re-equilibrated under them (with the preparation's step rule and skin).
bool run_contacts_differ(const Scene& s) {
  return s.numerics_stiffness_scale != 1 || (s.numerics_law != "same" && s.numerics_law != s.contact_law);
}
Scene reequilibration_scene(const Scene& s) {
  Scene r = s;
  for (Material* m : {&r.bed_material, &r.wall_material, &r.intruder_material}) m->E *= s.numerics_stiffness_scale;
  if (s.numerics_law != "same") r.contact_law = s.numerics_law;
  return r;
}
std::string base_path(const Scene& s, const std::string& key) {
  return (std::filesystem::path(s.settle_cache) / (key + ".bed")).string();
}
std::string density_path(const Scene& s, const std::string& key) {
  return (std::filesystem::path(s.settle_cache) /
          (key + "-rho" + fmt("%.6g", s.bed_density()) + "-t" + fmt("%.6g", s.settle_reequilibrate_time) +
           (run_contacts_differ(s)
                ? "-E" + fmt("%.6g", s.numerics_stiffness_scale) + "-" + reequilibration_scene(s).contact_law
                : "") +
           ".bed"))
      .string();
}

// bed.file: the file's bed, re-equilibrated at the scene's density (cached per density)
PreparedBed prepare_file_bed(const Scene& s, const std::string& key, const Log& log, std::int64_t stop_after_steps) {
  const LammpsBed f = read_lammps_bed(s.bed_file);
  if (static_cast<int>(f.particles.size()) != s.bed_count || f.width != s.bed_width)
    throw ParameterError(s.bed_file + ": changed since the scene was read (" + std::to_string(f.particles.size()) +
                         " atoms, width " + fmt("%.9g", f.width) + " m; the scene has " + std::to_string(s.bed_count) +
                         ", " + fmt("%.9g", s.bed_width) + " m)");
  const double rho = s.bed_density(), R = 0.5 * s.intruder_d(), xc = s.release_x();
  const std::string at = density_path(s, key);
  PreparedBed b;
  if (auto c = load_cached(at, key, s, log)) {
    b = std::move(*c);
    log("bed " + key + " (" + s.bed_file + ") at rho_p = " + fmt("%.4g", rho) + ": loaded from " + at);
  } else {
    PreparedBed from;  // the file's bed: at rest, no tangential history
    from.particles = f.particles;
    from.density = f.density;
    log("bed " + key + ": " + std::to_string(f.particles.size()) + " particles from " + s.bed_file + " (rho " +
        fmt("%.4g", f.density) + " kg/m^3); re-equilibrating at rho_p = " + fmt("%.4g", rho) +
        " kg/m^3 under quicksand's contact law (saved to " + at + ")");
    b = settle_world(s, f.particles, rho, &from, s.settle_reequilibrate_time, key, at, log, stop_after_steps);
    b.key = key;
    b.path = at;
    double moved = 0;
    for (std::size_t i = 0; i < f.particles.size(); ++i)
      moved = std::max(
          moved, std::hypot(b.particles[i].x[0] - f.particles[i].x[0], b.particles[i].x[1] - f.particles[i].x[1]));
    log("bed " + key + ": the largest displacement from the file's positions is " + fmt("%.3g", moved) + " m (" +
        fmt("%.3g", moved / s.bed_diameter) + " d_p)");
    save(b, at);
    std::error_code ec;
    std::filesystem::remove(at + ".settling", ec);
  }
  b.surface_shift = intruder_release_height(b.particles, xc, R) - intruder_release_height(f.particles, xc, R);
  return b;
}
}  // namespace

BedCacheState bed_cache_state(const Scene& s) {
  const std::string key = bed_key(s);
  BedCacheState c;
  std::error_code ec;
  if (!s.bed_file.empty()) {  // no sedimentation; always a re-equilibration, cached per density
    c.base = true;
    c.at_density = std::filesystem::exists(density_path(s, key), ec);
    c.reequilibrate = !c.at_density;
    return c;
  }
  c.base = std::filesystem::exists(base_path(s, key), ec);
  c.at_density = s.bed_density() == s.settle_density && !run_contacts_differ(s)
                     ? c.base
                     : std::filesystem::exists(density_path(s, key), ec);
  c.reequilibrate = !c.at_density && (s.bed_density() != s.settle_density || run_contacts_differ(s));
  return c;
}

void apply_bed_file(Scene& s) {
  if (s.bed_file.empty()) return;
  const LammpsBed b = read_lammps_bed(s.bed_file);
  if (b.particles.size() > 10000000)
    throw ParameterError(s.bed_file + ": holds " + std::to_string(b.particles.size()) +
                         " atoms; allowed: bed.count 1 .. 10000000");
  s.bed_count = static_cast<int>(b.particles.size());
  s.bed_diameter = b.mean_diameter;
  s.bed_spread = b.spread;
  s.bed_width = b.width;
}

BedGenSpec bed_gen_spec(const Scene& s) {
  BedGenSpec g;
  g.count = s.bed_count;
  g.diameter = s.bed_diameter;
  g.spread = s.bed_spread;
  g.width = s.bed_width;
  g.seed = s.bed_seed;
  g.lattice_gap = s.settle_lattice_gap;
  g.material = 0;
  return g;
}

PreparedBed prepare_bed(const Scene& s, const Log& log, std::int64_t stop_after_steps) {
  namespace fs = std::filesystem;
  if (s.bed_dimension != 2)  // resolve_scene refuses it first; a library refuses it too
    throw ParameterError("bed.dimension = " + std::to_string(s.bed_dimension) +
                         ": quicksand prepares quasi-2D beds only (a 3D bed: export-scene --format lammps)");
  const std::string key = bed_key(s);
  std::error_code ec;
  fs::create_directories(s.settle_cache, ec);
  if (ec) throw IoError("settle.cache = '" + s.settle_cache + "': cannot create the folder: " + ec.message());
  const std::string base = base_path(s, key);
  // One process prepares a bed at a time, another one waits, then loads it: the sedimented bed
  // under the key's lock, each density (re-equilibration) under its own, so two processes that
  // need two densities of one bed re-equilibrate them at the same time, and none is done twice.
  auto lock_of = [&](const std::string& path, const std::string& what) {
    std::string stale;
    FolderLock l = FolderLock::acquire_waiting(
        path,
        [&](const std::string& who) {
          log("bed " + what + " is being prepared by another quicksand (" + (who.empty() ? "?" : who) +
              "); waiting for it");
        },
        &stale);
    if (!stale.empty())
      log("bed " + what + ": a stale lock of " + stale + " (killed?) was found in " + s.settle_cache +
          " and taken over");
    return l;
  };
  const std::string density_what = key + " at rho_p = " + fmt("%.4g", s.bed_density());
  if (!s.bed_file.empty()) {
    const FolderLock lock = lock_of(density_path(s, key) + ".lock", density_what);
    return prepare_file_bed(s, key, log, stop_after_steps);
  }
  PreparedBed settled;
  {
    const FolderLock lock = lock_of((fs::path(s.settle_cache) / (key + ".lock")).string(), key);
    if (auto c = load_cached(base, key, s, log)) {
      settled = std::move(*c);
      log("bed " + key + ": loaded from " + base);
    } else {
      log("bed " + key + ": sedimenting " + std::to_string(s.bed_count) +
          " particles at rho_p = " + fmt("%.4g", s.settle_density) + " kg/m^3 (saved to " + base + ")");
      settled = settle_world(s, generate_bed(bed_gen_spec(s)), s.settle_density, nullptr, s.settle_max_time, key, base,
                             log, stop_after_steps);
      settled.key = key;
      settled.path = base;
      save(settled, base);
      fs::remove(base + ".settling", ec);
    }
  }
  const double rho = s.bed_density();
  if (rho == settled.density && !run_contacts_differ(s)) return settled;

  // the same packing at another density: re-equilibrate under the new weight
  const std::string at = density_path(s, key);
  const FolderLock lock = lock_of(at + ".lock", density_what);
  const double R = 0.5 * s.intruder_d(), xc = s.release_x();
  const double y_before = intruder_release_height(settled.particles, xc, R);
  PreparedBed b;
  if (auto c = load_cached(at, key, s, log)) {
    b = std::move(*c);
    log("bed " + key + " at rho_p = " + fmt("%.4g", rho) + ": loaded from " + at);
  } else {
    log("bed " + key + ": re-equilibrating at rho_p = " + fmt("%.4g", rho) + " kg/m^3 (saved to " + at + ")");
    b = settle_world(reequilibration_scene(s), settled.particles, rho, &settled, s.settle_reequilibrate_time, key, at,
                     log, stop_after_steps);
    b.key = key;
    b.path = at;
    save(b, at);
    fs::remove(at + ".settling", ec);
  }
  b.surface_shift = intruder_release_height(b.particles, xc, R) - y_before;
  return b;
}

}  // namespace qs
