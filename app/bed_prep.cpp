#include "app/bed_prep.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "app/binio.h"

namespace qs {

namespace {

constexpr const char* kMagic = "quicksand-bed-v1";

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

PreparedBed load(const std::string& path, const std::string& key) {
  BinReader r(path, kMagic);
  PreparedBed b;
  LoadFields lf{r};
  visit_bed(b, lf);
  if (b.key != key) throw ParameterError(path + ": holds bed " + b.key + ", expected " + key);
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

PreparedBed settle_world(const Scene& s, std::vector<ParticleSpec<2>> particles, double density,
                         const PreparedBed* from, double max_time, const Log& log) {
  World<2, double> w(scene_world_spec(s, std::move(particles), density, s.settle_damping));
  if (from) {
    w.set_pair_histories(from->pairs);
    w.set_wall_histories(from->walls);
    w.refresh_forces();
  }
  const auto t0 = std::chrono::steady_clock::now();
  PreparedBed b;
  b.density = density;
  auto last = t0;
  const bool tty = isatty(STDOUT_FILENO);
  const auto progress = [&](const SettleReport& r) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last).count() < (tty ? 0.5 : 10.0)) return;
    last = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(last - t0).count();
    const double eta = (max_time - r.time) / std::max(r.time, 1e-12) * wall;
    log(std::string(tty ? "\r" : "") + "  settling: t = " + fmt("%.4f", r.time) + " s, max speed " +
        fmt("%.3g", r.max_speed) + " m/s, mean " + fmt("%.3g", r.mean_speed) + " m/s, " + fmt("%.3g", r.steps / wall) +
        " steps/s, ETA <= " + fmt("%.0f", eta) + " s");
  };
  b.report = settle(w, s.settle_speed, steps_of(s.settle_check_interval, w.dt()), steps_of(max_time, w.dt()), progress);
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
  c.normal = s.law == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  c.rolling = s.rolling;
  c.skin = s.skin;
  c.tangential_damping_ratio = s.tangential_damping_ratio;
  c.background_damping = background_damping;
  c.threads = s.threads > 0 ? s.threads : hardware_threads();
  if (s.dt_rule == "fixed") {
    c.dt.mode = TimeStepMode::fixed;
    c.dt.value = s.dt;
  } else {
    c.dt.mode = s.dt_rule == "contact" ? TimeStepMode::contact : TimeStepMode::rayleigh;
    c.dt.value = s.dt_fraction;
    c.dt.impact_speed = s.impact_speed;
  }
  c.dt.allow_unstable = s.allow_unstable;
  return w;
}

std::string bed_key(const Scene& s) {
  // every parameter that shapes the packing, density excluded, in a canonical text form
  std::ostringstream os;
  os.precision(17);
  auto mat = [&](const Material& m) {
    os << m.E << ' ' << m.nu << ' ' << m.restitution << ' ' << m.friction << ' ' << m.rolling_friction << ';';
  };
  os << kMagic << ';' << s.bed_count << ' ' << s.bed_diameter << ' ' << s.bed_spread << ' ' << s.bed_width << ' '
     << s.seed << ';';
  mat(s.bed_material);
  mat(s.wall_material);
  os << s.law << ' ' << s.rolling << ' ' << s.skin << ' ' << s.tangential_damping_ratio << ';' << s.dt_rule << ' '
     << s.dt_fraction << ' ' << s.dt << ' ' << s.impact_speed << ';' << s.settle_speed << ' ' << s.settle_damping << ' '
     << s.settle_max_time << ' ' << s.settle_check_interval << ' ' << s.settle_density << ' ' << s.settle_lattice_gap;
  // FNV-1a 64
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : os.str()) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

PreparedBed prepare_bed(const Scene& s, const Log& log) {
  namespace fs = std::filesystem;
  const std::string key = bed_key(s);
  std::error_code ec;
  fs::create_directories(s.bed_cache, ec);
  if (ec) throw ParameterError("settle.cache = '" + s.bed_cache + "': cannot create the folder: " + ec.message());
  const std::string base = (fs::path(s.bed_cache) / (key + ".bed")).string();

  PreparedBed settled;
  if (fs::exists(base)) {
    settled = load(base, key);
    log("bed " + key + ": loaded from " + base);
  } else {
    log("bed " + key + ": sedimenting " + std::to_string(s.bed_count) +
        " particles at rho_p = " + fmt("%.4g", s.settle_density) + " kg/m^3 (saved to " + base + ")");
    BedGenSpec g;
    g.count = s.bed_count;
    g.diameter = s.bed_diameter;
    g.spread = s.bed_spread;
    g.width = s.bed_width;
    g.seed = s.seed;
    g.lattice_gap = s.settle_lattice_gap;
    g.material = 0;
    settled = settle_world(s, generate_bed(g), s.settle_density, nullptr, s.settle_max_time, log);
    settled.key = key;
    settled.path = base;
    save(settled, base);
  }
  const double rho = s.bed_density();
  if (rho == settled.density) return settled;

  // the same packing at another density: re-equilibrate under the new weight
  const std::string at = (fs::path(s.bed_cache) /
                          (key + "-rho" + fmt("%.6g", rho) + "-t" + fmt("%.6g", s.settle_reequilibrate_time) + ".bed"))
                             .string();
  const double R = 0.5 * s.intruder_d(), xc = 0.5 * s.bed_width;
  const double y_before = intruder_release_height(settled.particles, xc, R);
  PreparedBed b;
  if (fs::exists(at)) {
    b = load(at, key);
    log("bed " + key + " at rho_p = " + fmt("%.4g", rho) + ": loaded from " + at);
  } else {
    log("bed " + key + ": re-equilibrating at rho_p = " + fmt("%.4g", rho) + " kg/m^3 (saved to " + at + ")");
    b = settle_world(s, settled.particles, rho, &settled, s.settle_reequilibrate_time, log);
    b.key = key;
    b.path = at;
    save(b, at);
  }
  b.surface_shift = intruder_release_height(b.particles, xc, R) - y_before;
  return b;
}

}  // namespace qs
