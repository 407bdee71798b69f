#include "sim/bed.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sim/core.h"
#include "sim/random.h"
#include "sim/ranges.h"

namespace qs {

void validate_bed(const BedGenSpec& b) {
  if (b.count < ranges::kMinBedCount || b.count > ranges::kMaxBedCount)
    refuse_range("bed.count", b.count,
                 std::to_string(ranges::kMinBedCount) + " .. " + std::to_string(ranges::kMaxBedCount));
  check_range("bed.diameter", b.diameter, ranges::bed_diameter);
  check_range("bed.spread", b.spread, ranges::bed_spread);
  check_range("bed.lattice_gap", b.lattice_gap, ranges::lattice_gap);
  check_range("bed.speed", b.speed, ranges::bed_speed);
  // the lattice needs one pitch across (a geometric necessity; the scene asks for more, bed.width)
  const double dmax = b.diameter * (1 + b.spread);
  if (!(b.width >= dmax * (1 + b.lattice_gap)))
    refuse_range("bed.width", b.width,
                 ">= one largest particle diameter plus gap (" + format_number(dmax * (1 + b.lattice_gap)) + " m)");
}

std::vector<ParticleSpec<2>> generate_bed(const BedGenSpec& b) {
  validate_bed(b);
  Rng rng(b.seed);
  const double dmax = b.diameter * (1 + b.spread);
  const double pitch = dmax * (1 + b.lattice_gap);
  const int per_row = static_cast<int>(std::floor(b.width / pitch));
  const double x0 = 0.5 * (b.width - per_row * pitch) + 0.5 * pitch;
  std::vector<ParticleSpec<2>> out;
  out.reserve(b.count);
  for (int k = 0; k < b.count; ++k) {
    const int row = k / per_row, col = k % per_row;
    ParticleSpec<2> p;
    p.radius = 0.5 * b.diameter * (1 + b.spread * rng.uniform(-1, 1));
    const double slack = 0.5 * pitch - p.radius;  // >= 0 by construction
    p.x[0] = x0 + col * pitch + slack * rng.uniform(-1, 1);
    p.x[1] = b.floor + 0.5 * pitch + row * pitch + slack * rng.uniform(-1, 1);
    p.v[0] = b.speed * rng.uniform(-1, 1);
    p.v[1] = b.speed * rng.uniform(-1, 1);
    p.material = b.material;
    out.push_back(p);
  }
  return out;
}

std::vector<ParticleSpec<3>> generate_bed_3d(const BedGenSpec& b, double depth) {
  validate_bed(b);
  const double dmax = b.diameter * (1 + b.spread);
  const double pitch = dmax * (1 + b.lattice_gap);
  if (!(depth >= pitch) || !std::isfinite(depth))
    throw ParameterError("bed.depth = " + std::to_string(depth) +
                         " is out of range; allowed: >= one largest particle diameter plus gap (" +
                         std::to_string(pitch) + " m)");
  Rng rng(b.seed);
  const int nx = static_cast<int>(std::floor(b.width / pitch)), nz = static_cast<int>(std::floor(depth / pitch));
  const double x0 = 0.5 * (b.width - nx * pitch) + 0.5 * pitch, z0 = 0.5 * (depth - nz * pitch) + 0.5 * pitch;
  std::vector<ParticleSpec<3>> out;
  out.reserve(b.count);
  for (int k = 0; k < b.count; ++k) {
    const int layer = k / (nx * nz), col = k % nx, row = (k / nx) % nz;
    ParticleSpec<3> p;
    p.radius = 0.5 * b.diameter * (1 + b.spread * rng.uniform(-1, 1));
    const double slack = 0.5 * pitch - p.radius;  // >= 0 by construction
    p.x[0] = x0 + col * pitch + slack * rng.uniform(-1, 1);
    p.x[1] = b.floor + 0.5 * pitch + layer * pitch + slack * rng.uniform(-1, 1);
    p.x[2] = z0 + row * pitch + slack * rng.uniform(-1, 1);
    for (int d = 0; d < 3; ++d) p.v[d] = b.speed * rng.uniform(-1, 1);
    p.material = b.material;
    out.push_back(p);
  }
  return out;
}

std::vector<WallSpec<2>> box_walls(double width, double floor, int material) {
  return {WallSpec<2>{"floor", {0.0, floor}, {0.0, 1.0}, material},
          WallSpec<2>{"left", {0.0, 0.0}, {1.0, 0.0}, material},
          WallSpec<2>{"right", {width, 0.0}, {-1.0, 0.0}, material}};
}

}  // namespace qs

namespace qs {

SettleReport settle(World<2, double>& w, double speed, std::int64_t check_steps, std::int64_t max_steps,
                    const std::function<void(const SettleReport&)>& progress, const SettleControl& control) {
  SettleReport rep;
  const bool resumed = control.start_step >= 0;
  const double t0 = resumed ? control.start_time : w.time();
  const std::int64_t s0 = resumed ? control.start_step : w.step_count();
  auto speeds = [&] {
    const auto& p = w.particles();
    double mx = 0, sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double v = std::sqrt(p.v[0][i] * p.v[0][i] + p.v[1][i] * p.v[1][i]);
      mx = std::max(mx, v);
      sum += v;
    }
    rep.max_speed = mx;
    rep.mean_speed = sum / static_cast<double>(p.size());
    rep.peak_speed = std::max(rep.peak_speed, mx);
  };
  auto done = [&] {
    return rep.max_speed < speed && w.time() - t0 >= control.min_time &&
           (!control.require_motion || rep.peak_speed >= speed);
  };
  // at least one check interval: a bed loaded at rest under a new weight is not in equilibrium
  rep.peak_speed = control.peak_speed;
  do {
    // to the next check (a continued settling first completes the interval it was stopped in)
    const std::int64_t k = w.step_count() - s0;
    std::int64_t n = (k / check_steps + 1) * check_steps - k;
    n = std::min(n, max_steps - k);
    for (std::int64_t i = 0; i < n; ++i) {
      if ((control.stop && control.stop->load(std::memory_order_relaxed)) ||
          w.step_count() - s0 == control.stop_at_step) {
        rep.interrupted = true;
        rep.time = w.time() - t0;
        rep.steps = w.step_count() - s0;
        return rep;
      }
      w.step();
    }
    speeds();
    if (progress) {
      rep.time = w.time() - t0;
      rep.steps = w.step_count() - s0;
      progress(rep);
    }
  } while (!done() && w.step_count() - s0 < max_steps);
  rep.settled = done();
  rep.time = w.time() - t0;
  rep.steps = w.step_count() - s0;
  w.zero_velocities();
  return rep;
}

double intruder_release_height(const std::vector<ParticleSpec<2>>& bed, double x_c, double R) {
  double y0 = -std::numeric_limits<double>::infinity();
  for (const auto& p : bed) {
    const double reach = R + p.radius, dx = p.x[0] - x_c;
    if (std::abs(dx) < reach) y0 = std::max(y0, p.x[1] + std::sqrt(reach * reach - dx * dx));
  }
  if (!std::isfinite(y0)) throw ParameterError("no bed particle under the intruder's release point");
  return y0;
}

double surface_top_mean(const std::vector<ParticleSpec<2>>& bed, double x_c, double half_window, double bin) {
  const int nb = std::max(1, static_cast<int>(std::ceil(2 * half_window / bin)));
  std::vector<double> top(nb, -std::numeric_limits<double>::infinity());
  for (const auto& p : bed) {
    const double u = p.x[0] - (x_c - half_window);
    if (u < 0 || u >= 2 * half_window) continue;
    const int b = std::min(nb - 1, static_cast<int>(u / bin));
    top[b] = std::max(top[b], p.x[1] + p.radius);
  }
  double sum = 0;
  int n = 0;
  for (double t : top)
    if (std::isfinite(t)) {
      sum += t;
      ++n;
    }
  if (n == 0) throw ParameterError("no bed particle near the centre");
  return sum / n;
}

}  // namespace qs
