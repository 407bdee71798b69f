#pragma once
// Shared scene builders for the verification tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/world.h"
#include "tests/closed_forms.h"

namespace qs::test {

// The paper's materials (../shared/PHYSICS.md): bed E = 3.37 GPa, nu = 0.15; intruder steel-like.
inline Material bed_material(double rho = 49.0, double e = 0.5, double mu = 0.5) {
  return Material{"bed", 3.37e9, 0.15, rho, e, mu, 0.0};
}
inline Material intruder_material(double e = 0.5, double mu = 0.5) {
  return Material{"intruder", 210e9, 0.3, 4900.0, e, mu, 0.0};
}

using cf::sphere_mass;  // the closed form (tests/closed_forms.h), independent of sim/

inline SimConfig<2> no_gravity(NormalLaw law = NormalLaw::hertz) {
  SimConfig<2> c;
  c.normal = law;
  c.gravity = {0.0, 0.0};
  return c;
}

/// Two particles approaching head-on along x with relative speed v; returns the spec.
inline WorldSpec<2> binary_collision(const Material& a, const Material& b, double ra, double rb, double v,
                                     NormalLaw law) {
  WorldSpec<2> s;
  s.config = no_gravity(law);
  s.materials = {a, b};
  const double gap = 1e-6;
  ParticleSpec<2> p, q;
  p.x = {0.0, 0.0};
  p.radius = ra;
  p.material = 0;
  p.v = {0.5 * v, 0.0};
  q.x = {ra + rb + gap, 0.0};
  q.radius = rb;
  q.material = 1;
  q.v = {-0.5 * v, 0.0};
  s.particles = {p, q};
  return s;
}

struct CollisionResult {
  double ratio;     // |v_rel after| / |v_rel before|
  double duration;  // s, from the interpolated gap crossings
  double max_overlap;
};

// Steps a two-body (or body-wall) collision until separation. The gap g(t) = |x_i - x_j| - r_i - r_j
// (or distance to the wall - r) is interpolated linearly between steps to time the crossings.
inline CollisionResult collide(World<2, double>& w, bool wall, double v0) {
  auto gap = [&] {
    const auto& p = w.particles();
    if (wall) return double(p.x[1][0]) - p.radius[0];
    const double dx = p.x[0][1] - p.x[0][0], dy = p.x[1][1] - p.x[1][0];
    return std::sqrt(dx * dx + dy * dy) - (p.radius[0] + p.radius[1]);
  };
  auto vrel = [&] {
    const auto& p = w.particles();
    if (wall) return double(p.v[1][0]);
    const std::size_t a = w.slot_of(0), b = w.slot_of(1);
    return double(p.v[0][b] - p.v[0][a]);
  };
  double t_in = -1, t_out = -1, max_ovl = 0;
  double g_prev = gap(), t_prev = w.time();
  for (int k = 0; k < 10000000; ++k) {
    w.step();
    const double g = gap();
    max_ovl = std::max(max_ovl, -g);
    if (t_in < 0 && g < 0) t_in = t_prev + (w.time() - t_prev) * g_prev / (g_prev - g);
    if (t_in >= 0 && g > 0) {
      t_out = t_prev + (w.time() - t_prev) * g_prev / (g_prev - g);
      break;
    }
    g_prev = g;
    t_prev = w.time();
  }
  EXPECT_GT(t_out, 0) << "the collision never ended";
  return {std::abs(vrel()) / v0, t_out - t_in, max_ovl};
}

}  // namespace qs::test
